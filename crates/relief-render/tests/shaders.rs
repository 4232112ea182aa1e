//! CPU-only checks of every WGSL file: it parses, validates, and its uniform struct matches the
//! Rust mirror byte for byte. The surface shader's modules (`src/mesh/`) are validated each
//! joined with its imports alone, and all together as the renderer compiles them.

use std::mem::{offset_of, size_of};

fn wgsl_files() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    v.sort();
    v
}

fn parse(path: &std::path::Path) -> (naga::Module, naga::valid::ModuleInfo) {
    let src = std::fs::read_to_string(path).unwrap();
    parse_source(&path.display().to_string(), &src)
}

fn parse_source(what: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{what}: {}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{what}: {e:?}"));
    (module, info)
}

/// The surface shader as the renderer compiles it.
fn mesh() -> (naga::Module, naga::valid::ModuleInfo) {
    parse_source("the surface shader", relief_render::mesh_wgsl())
}

#[test]
fn every_wgsl_file_parses_and_validates() {
    let files = wgsl_files();
    assert!(
        !files.is_empty(),
        "no .wgsl files found next to the crate's Rust"
    );
    for f in files {
        parse(&f);
    }
}

#[test]
fn every_surface_module_validates_with_its_imports_alone() {
    use relief_render::wgsl::{compose, imports, MESH_MODULES, MESH_ROOT};
    for m in MESH_MODULES {
        let joined = compose(MESH_MODULES, m.name).unwrap();
        parse_source(&format!("mesh/{}.wgsl with its imports", m.name), &joined);
        // An import the module could do without would hide which module a name comes from:
        // without each one in turn, the module must fail to validate.
        for dropped in imports(m.source) {
            let line = m
                .source
                .lines()
                .find(|l| l.starts_with("// #import "))
                .unwrap();
            let fewer: Vec<&str> = imports(m.source)
                .into_iter()
                .filter(|i| *i != dropped)
                .collect();
            let without = relief_render::wgsl::WgslModule {
                name: m.name,
                source: Box::leak(
                    m.source
                        .replacen(line, &format!("// #import {}", fewer.join(" ")), 1)
                        .into_boxed_str(),
                ),
            };
            let others: Vec<_> = MESH_MODULES
                .iter()
                .map(|o| if o.name == m.name { without } else { *o })
                .collect();
            // The transitive imports may still bring `dropped` in: only a module's own use counts.
            let joined = compose(&others, m.name).unwrap();
            if joined.contains(&format!("// ---- module {dropped} ----")) {
                continue;
            }
            let ok = naga::front::wgsl::parse_str(&joined).is_ok_and(|module| {
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::empty(),
                )
                .validate(&module)
                .is_ok()
            });
            assert!(
                !ok,
                "mesh/{}.wgsl imports {dropped} but needs nothing of it",
                m.name
            );
        }
    }
    assert_eq!(
        compose(MESH_MODULES, MESH_ROOT).unwrap(),
        relief_render::mesh_wgsl()
    );
}

#[test]
fn the_embedded_modules_are_the_files_on_disk() {
    // Every file of src/mesh/ is a module the renderer embeds, and the text it embeds.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/mesh");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut embedded: Vec<String> = relief_render::wgsl::MESH_MODULES
        .iter()
        .map(|m| format!("{}.wgsl", m.name))
        .collect();
    embedded.sort();
    assert_eq!(on_disk, embedded);
    for m in relief_render::wgsl::MESH_MODULES {
        let text = std::fs::read_to_string(dir.join(format!("{}.wgsl", m.name))).unwrap();
        assert_eq!(text, m.source, "mesh/{}.wgsl", m.name);
    }
    // Every module is part of the surface shader.
    for m in relief_render::wgsl::MESH_MODULES {
        assert!(
            relief_render::mesh_wgsl().contains(&format!("// ---- module {} ----", m.name)),
            "{} is not imported by the surface shader",
            m.name
        );
    }
}

/// Size and member offsets of a named struct in a module, as naga lays it out for uniforms.
/// A WGSL struct's members (name, offset) against the Rust mirror's, in order.
fn assert_members(members: &[(String, u32)], rust: &[(&str, usize)]) {
    assert_eq!(members.len(), rust.len(), "member count");
    for ((wn, wo), (rn, ro)) in members.iter().zip(rust) {
        assert_eq!((wn.as_str(), *wo as usize), (*rn, *ro), "member {rn}");
    }
}

fn layout_of(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (handle, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let _ = layouter[handle];
                return (
                    *span,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                        .collect(),
                );
            }
        }
    }
    panic!("struct {name} not found");
}

