//! The side panel (egui): shading A and B, lights, maps, the accuracy button and the frame's
//! figures.

use super::*;
use crate::args::BuiltinSpec;
use glam::Vec3;
use relief_core::{NormalY, TangentMethod};
use relief_render::{Brdf, DebugView, Light, Shading, Shadows, Technique};

/// The debug views the `D` key cycles through.
pub(super) const CYCLED_VIEWS: [DebugView; 10] = [
    DebugView::None,
    DebugView::Normals,
    DebugView::Tangents,
    DebugView::Bitangents,
    DebugView::Uv,
    DebugView::Height,
    DebugView::Steps,
    DebugView::Depth,
    DebugView::Shadow,
    DebugView::Lod,
];

/// The button that measures the view's hit error against the CPU reference, and its result.
pub(super) fn accuracy_ui(ui: &mut egui::Ui, m: &mut Model) {
    let unavailable = m.accuracy_unavailable();
    let button = ui
        .add_enabled(
            unavailable.is_none(),
            egui::Button::new("measure against the CPU reference"),
        )
        .on_hover_text(
            "trace this view's rays in f64 on the CPU (relief_core::trace) and report each \
             technique's hit error in texels and its height samples per pixel",
        )
        .on_disabled_hover_text(unavailable.unwrap_or_default());
    if button.clicked() {
        m.measure = true;
    }
    let Some((key, accuracy)) = &m.accuracy else {
        return;
    };
    let stale = *key != m.accuracy_key();
    for line in &accuracy.lines {
        let text = egui::RichText::new(line).small();
        ui.label(if stale { text.weak() } else { text });
    }
    if stale {
        ui.label(
            egui::RichText::new("(of an earlier view or setting)")
                .small()
                .weak(),
        );
    }
    if m.heatmap_textures.len() != accuracy.heatmaps.len() {
        m.heatmap_textures = accuracy
            .heatmaps
            .iter()
            .enumerate()
            .map(|(i, img)| {
                let size = [img.width() as usize, img.height() as usize];
                let pixels = egui::ColorImage::from_rgba_unmultiplied(size, img.as_raw());
                ui.ctx().load_texture(
                    format!("relief hit error {i}"),
                    pixels,
                    egui::TextureOptions::LINEAR,
                )
            })
            .collect();
    }
    // Side by side when split (A left, B right), as the view.
    ui.horizontal(|ui| {
        let n = m.heatmap_textures.len().max(1) as f32;
        let width = (ui.available_width() - 4.0 * (n - 1.0)) / n;
        for t in &m.heatmap_textures {
            let [w, h] = t.size();
            let size = egui::vec2(width, width * h as f32 / w.max(1) as f32);
            ui.add(egui::Image::new((t.id(), size)));
        }
    });
}

