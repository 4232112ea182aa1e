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