#[test]
fn globals_match_naga_layout() {
    use relief_render::renderer::{Globals, GpuLight};
    let (module, _) = mesh();
    let (size, members) = layout_of(&module, "Globals");
    assert_eq!(size as usize, size_of::<Globals>(), "Globals size");
    let rust: Vec<(&str, usize)> = vec![
        ("model_view", offset_of!(Globals, model_view)),
        ("clip_from_model", offset_of!(Globals, clip_from_model)),
        ("normal_matrix", offset_of!(Globals, normal_matrix)),
        ("projection", offset_of!(Globals, projection)),
        ("lights", offset_of!(Globals, lights)),
        ("ambient", offset_of!(Globals, ambient)),
        ("params", offset_of!(Globals, params)),
        ("material", offset_of!(Globals, material)),
        ("light_count", offset_of!(Globals, light_count)),
        ("layers_min", offset_of!(Globals, layers_min)),
        ("layers_max", offset_of!(Globals, layers_max)),
        ("refine_steps", offset_of!(Globals, refine_steps)),
        ("shadow_sharpness", offset_of!(Globals, shadow_sharpness)),
        ("penumbra_planes", offset_of!(Globals, penumbra_planes)),
        ("field_count", offset_of!(Globals, field_count)),
        ("lod_bias", offset_of!(Globals, lod_bias)),
        ("fields", offset_of!(Globals, fields)),
        ("lod_blend", offset_of!(Globals, lod_blend)),
        ("ao_radius", offset_of!(Globals, ao_radius)),
        ("uv_scale", offset_of!(Globals, uv_scale)),
        ("pbr", offset_of!(Globals, pbr)),
        ("emissive", offset_of!(Globals, emissive)),
        ("world_from_view", offset_of!(Globals, world_from_view)),
        ("env_sh", offset_of!(Globals, env_sh)),
        ("env", offset_of!(Globals, env)),
        ("mapping", offset_of!(Globals, mapping)),
    ];
    assert_members(&members, &rust);
    let (lsize, lmembers) = layout_of(&module, "Light");
    assert_eq!(lsize as usize, size_of::<GpuLight>());
    assert_eq!(lmembers[1].1 as usize, offset_of!(GpuLight, color));
    assert_eq!(lmembers[2].1 as usize, offset_of!(GpuLight, params));
    assert_eq!(lmembers[3].1 as usize, offset_of!(GpuLight, cone));
    assert_eq!(lmembers[4].1 as usize, offset_of!(GpuLight, falloff));
}

#[test]
fn the_environment_params_match_naga_layout() {
    use relief_render::env::EnvParams;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/env.wgsl");
    let (module, _) = parse(&path);
    let (size, members) = layout_of(&module, "Params");
    assert_eq!(size as usize, size_of::<EnvParams>(), "Params size");
    let rust = [
        ("prefilter", offset_of!(EnvParams, prefilter)),
        ("world_from_clip", offset_of!(EnvParams, world_from_clip)),
        ("env", offset_of!(EnvParams, env)),
    ];
    assert_members(&members, &rust);
}

/// The surface modes (alpha, unlit), image-based lighting and triplanar mapping, each with both BRDFs, for the
/// techniques at either end (normal mapping and exact), through both entry points.
#[test]
fn every_surface_mode_and_the_environment_compile() {
    use relief_render::Technique;
    let (module, info) = mesh();
    for name in ["ALPHA_MODE", "UNLIT", "ENV", "TRIPLANAR"] {
        assert!(
            module
                .overrides
                .iter()
                .any(|(_, o)| o.name.as_deref() == Some(name)),
            "the surface shader has no `override {name}`"
        );
    }
    for t in [Technique::Normal, Technique::Exact] {
        for fs in ["fs_main", "fs_depth"] {
            for bits in 0..48u32 {
                let (alpha, unlit, env, brdf) =
                    (bits % 3, bits / 3 % 2, bits / 6 % 2, bits / 12 % 2);
                let triplanar = bits / 24;
                let mut constants = naga::back::PipelineConstants::default();
                constants.insert("TECHNIQUE".into(), t.shader_id() as f64);
                constants.insert("ALPHA_MODE".into(), alpha as f64);
                constants.insert("UNLIT".into(), unlit as f64);
                constants.insert("ENV".into(), env as f64);
                constants.insert("BRDF".into(), brdf as f64);
                constants.insert("TRIPLANAR".into(), triplanar as f64);
                let what = format!(
                    "{} {fs} alpha {alpha} unlit {unlit} env {env} brdf {brdf} triplanar {triplanar}",
                    t.name()
                );
                let (m, i) = naga::back::pipeline_constants::process_overrides(
                    &module,
                    &info,
                    Some((naga::ShaderStage::Fragment, fs)),
                    &constants,
                )
                .unwrap_or_else(|e| panic!("{what}: {e:?}"));
                naga::back::spv::write_vec(&m, &i, &Default::default(), None)
                    .unwrap_or_else(|e| panic!("{what}: SPIR-V: {e:?}"));
            }
        }
    }
}

