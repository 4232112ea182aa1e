//! Tests of the scene options' parsing.

use super::*;
use glam::Vec3;
use relief_core::procedural::Builtin;

#[test]
fn an_added_object_takes_a_colour_a_built_in_material_or_a_folder_after_its_shape() {
    let p = |s: &str| s.parse::<PropSpec>().unwrap();
    let cube = p("cube:2040ff@0,1,0*0.5");
    assert_eq!(cube.shape, PropShape::Builtin(Shape::Cube));
    assert_eq!((cube.color, cube.builtin), (Some([0x20, 0x40, 0xff]), None));
    assert_eq!((cube.position, cube.scale), (Vec3::Y, 0.5));
    let steps = p("sphere:steps");
    assert_eq!((steps.color, steps.builtin), (None, Some(Builtin::Steps)));
    assert_eq!(steps.scale, DEFAULT_PROP_SCALE);
    // A path's own colon is part of it; a material or colour after it is not.
    let path = |s: &PropSpec| match &s.shape {
        PropShape::File(f) => f.to_string_lossy().into_owned(),
        other => panic!("not a file: {other:?}"),
    };
    let rock = p("C:\\models\\rock.obj");
    assert_eq!(
        (path(&rock).as_str(), rock.color, rock.builtin),
        ("C:\\models\\rock.obj", None, None)
    );
    let rock = p("C:\\models\\rock.obj:noise@1,0,0");
    assert_eq!(
        (path(&rock).as_str(), rock.builtin),
        ("C:\\models\\rock.obj", Some(Builtin::Noise))
    );
    let rock = p("rock.glb:808080");
    assert_eq!(
        (path(&rock).as_str(), rock.color),
        ("rock.glb", Some([128; 3]))
    );
    let e = "cube:gravel".parse::<PropSpec>().unwrap_err();
    assert!(
        e.contains("gravel") && e.contains("RRGGBB") && e.contains("noise"),
        "{e}"
    );
    // A folder that exists is a texture set, after a shape or a file (whose extension
    // ends it: the folder's path may hold colons of its own).
    let dir = std::env::temp_dir().join(format!("relief-prop-dir:{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_string_lossy().into_owned();
    let cube = p(&format!("cube:{d}@0,1,0"));
    assert_eq!((cube.folder.as_ref(), cube.position), (Some(&dir), Vec3::Y));
    let rock = p(&format!("models/rock.OBJ:{d}*2"));
    assert_eq!(
        (path(&rock).as_str(), rock.folder.as_ref(), rock.scale),
        ("models/rock.OBJ", Some(&dir), 2.0)
    );
    let e = format!("cube:{d}-missing").parse::<PropSpec>().unwrap_err();
    assert!(e.contains("texture-set folder"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn no_mutated_option_value_makes_a_parser_panic() {
    // Each parser gets valid values with characters flipped, deleted, repeated or replaced by
    // ones that trip number parsing (signs, exponents, separators, non-ASCII): it must answer
    // Ok or a message, never panic (the CLI turns a panic into exit 101 and a backtrace).
    type Parser = fn(&str) -> bool;
    let parsers: [(&str, Parser); 24] = [
        ("cube@0,1,0*0.5", |s| s.parse::<PropSpec>().is_ok()),
        ("sphere:ff8800", |s| s.parse::<PropSpec>().is_ok()),
        ("quad", |s| s.parse::<MeshSpec>().is_ok()),
        ("baked", |s| s.parse::<AoMode>().is_ok()),
        ("24:40", |s| s.parse::<Turntable>().is_ok()),
        ("-1.5,2e-3,0", |s| s.parse::<V3>().is_ok()),
        ("dir:1,0.4,0.2:fff0d0@1.2", |s| {
            s.parse::<LightSpec>().is_ok()
        }),
        ("1,2,3:ffffff@2", |s| parse_light(s).is_ok()),
        ("4,2", |s| s.parse::<UvScale>().is_ok()),
        ("404040@0.5", |s| s.parse::<Ambient>().is_ok()),
        ("102030", |s| s.parse::<Background>().is_ok()),
        ("1280x720", |s| s.parse::<Size>().is_ok()),
        ("noise:256", |s| s.parse::<BuiltinSpec>().is_ok()),
        ("8,32", |s| s.parse::<Layers>().is_ok()),
        ("1024", |s| parse_map_size(s).is_ok()),
        ("on", |s| parse_on_off(s).is_ok()),
        ("4.5", |s| parse_light_angle(s).is_ok()),
        ("0.05", |s| parse_ao_radius(s).is_ok()),
        ("3", |s| parse_penumbra_planes(s).is_ok()),
        ("-0.5", |s| parse_lod_bias(s).is_ok()),
        ("0.08", |s| parse_height_scale(s).is_ok()),
        ("32", |s| parse_shininess(s).is_ok()),
        ("0.5", |s| {
            parse_specular(s).is_ok() && parse_roughness(s).is_ok() && parse_metallic(s).is_ok()
        }),
        ("steps", |s| parse_debug(s).is_ok()),
    ];
    const ODD: [&str; 14] = [
        "-",
        "+",
        "e",
        "e99",
        ".",
        ",",
        ":",
        "@",
        "x",
        "*",
        "é",
        "\u{0}",
        "999999999999",
        "NaN",
    ];
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1) as u64) as usize
    };
    for (valid, parse) in parsers {
        assert!(parse(valid), "the seed `{valid}` must parse");
        for _ in 0..400 {
            let mut s: Vec<char> = valid.chars().collect();
            for _ in 0..1 + next(3) {
                let i = next(s.len() + 1);
                match next(4) {
                    0 if i < s.len() => {
                        s.remove(i);
                    }
                    1 if i < s.len() => {
                        let c = s[i];
                        s.insert(i, c);
                    }
                    _ => {
                        let odd: Vec<char> = ODD[next(ODD.len())].chars().collect();
                        s.splice(i..i, odd);
                    }
                }
            }
            let text: String = s.into_iter().collect();
            let outcome = std::panic::catch_unwind(|| parse(&text));
            assert!(
                outcome.is_ok(),
                "`{text}` (from `{valid}`) made the parser panic"
            );
        }
    }
}

#[test]
fn a_lod_bias_is_a_bounded_number_of_levels() {
    assert_eq!(parse_lod_bias("-0.5"), Ok(-0.5));
    for bad in ["nan", "inf", "17", "-16.5", "one"] {
        let e = parse_lod_bias(bad).unwrap_err();
        assert!(e.contains(bad) && e.contains("-16..=16"), "{e}");
    }
}