/// One side's controls; `props`: the scene has --add objects (whose shadows it may switch).
pub(super) fn shading_ui(ui: &mut egui::Ui, label: &str, s: &mut Shading, props: bool) {
    ui.label(egui::RichText::new(label).strong());
    egui::ComboBox::from_id_salt(format!("{label} technique"))
        .selected_text(s.technique.name())
        .show_ui(ui, |ui| {
            for t in Technique::ALL {
                ui.selectable_value(&mut s.technique, *t, t.name());
            }
        });
    egui::ComboBox::from_id_salt(format!("{label} debug"))
        .selected_text(format!("debug: {}", s.debug.name()))
        .show_ui(ui, |ui| {
            for d in CYCLED_VIEWS {
                ui.selectable_value(&mut s.debug, d, d.name());
            }
        });
    if s.technique.uses_height() {
        ui.add(egui::Slider::new(&mut s.height_scale, 0.0..=0.2).text("height scale"));
    }
    if matches!(
        s.technique,
        Technique::Steep | Technique::Pom | Technique::Relief
    ) {
        let (mut lo, mut hi) = s.layers;
        ui.add(egui::Slider::new(&mut lo, 1..=64).text("min layers"));
        ui.add(egui::Slider::new(&mut hi, 1..=256).text("max layers"));
        s.layers = (lo.min(hi), hi.max(lo));
    }
    if s.technique == Technique::Relief {
        ui.add(egui::Slider::new(&mut s.refine, 0..=16).text("refine steps"));
    }
    if s.technique == Technique::Parallax {
        ui.checkbox(&mut s.offset_limit, "offset limiting");
    }
    if s.technique.uses_height() {
        egui::ComboBox::from_id_salt(format!("{label} shadows"))
            .selected_text(format!("shadows: {}", s.shadows.name()))
            .show_ui(ui, |ui| {
                for m in Shadows::ALL {
                    ui.selectable_value(&mut s.shadows, *m, m.name());
                }
            });
        if s.shadows == Shadows::Exact {
            // The lights' angular diameter: the penumbrae of exact shadows (0: hard).
            let max = relief_render::MAX_LIGHT_ANGLE;
            ui.add(egui::Slider::new(&mut s.light_angle, 0.0..=max).text("light angle °"));
            // The strips a disc is cut into, each behind its own horizon (1: one plane).
            let planes = 1..=relief_render::MAX_PENUMBRA_PLANES;
            ui.add(egui::Slider::new(&mut s.penumbra_planes, planes).text("penumbra planes"));
        }
        if s.technique == relief_render::Technique::Exact {
            // The levels `exact` traces at, against the footprint's (the `lod` view shows them).
            ui.add(egui::Slider::new(&mut s.lod_bias, -4.0..=4.0).text("lod bias"));
        }
        ui.checkbox(&mut s.depth_offset, "depth offset");
        ui.checkbox(&mut s.silhouette, "silhouette");
        // Height-field ambient occlusion (--ao), and how far its occluders count.
        let mut ao = s.ao_radius > 0.0;
        ui.checkbox(&mut ao, "ambient occlusion");
        if ao != (s.ao_radius > 0.0) {
            s.ao_radius = if ao {
                crate::args::DEFAULT_AO_RADIUS
            } else {
                0.0
            };
        }
        if ao {
            ui.add(
                egui::Slider::new(&mut s.ao_radius, 0.005..=0.5)
                    .logarithmic(true)
                    .text("AO radius"),
            );
            // --ao-mode: baked once per material and radius, or eight walks per pixel.
            ui.checkbox(&mut s.ao_baked, "baked (exact at texel centres)")
                .on_hover_text("off: the exact horizons at every pixel, every frame (slow)");
        }
    }
    if s.technique != Technique::Flat {
        ui.checkbox(&mut s.toksvig, "Toksvig specular");
    }
    // The specular model (--brdf) and GGX's parameters (Blinn-Phong's exponent is under
    // "surface" below).
    let was = s.brdf;
    egui::ComboBox::from_id_salt(format!("{label} brdf"))
        .selected_text(format!("BRDF: {}", s.brdf.name()))
        .show_ui(ui, |ui| {
            for b in Brdf::ALL {
                ui.selectable_value(&mut s.brdf, *b, b.name());
            }
        });
    // A specular strength left at one model's default takes the other's (--specular).
    if s.brdf != was && s.specular == crate::args::default_specular(was) {
        s.specular = crate::args::default_specular(s.brdf);
    }
    if s.brdf == Brdf::Ggx {
        let min = relief_render::MIN_ROUGHNESS;
        ui.add(egui::Slider::new(&mut s.roughness, min..=1.0).text("roughness"))
            .on_hover_text("times the material's roughness map; a glTF's or MTL's own factor wins");
        ui.add(egui::Slider::new(&mut s.metallic, 0.0..=1.0).text("metallic"))
            .on_hover_text("times the material's metallic map; a glTF's or MTL's own factor wins");
    }
    if props {
        ui.checkbox(&mut s.object_shadows, "object shadows");
    }
    // Tiling and the lighting terms, folded away: most comparisons leave them alone.
    egui::CollapsingHeader::new("surface: tiling, specular, ambient")
        .id_salt(format!("{label} surface"))
        .show(ui, |ui| {
            // The material's repeats (--uv-scale): one slider, keeping a U,V ratio given on the
            // command line.
            let mut tiling = s.uv_scale.x;
            ui.add(
                egui::Slider::new(&mut tiling, 0.25..=16.0)
                    .logarithmic(true)
                    .text("tiling"),
            );
            if tiling != s.uv_scale.x {
                s.uv_scale *= tiling / s.uv_scale.x;
            }
            if s.brdf == Brdf::BlinnPhong {
                ui.add(
                    egui::Slider::new(&mut s.shininess, 1.0..=1000.0)
                        .logarithmic(true)
                        .text("shininess"),
                );
            }
            ui.add(egui::Slider::new(&mut s.specular, 0.0..=2.0).text("specular"));
            // The ambient's strength, keeping its colour (--ambient RRGGBB@F).
            let level = s.ambient.max_element();
            let mut ambient = level;
            ui.add(egui::Slider::new(&mut ambient, 0.0..=0.5).text("ambient"));
            if ambient != level {
                s.ambient = if level > 0.0 {
                    s.ambient * (ambient / level)
                } else {
                    glam::Vec3::splat(ambient)
                };
            }
        });
}