#[test]
fn shadow_globals_match_naga_layout() {
    use relief_render::shadow::ShadowGlobals;
    let (module, _) = mesh();
    let (size, members) = layout_of(&module, "ShadowGlobals");
    assert_eq!(
        size as usize,
        size_of::<ShadowGlobals>(),
        "ShadowGlobals size"
    );
    let rust = [
        ("clip_from_view", offset_of!(ShadowGlobals, clip_from_view)),
        ("view_params", offset_of!(ShadowGlobals, view_params)),
        ("views", offset_of!(ShadowGlobals, views)),
        ("params", offset_of!(ShadowGlobals, params)),
    ];
    assert_members(&members, &rust);
    let views = format!(
        "const MAX_SHADOW_VIEWS: u32 = {}u;",
        relief_render::shadow::MAX_SHADOW_VIEWS
    );
    assert!(
        relief_render::mesh_wgsl().contains(&views),
        "the surface shader lacks `{views}`"
    );
}

#[test]
fn shader_constants_match_rust_enums() {
    use relief_render::{DebugView, Technique};
    let src = relief_render::mesh_wgsl();
    for t in Technique::ALL {
        let name = format!(
            "const TECH_{}: u32 = {}u;",
            t.name().to_uppercase(),
            t.shader_id()
        );
        assert!(src.contains(&name), "the surface shader lacks `{name}`");
    }
    for d in DebugView::ALL {
        let name = format!(
            "const DEBUG_{}: u32 = {}u;",
            d.name().to_uppercase(),
            d.shader_id()
        );
        assert!(src.contains(&name), "the surface shader lacks `{name}`");
    }
    for m in relief_render::Shadows::ALL {
        let name = format!(
            "const SHADOW_{}: u32 = {}u;",
            m.name().to_uppercase(),
            m.shader_id()
        );
        assert!(src.contains(&name), "the surface shader lacks `{name}`");
    }
    // The exact shadows' tolerance is the CPU reference's.
    let name = format!(
        "const SHADOW_TOLERANCE: f32 = {:?};",
        relief_core::trace::SHADOW_TOLERANCE
    );
    assert!(src.contains(&name), "the surface shader lacks `{name}`");
    // The penumbrae's most strips is the renderer's clamp.
    let name = format!(
        "const MAX_PENUMBRA_PLANES: u32 = {}u;",
        relief_render::MAX_PENUMBRA_PLANES
    );
    assert!(src.contains(&name), "the surface shader lacks `{name}`");
    // So is the penumbrae's horizon walk's lowest elevation (as the shader's f32); its gap is
    // derived from the tolerance on both sides.
    let name = format!(
        "const MIN_HORIZON: f32 = {:?};",
        relief_core::trace::MIN_HORIZON as f32
    );
    assert!(src.contains(&name), "the surface shader lacks `{name}`");
    let name = format!(
        "const AO_DIRECTIONS: u32 = {}u;",
        relief_core::trace::AO_DIRECTIONS
    );
    assert!(src.contains(&name), "the surface shader lacks `{name}`");
    for b in relief_render::Brdf::ALL {
        let name = format!(
            "const BRDF_{}: u32 = {}u;",
            b.name().to_uppercase().replace('-', "_"),
            b.shader_id()
        );
        assert!(src.contains(&name), "the surface shader lacks `{name}`");
    }
    let name = format!(
        "const MIN_ROUGHNESS: f32 = {:?};",
        relief_render::MIN_ROUGHNESS
    );
    assert!(src.contains(&name), "the surface shader lacks `{name}`");
}

/// Every pipeline is the shader specialised by its overrides (the renderer makes one per
/// combination it draws): each specialisation must process, validate and compile to SPIR-V,
/// and an unknown override name must be refused, so that a renamed override cannot slip by.
#[test]
fn every_technique_specialisation_compiles() {
    use relief_render::{DebugView, Shadows, Technique};
    let (module, info) = mesh();
    const FLAGS: [&str; 4] = ["OFFSET_LIMIT", "SILHOUETTE", "TOKSVIG", "ALBEDO_UV1"];
    for name in [
        "TECHNIQUE",
        "DEBUG_VIEW",
        "TILE_POW2",
        "SHADOWS",
        "PENUMBRA",
        "OBJECT_SHADOWS",
        "AO",
        "OCCLUSION_MAP",
        "BRDF",
        "EMISSIVE",
    ]
    .iter()
    .chain(&FLAGS)
    {
        assert!(
            module
                .overrides
                .iter()
                .any(|(_, o)| o.name.as_deref() == Some(name)),
            "the surface shader has no `override {name}`"
        );
    }
    // Every technique × debug view × entry point × shadow mode (none for `flat` and `normal`,
    // as the renderer draws them; exact ones with and without penumbrae) × combination of the four flags, and for `exact` (the only
    // technique the renderer sets it for) with and without TILE_POW2.
    for t in Technique::ALL {
        let pow2s: &[bool] = if *t == Technique::Exact {
            &[false, true]
        } else {
            &[false]
        };
        let shadows: &[(Shadows, bool)] = if t.uses_height() {
            &[
                (Shadows::Off, false),
                (Shadows::Soft, false),
                (Shadows::Exact, false),
                (Shadows::Exact, true),
            ]
        } else {
            &[(Shadows::Off, false)]
        };
        for (d, &pow2) in DebugView::ALL
            .iter()
            .flat_map(|d| pow2s.iter().map(move |p| (d, p)))
        {
            for (fs, (shadow, penumbra)) in ["fs_main", "fs_depth"]
                .into_iter()
                .flat_map(|fs| shadows.iter().map(move |s| (fs, s)))
            {
                for bits in 0..1u32 << FLAGS.len() {
                    let what = format!(
                        "{} {} {fs} shadows {} penumbra {penumbra} flags {bits:04b} (object shadows: ones mod 3) pow2 {pow2}",
                        t.name(),
                        d.name(),
                        shadow.name()
                    );
                    let mut constants = naga::back::PipelineConstants::default();
                    constants.insert("TECHNIQUE".into(), t.shader_id() as f64);
                    constants.insert("DEBUG_VIEW".into(), d.shader_id() as f64);
                    constants.insert("TILE_POW2".into(), pow2 as u8 as f64);
                    constants.insert("SHADOWS".into(), shadow.shader_id() as f64);
                    constants.insert("PENUMBRA".into(), *penumbra as u8 as f64);
                    for (i, name) in FLAGS.iter().enumerate() {
                        constants.insert(name.to_string(), (bits >> i & 1) as f64);
                    }
                    // Object shadows off, hard and soft by the flags set (mod 3), so that every
                    // technique, view, entry point and shadow mode has all three.
                    constants.insert("OBJECT_SHADOWS".into(), (bits.count_ones() % 3) as f64);
                    // Ambient occlusion on for the flag combinations with the second flag
                    // (SILHOUETTE) equal to the first: half of them, each technique with both.
                    constants.insert("AO".into(), ((bits ^ (bits >> 1)) & 1 ^ 1) as f64);
                    // And an ambient occlusion map where the third and fourth flags agree.
                    constants.insert(
                        "OCCLUSION_MAP".into(),
                        ((bits >> 2 ^ bits >> 3) & 1 ^ 1) as f64,
                    );
                    // GGX where the first and third flags agree (half, crossing the others).
                    constants.insert("BRDF".into(), ((bits ^ bits >> 2) & 1 ^ 1) as f64);
                    // Emission where the second and fourth flags agree.
                    constants.insert("EMISSIVE".into(), ((bits >> 1 ^ bits >> 3) & 1 ^ 1) as f64);
                    let (m, i) = naga::back::pipeline_constants::process_overrides(
                        &module,
                        &info,
                        Some((naga::ShaderStage::Fragment, fs)),
                        &constants,
                    )
                    .unwrap_or_else(|e| panic!("{what}: {e:?}"));
                    naga::back::spv::write_vec(&m, &i, &Default::default(), None)
                        .unwrap_or_else(|e| panic!("{what}: SPIR-V: {e:?}"));
                }
            }
        }
    }
    let mut wrong = naga::back::PipelineConstants::default();
    wrong.insert("TECHNIQE".into(), 6.0);
    assert!(
        naga::back::pipeline_constants::process_overrides(&module, &info, None, &wrong).is_err()
    );
}

#[test]
fn the_shadow_caster_matches_naga_layout() {
    use relief_render::shadow::Caster;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/shadow.wgsl");
    let (module, _) = parse(&path);
    let (size, members) = layout_of(&module, "Caster");
    assert_eq!(size as usize, size_of::<Caster>(), "Caster size");
    let rust = [
        ("clip_from_model", offset_of!(Caster, clip_from_model)),
        ("push", offset_of!(Caster, push)),
    ];
    assert_members(&members, &rust);
}