pub(super) fn panel_ui(ui: &mut egui::Ui, m: &mut Model, stats: &Stats) {
    ui.heading("relief");
    ui.label(format!(
        "frame {:.1} ms (CPU), scene recorded in {:.1} ms",
        stats.frame_ms, stats.render_ms
    ));
    ui.label(match stats.gpu_ms {
        Some(ms) => format!("GPU: scene {ms:.2} ms (timestamp queries)"),
        None => "GPU time: no timestamp queries on this adapter".to_string(),
    });
    if stats.baking {
        ui.label(format!(
            "baking ambient occlusion: {:.0} % (a coarser draft is shown meanwhile)",
            100.0 * stats.bake_progress
        ));
    }
    ui.add(
        egui::Slider::new(&mut m.render_scale, MIN_RENDER_SCALE..=1.0)
            .step_by(0.05)
            .text("resolution"),
    );
    ui.checkbox(&mut m.adaptive_resolution, "halve it while moving if slow")
        .on_hover_text(format!(
            "while the camera or a light moves, draw at half the resolution when frames at the \
             chosen one take over {ADAPTIVE_FRAME_MS} ms"
        ));
    if stats.drawn != stats.shown {
        ui.label(format!(
            "drawn at {}×{}, shown at {}×{}",
            stats.drawn.0, stats.drawn.1, stats.shown.0, stats.shown.1
        ));
    }
    ui.separator();
    let mut split = m.split.is_some();
    ui.checkbox(&mut split, "A/B split");
    if split != m.split.is_some() {
        m.split = split.then_some(0.5);
    }
    // Whether anything may cast object shadows: not a lone plane (which shadows nothing in
    // front of it; relief_render::shadow).
    let props = !m.props.is_empty() || !m.extra.is_empty() || !m.mesh_is_plane;
    shading_ui(
        ui,
        if split { "A (left)" } else { "Technique" },
        &mut m.a,
        props,
    );
    if split {
        ui.separator();
        shading_ui(ui, "B (right)", &mut m.b, props);
    }
    accuracy_ui(ui, m);
    ui.separator();
    ui.label(egui::RichText::new("Mesh and maps").strong());
    ui.label(format!("mesh: {}", m.mesh_name));
    // The --add objects, each part with its maps (a glTF's materials, a built-in's relief).
    for p in &m.props {
        ui.label(format!("object {}", crate::args::prop_summary(p)));
    }
    let mut tangents = m.tangents;
    egui::ComboBox::from_id_salt("tangents")
        .selected_text(format!("tangents: {}", tangents.name()))
        .show_ui(ui, |ui| {
            for t in TangentMethod::ALL {
                ui.selectable_value(&mut tangents, t, t.name());
            }
        });
    if tangents != m.tangents {
        m.tangents = tangents;
        let _ = m.reload_mesh(false);
    }
    let mut ny = m.normal_y;
    ui.horizontal(|ui| {
        ui.label("normal Y:");
        ui.selectable_value(&mut ny, NormalY::Up, "up (GL)");
        ui.selectable_value(&mut ny, NormalY::Down, "down (DX)");
    });
    if ny != m.normal_y {
        m.normal_y = ny;
        let _ = m.reload_material();
    }
    if ui
        .checkbox(&mut m.invert_height, "invert height (a depth map)")
        .changed()
    {
        let _ = m.reload_material();
    }
    if let Some(k) = m.matching_scale() {
        if ui
            .button(format!("height scale {k:.4}: as the normal map"))
            .on_hover_text("the scale at which the height map's slopes equal the normal map's")
            .clicked()
        {
            m.a.height_scale = k;
            m.b.height_scale = k;
        }
    }
    for (role, p) in [
        ("albedo", &m.files.albedo),
        ("normal", &m.files.normal),
        ("height", &m.files.height),
    ] {
        let from_alpha = role == "height" && m.material.sources.height_in_normal_alpha;
        let source = match (p, from_alpha) {
            (_, true) => m.material.sources.height_label().unwrap_or_default(),
            (Some(p), _) => p.display().to_string(),
            (None, _) if m.material_from_mesh => "the mesh's".to_string(),
            (None, _) => format!("built-in {}", m.builtin.0.name()),
        };
        ui.label(format!("{role}: {source}"));
    }
    // An ambient occlusion map, when there is one (from a file, or a glTF's occlusionTexture).
    if m.material.occlusion.is_some() {
        let source = match &m.files.occlusion {
            Some(p) => p.display().to_string(),
            None => "the mesh's".to_string(),
        };
        ui.label(format!("ambient occlusion: {source}"));
    }
    if m.material.emission.is_some() {
        let source = match &m.files.emissive {
            Some(p) => p.display().to_string(),
            None => "the mesh's".to_string(),
        };
        ui.label(format!("emission: {source}"));
    }
    // The built-in in use, if no maps are: choosing the one shown while maps are loaded
    // must bring it back, so it is shown only while in use.
    let in_use = m.builtin_in_use().then_some(m.builtin.0);
    let mut choice = in_use;
    egui::ComboBox::from_id_salt("builtin")
        .selected_text(match choice {
            Some(b) => format!("built-in: {}", b.name()),
            None => "built-in: (maps in use)".to_string(),
        })
        .show_ui(ui, |ui| {
            for b in relief_core::procedural::Builtin::ALL {
                ui.selectable_value(&mut choice, Some(b), b.name());
            }
        })
        .response
        .on_hover_text("draw a built-in material (the bench's scenes) instead of the maps");
    if let (Some(b), true) = (choice, choice != in_use) {
        let _ = m.use_builtin(BuiltinSpec(b, m.builtin.1));
    }
    if let Some((path, role)) = m.last_drop.clone() {
        let mut r = role;
        ui.horizontal(|ui| {
            ui.label("last drop as:");
            for c in [
                Role::Albedo,
                Role::Normal,
                Role::Height,
                Role::Occlusion,
                Role::Roughness,
                Role::Metallic,
                Role::Emissive,
                Role::Environment,
            ] {
                ui.selectable_value(&mut r, c, c.name());
            }
        });
        if r != role {
            let _ = m.load_dropped(&path, Some(r));
        }
    }
    ui.label("drop images or an OBJ on the window");
    ui.separator();
    ui.label(egui::RichText::new("Lights").strong());
    if m.environment.is_some() {
        ui.checkbox(&mut m.env_on, "environment (image-based lighting)")
            .on_hover_text("--env: its irradiance and GGX-prefiltered reflection");
        if m.env_on {
            let mut rotation = m.a.env_rotation;
            ui.add(egui::Slider::new(&mut rotation, -180.0..=180.0).text("environment rotation °"));
            let mut background = m.a.env_background;
            ui.checkbox(&mut background, "environment behind the scene");
            for s in [&mut m.a, &mut m.b] {
                s.env_rotation = rotation;
                s.env_background = background;
            }
        }
    }
    ui.checkbox(&mut m.orbit_lights, "orbit (animate)");
    ui.checkbox(&mut m.spin, "turntable (turn the camera)");
    // A glTF file's own cameras: the view starts from the one chosen.
    if !m.file_cameras.is_empty() {
        let mut chosen = None;
        egui::ComboBox::from_label("file's cameras")
            .selected_text("view through…")
            .show_ui(ui, |ui| {
                for (i, (label, c)) in m.file_cameras.iter().enumerate() {
                    let kind = if c.ortho.is_some() {
                        " (orthographic)"
                    } else {
                        ""
                    };
                    if ui
                        .selectable_label(false, format!("camera {label}{kind}"))
                        .clicked()
                    {
                        chosen = Some(i);
                    }
                }
            });
        if let Some(i) = chosen {
            m.use_file_camera(i);
        }
    }
    let mut remove = None;
    let mut make_directional = None;
    for (i, l) in m.lights.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            ui.radio_value(&mut m.selected_light, i, format!("{}", i + 1));
            let mut c = l.color.to_array();
            ui.color_edit_button_rgb(&mut c);
            l.color = Vec3::from_array(c);
            ui.add(
                egui::DragValue::new(&mut l.intensity)
                    .range(0.0..=100.0)
                    .speed(0.05),
            );
            let mut sun = l.directional;
            if ui
                .checkbox(&mut sun, "sun")
                .on_hover_text("directional: the same direction everywhere, no fall-off")
                .changed()
            {
                make_directional = Some((i, sun));
            }
            if ui.small_button("x").clicked() {
                remove = Some(i);
            }
        });
        ui.horizontal(|ui| {
            for v in [&mut l.position.x, &mut l.position.y, &mut l.position.z] {
                ui.add(egui::DragValue::new(v).speed(0.01));
            }
            // Its own angular diameter (exact shadows' penumbrae), or the panel's light angle.
            let mut own = l.angle.is_some();
            if ui
                .checkbox(&mut own, "own angle")
                .on_hover_text("this light's angular diameter instead of the light angle above")
                .changed()
            {
                l.angle = own.then_some(l.angle.unwrap_or(1.0));
            }
            if let Some(a) = &mut l.angle {
                let max = relief_render::MAX_LIGHT_ANGLE;
                ui.add(
                    egui::DragValue::new(a)
                        .range(0.0..=max)
                        .speed(0.05)
                        .suffix("°"),
                );
            }
            if !l.directional {
                // A sphere light: its angle follows its distance (overrides the angle).
                let mut sphere = l.radius.is_some();
                if ui
                    .checkbox(&mut sphere, "sphere")
                    .on_hover_text("a sphere of this radius: nearer points see it wider")
                    .changed()
                {
                    l.radius = sphere.then_some(l.radius.unwrap_or(0.05));
                }
                if let Some(r) = &mut l.radius {
                    ui.add(egui::DragValue::new(r).range(0.001..=10.0).speed(0.002));
                }
            }
        });
    }
    if let Some((i, sun)) = make_directional {
        m.set_directional(i, sun);
    }
    if let Some(i) = remove {
        m.lights.remove(i);
        m.selected_light = m.selected_light.min(m.lights.len().saturating_sub(1));
    }
    if m.lights.len() < relief_render::MAX_LIGHTS && ui.button("add light").clicked() {
        m.lights.push(Light::default_light());
        m.selected_light = m.lights.len() - 1;
    }
    ui.separator();
    if let Some(msg) = &m.message {
        ui.colored_label(egui::Color32::from_rgb(255, 200, 120), msg);
    }
    if m.a.uv_scale != glam::Vec2::ONE || (m.split.is_some() && m.b.uv_scale != glam::Vec2::ONE) {
        for w in &m.seams {
            ui.colored_label(
                egui::Color32::from_rgb(255, 200, 120),
                format!("warning: {w}"),
            );
        }
    }
    ui.small("drag: orbit · shift/middle-drag: pan · wheel: zoom · right-drag: move light");
    ui.small("F frame · R reset · 1-7 technique · D debug view · S shadows · M measure accuracy · P/F12 screenshot · Esc quit");
}
