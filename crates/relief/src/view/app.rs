//! The winit application: the window and its surface, input, drawing the scene (split A/B) and
//! the panel, screenshots.

use super::*;
use anyhow::{anyhow, Context, Result};
use glam::{Mat4, Vec2, Vec3};
use relief_render::{
    Gpu, GpuMaterial, GpuMesh, Light, Object, Renderer, Scene, Shading, Shadows, Technique,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Makes `slot` hold a `size` texture of `format` and `usage` (and its view), creating it where
/// it is missing or of another size; returns whether it did.
pub(super) fn keep_sized(
    slot: &mut Option<(wgpu::Texture, wgpu::TextureView)>,
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> bool {
    if slot.as_ref().map(|(t, _)| (t.width(), t.height())) == Some((width, height)) {
        return false;
    }
    let t = relief_render::offscreen::target_texture(device, label, (width, height), format, usage);
    let v = t.create_view(&Default::default());
    *slot = Some((t, v));
    true
}

/// What the scene drawn into the viewer's scene texture shows: when it is the same, the texture is
/// shown again without drawing.
#[derive(Clone, PartialEq)]
pub(super) struct SceneKey {
    pub(super) orbit: Orbit,
    pub(super) lights: Vec<Light>,
    pub(super) a: Shading,
    pub(super) b: Shading,
    pub(super) split: Option<f32>,
    pub(super) size: (u32, u32),
    pub(super) uploads: u64,
    pub(super) env_on: bool,
}

/// Everything that needs the window and the GPU.
pub(super) struct Running {
    pub(super) window: Arc<winit::window::Window>,
    pub(super) surface: wgpu::Surface<'static>,
    pub(super) config: wgpu::SurfaceConfiguration,
    pub(super) gpu: Gpu,
    pub(super) renderer: Renderer,
    pub(super) egui_state: egui_winit::State,
    pub(super) egui_renderer: egui_wgpu::Renderer,
    /// The frame is drawn here, then copied to the window: a screenshot reads the same pixels.
    pub(super) frame: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// The scene is drawn here (at the render scale), then onto the frame; it is kept, and
    /// drawn again only when `scene_key` changes.
    pub(super) scaled: Option<(wgpu::Texture, wgpu::TextureView)>,
    pub(super) scene_key: Option<SceneKey>,
    /// Whether this frame drew the scene (not only the panel).
    pub(super) scene_fresh: bool,
    /// Counts the mesh and material uploads (a new upload is a new scene).
    pub(super) uploads: u64,
    pub(super) upscaler: relief_render::Upscaler,
    /// The camera and lights of the last frame, and when they last changed.
    pub(super) last_view: (Orbit, Vec<Vec3>),
    pub(super) moved_at: Instant,
    /// Whether the last frame drawn at the chosen render scale took over ADAPTIVE_FRAME_MS.
    pub(super) slow: bool,
    /// Whether the last frame was drawn at the chosen render scale.
    pub(super) at_chosen_scale: bool,
    /// Whether the last frame built a material's exact fields (GpuMaterial::deferred): its
    /// time says nothing of the view's, so it does not make the view count as slow.
    pub(super) built_fields: bool,
    /// The height scales and ambient occlusion radii (A, B) of the last frame, when they last
    /// changed, and the bakes' pacing.
    pub(super) last_ao: [(f32, f32); 2],
    pub(super) ao_changed_at: Option<Instant>,
    pub(super) pacer: BakePacer,
    pub(super) mesh: Option<GpuMesh>,
    pub(super) material: Option<GpuMaterial>,
    /// [`Model::environment`] uploaded.
    pub(super) environment: Option<relief_render::GpuEnvironment>,
    /// The uploads of [`Model::extra`].
    pub(super) extra: Vec<(GpuMesh, GpuMaterial)>,
    /// The uploads of [`Model::props`] (once: they never change).
    pub(super) props: Option<Vec<(GpuMesh, GpuMaterial)>>,
    pub(super) last: Instant,
    pub(super) last_reload_check: Instant,
    /// When the window loop started (for --seconds).
    pub(super) started: Instant,
    /// A frame is wanted now (input, a resize, an animation, egui), or at `repaint_at`
    /// (egui's delayed repaints, the return to full resolution after motion). Otherwise the
    /// viewer sleeps: a software rasteriser would spend every core redrawing an unchanged scene.
    pub(super) dirty: bool,
    pub(super) repaint_at: Option<Instant>,
    /// --seconds is up and a screenshot is wanted: one last frame writes it.
    pub(super) finishing: bool,
    pub(super) stats: Stats,
    pub(super) timer: Option<GpuTimer>,
    pub(super) frames: u32,
}

pub(super) struct App {
    pub(super) args: ViewArgs,
    pub(super) model: Model,
    pub(super) running: Option<Running>,
    pub(super) result: Result<()>,
    pub(super) screenshots: u32,
    /// Devices lost so far (each replaced by a new one, up to [`MAX_DEVICE_LOSSES`]).
    pub(super) device_losses: u32,
}

/// The GPU devices the viewer replaces before it gives up (a driver that keeps resetting).
const MAX_DEVICE_LOSSES: u32 = 3;

/// Fault injection for the tests: `RELIEF_TEST_LOSE_DEVICE_AT_FRAME=N` destroys the device
/// once, after the N-th frame, as a driver reset would lose it.
fn lose_device_for_test(frames: u32) -> bool {
    static DONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let at = std::env::var("RELIEF_TEST_LOSE_DEVICE_AT_FRAME")
        .ok()
        .and_then(|v| v.parse::<u32>().ok());
    at == Some(frames) && !DONE.swap(true, std::sync::atomic::Ordering::Relaxed)
}

impl App {
    pub(super) fn start(&mut self, el: &winit::event_loop::ActiveEventLoop) -> Result<()> {
        let attrs = winit::window::Window::default_attributes()
            .with_title("relief")
            .with_inner_size(winit::dpi::LogicalSize::new(
                self.args.size.0 as f64,
                self.args.size.1 as f64,
            ));
        let window = Arc::new(el.create_window(attrs).context("cannot open a window")?);
        self.start_on(el, window)
    }

    /// Opens a device for `window` and everything drawn with it; the scene's uploads follow on
    /// the first frame. Also what replaces a lost device ([`App::replace_lost_device`]).
    fn start_on(
        &mut self,
        el: &winit::event_loop::ActiveEventLoop,
        window: Arc<winit::window::Window>,
    ) -> Result<()> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = self.args.scene.backend.backends();
        // GL presents through the window system's EGL display: without the window's display
        // handle its adapter is surfaceless and cannot present to the window (no adapter found).
        desc.display = Some(Box::new(el.owned_display_handle()));
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .context("cannot create a drawing surface for the window")?;
        let gpu = Gpu::with_instance(instance, self.args.scene.backend, Some(&surface))?;
        if self.args.verbose {
            eprintln!("{}", gpu.describe());
        }
        self.model.hits_renderable = gpu.renders_into(relief_render::accuracy::HIT_FORMAT);
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the window surface offers no format"))?;
        // The frame is copied to the window where its surface allows (Vulkan), else drawn onto
        // it (GL's surface takes no copies).
        let copy_to_surface = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
        let config = wgpu::SurfaceConfiguration {
            usage: if copy_to_surface {
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST
            } else {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            },
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let renderer = Renderer::new(&gpu, format, self.args.msaa);
        let ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.max_texture_size() as usize),
        );
        let egui_renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let timer = GpuTimer::new(&gpu);
        let upscaler = relief_render::Upscaler::new(&gpu.device, format);
        let environment = match &self.model.environment {
            Some(e) => Some(relief_render::GpuEnvironment::new(&gpu, e)?),
            None => None,
        };
        self.running = Some(Running {
            window,
            surface,
            config,
            gpu,
            renderer,
            egui_state,
            egui_renderer,
            frame: None,
            scaled: None,
            scene_key: None,
            scene_fresh: true,
            uploads: 0,
            upscaler,
            last_view: (
                self.model.orbit,
                self.model.lights.iter().map(|l| l.position).collect(),
            ),
            moved_at: Instant::now(),
            slow: false,
            at_chosen_scale: true,
            built_fields: false,
            last_ao: [
                (self.model.a.height_scale, self.model.a.ao_radius),
                (self.model.b.height_scale, self.model.b.ao_radius),
            ],
            ao_changed_at: None,
            pacer: BakePacer::default(),
            mesh: None,
            material: None,
            environment,
            extra: Vec::new(),
            props: None,
            last: Instant::now(),
            last_reload_check: Instant::now(),
            started: Instant::now(),
            dirty: true,
            repaint_at: None,
            finishing: false,
            stats: Stats::default(),
            timer,
            frames: 0,
        });
        Ok(())
    }

    /// One frame: input and panel (egui), scene (A, and B right of the divider), panel on top,
    /// copy to the window. Returns whether to exit.
    pub(super) fn frame(&mut self) -> Result<bool> {
        let strict = self.args.scene.strict;
        let r = self.running.as_mut().unwrap();
        if r.gpu.lost().is_some() {
            // Nothing can be drawn on it: the event loop replaces it.
            return Ok(false);
        }
        if lose_device_for_test(r.frames) {
            r.gpu.device.destroy();
        }
        let m = &mut self.model;
        let now = Instant::now();
        // The ambient occlusion bakes' work this frame, if it drew the scene (BakePacer).
        let mut bake_work: Option<f64> = None;
        // Frames are drawn on demand, so the time since the last one may be an idle gap: an
        // animation advances by at most a tenth of a second per frame.
        let dt = now.duration_since(r.last).as_secs_f32().min(0.1);
        r.last = now;
        r.dirty = false;
        m.animate(dt);
        m.reload_changed();
        // Not while a button is held: dragging the height-scale slider would upload the
        // material at every step.
        if !r.egui_state.egui_ctx().input(|i| i.pointer.any_down()) {
            m.follow_height_scale();
        }
        // Uploads after loads. A material over the device limit is an error in the panel.
        if m.mesh_dirty || r.mesh.is_none() {
            r.uploads += 1;
            match GpuMesh::new(&r.gpu, &m.mesh, &m.mesh_name) {
                Ok(g) => r.mesh = Some(g),
                Err(e) => m.message = Some(e.to_string()),
            }
            r.extra.clear();
            for (i, (mesh, material)) in m.extra.iter_mut().enumerate() {
                let name = format!("{} (material {})", m.mesh_name, i + 2);
                if !strict {
                    material.fit_within(r.gpu.max_texture_size());
                }
                match GpuMesh::new(&r.gpu, mesh, &name)
                    .and_then(|g| Ok((g, GpuMaterial::deferred(&r.gpu, material)?)))
                {
                    Ok(g) => r.extra.push(g),
                    Err(e) => m.message = Some(e.to_string()),
                }
            }
            m.mesh_dirty = false;
        }
        if r.props.is_none() {
            match crate::render::upload_props(&r.gpu, &mut m.props, strict) {
                Ok((p, notes)) => {
                    if !notes.is_empty() {
                        m.message = Some(format!("warning: {}", notes.join("; ")));
                    }
                    r.props = Some(p);
                }
                Err(e) => {
                    m.message = Some(e.to_string());
                    r.props = Some(Vec::new());
                }
            }
        }
        if std::mem::take(&mut m.env_dirty) {
            if let Some(env) = &m.environment {
                r.uploads += 1;
                match relief_render::GpuEnvironment::new(&r.gpu, env) {
                    Ok(g) => r.environment = Some(g),
                    Err(e) => m.message = Some(e.to_string()),
                }
            }
        }
        if m.material_dirty || r.material.is_none() {
            r.uploads += 1;
            let notes = if strict {
                Vec::new()
            } else {
                m.material.fit_within(r.gpu.max_texture_size())
            };
            if !notes.is_empty() {
                m.message = Some(format!("warning: {}", notes.join("; ")));
            }
            match GpuMaterial::deferred(&r.gpu, &m.material) {
                Ok(g) => r.material = Some(g),
                Err(e) => m.message = Some(e.to_string()),
            }
            m.material_dirty = false;
        }
        let (w, h) = (r.config.width, r.config.height);
        let ppp = r.window.scale_factor() as f32;

        // --- egui: panel and input ---
        let raw = r.egui_state.take_egui_input(&r.window);
        let mut quit = false;
        let mut screenshot = false;
        let show_panel = self.args.panel;
        // The last frame of --frames or --seconds bakes whole (its screenshot is the finished
        // picture), so its panel does not say a bake is under way.
        let last_frame = self.args.frames.is_some_and(|n| r.frames + 1 >= n) || r.finishing;
        let stats = &Stats {
            baking: r.stats.baking && !last_frame,
            ..r.stats
        };
        let mut scene_rect =
            egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w as f32 / ppp, h as f32 / ppp));
        let mut full = r.egui_state.egui_ctx().clone().run_ui(raw, |ui| {
            let ctx = ui.ctx().clone();
            for f in ctx.input(|i| i.raw.dropped_files.clone()) {
                let _ = m.load_dropped(f.path(), None);
            }
            if show_panel {
                egui::Panel::right("panel")
                    .default_size(300.0)
                    .show(ui, |ui| {
                        egui::ScrollArea::vertical().show(ui, |ui| panel_ui(ui, m, stats));
                    });
            }
            egui::CentralPanel::no_frame().show(ui, |ui| {
                let rect = ui.max_rect();
                scene_rect = rect;
                let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
                let shift = ctx.input(|i| i.modifiers.shift);
                let d = resp.drag_delta();
                let delta = Vec2::new(d.x, d.y);
                let aspect = rect.width() / rect.height().max(1.0);
                // The divider: grab within 6 points of it.
                let mut on_divider = false;
                if let Some(f) = m.split {
                    let x = rect.left() + f * rect.width();
                    let near = resp
                        .interact_pointer_pos()
                        .or(resp.hover_pos())
                        .is_some_and(|p| (p.x - x).abs() < 6.0);
                    if near && resp.dragged_by(egui::PointerButton::Primary) {
                        on_divider = true;
                        if let Some(p) = resp.interact_pointer_pos() {
                            m.split = Some(((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0));
                        }
                    }
                    ui.painter().line_segment(
                        [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                        egui::Stroke::new(2.0, egui::Color32::WHITE),
                    );
                    let label = |t: &Shading| format!("{} ", t.technique.name());
                    ui.painter().text(
                        egui::pos2(x - 8.0, rect.top() + 8.0),
                        egui::Align2::RIGHT_TOP,
                        label(&m.a),
                        egui::FontId::proportional(16.0),
                        egui::Color32::WHITE,
                    );
                    ui.painter().text(
                        egui::pos2(x + 8.0, rect.top() + 8.0),
                        egui::Align2::LEFT_TOP,
                        label(&m.b),
                        egui::FontId::proportional(16.0),
                        egui::Color32::WHITE,
                    );
                }
                if !on_divider {
                    if resp.dragged_by(egui::PointerButton::Middle)
                        || (shift && resp.dragged_by(egui::PointerButton::Primary))
                    {
                        m.orbit.pan(delta, rect.height());
                    } else if resp.dragged_by(egui::PointerButton::Primary) {
                        m.orbit.rotate(delta);
                    } else if resp.dragged_by(egui::PointerButton::Secondary) {
                        if let Some(p) = resp.interact_pointer_pos() {
                            let ndc = Vec2::new(
                                (p.x - rect.left()) / rect.width() * 2.0 - 1.0,
                                1.0 - (p.y - rect.top()) / rect.height() * 2.0,
                            );
                            m.drag_light(ndc, aspect);
                        }
                    }
                }
                if resp.hovered() {
                    let scroll = ctx.input(|i| i.smooth_scroll_delta.y);
                    if scroll != 0.0 {
                        m.orbit.zoom(scroll);
                    }
                }
                // Light markers.
                let cam = m.orbit.camera();
                for (i, l) in m.lights.iter().enumerate() {
                    let at = m.light_marker(l);
                    if let Some(p) = project(&cam, aspect, at, rect.width(), rect.height()) {
                        let c = (l.color / l.color.max_element().max(1e-3)) * 255.0;
                        let pos = egui::pos2(rect.left() + p.x, rect.top() + p.y);
                        let color = egui::Color32::from_rgb(c.x as u8, c.y as u8, c.z as u8);
                        ui.painter().circle_filled(pos, 5.0, color);
                        if i == m.selected_light {
                            ui.painter().circle_stroke(
                                pos,
                                9.0,
                                egui::Stroke::new(1.5, egui::Color32::WHITE),
                            );
                        }
                    }
                }
            });
            // Keys (not while typing into a panel field).
            if !ctx.egui_wants_keyboard_input() {
                ctx.input(|i| {
                    use egui::Key;
                    let keys = [
                        Key::Num1,
                        Key::Num2,
                        Key::Num3,
                        Key::Num4,
                        Key::Num5,
                        Key::Num6,
                        Key::Num7,
                        Key::Num8,
                        Key::Num9,
                    ];
                    for (k, t) in keys.iter().zip(Technique::ALL) {
                        if i.key_pressed(*k) {
                            m.a.technique = *t;
                        }
                    }
                    if i.key_pressed(Key::D) {
                        let at = CYCLED_VIEWS
                            .iter()
                            .position(|v| *v == m.a.debug)
                            .unwrap_or(0);
                        m.a.debug = CYCLED_VIEWS[(at + 1) % CYCLED_VIEWS.len()];
                    }
                    if i.key_pressed(Key::S) {
                        let at = Shadows::ALL.iter().position(|v| *v == m.a.shadows);
                        m.a.shadows = Shadows::ALL[(at.unwrap_or(0) + 1) % Shadows::ALL.len()];
                    }
                    if i.key_pressed(Key::F) {
                        m.frame_mesh();
                    }
                    if i.key_pressed(Key::M) {
                        match m.accuracy_unavailable() {
                            None => m.measure = true,
                            Some(why) => m.message = Some(format!("cannot measure: {why}")),
                        }
                    }
                    if i.key_pressed(Key::R) {
                        m.reset_view();
                    }
                    if i.key_pressed(Key::P) || i.key_pressed(Key::F12) {
                        screenshot = true;
                    }
                    if i.key_pressed(Key::Escape) {
                        quit = true;
                    }
                });
            }
        });
        r.egui_state
            .handle_platform_output(&r.window, full.platform_output);
        let shapes = std::mem::take(&mut full.shapes);
        let jobs = r
            .egui_state
            .egui_ctx()
            .tessellate(shapes, full.pixels_per_point);

        // --- the frame texture ---
        keep_sized(
            &mut r.frame,
            &r.gpu.device,
            "relief view frame",
            (w, h),
            r.config.format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let (frame_tex, frame_view) = r.frame.as_ref().unwrap();
        let t_render = Instant::now();
        let mut encoder = r
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        if let (Some(mesh), Some(material)) = (&r.mesh, &r.material) {
            let props = r.props.as_deref().unwrap_or_default();
            // Every object casts shadows (the relief's from the bottom of its relief: see
            // relief_render::shadow).
            // The relief's parts tile with --uv-scale; the --add objects keep their own UVs.
            let objects: Vec<Object> = std::iter::once((mesh, material, Mat4::IDENTITY, true))
                .chain(
                    r.extra
                        .iter()
                        .map(|(m, mat)| (m, mat, Mat4::IDENTITY, true)),
                )
                .chain(
                    props
                        .iter()
                        .zip(&m.props)
                        .map(|((g, mat), p)| (g, mat, p.model, false)),
                )
                .map(|(mesh, material, model, tiles)| Object {
                    mesh,
                    material,
                    model,
                    casts_shadow: true,
                    tiles,
                })
                .collect();
            // The scene fills the area left of the panel.
            let viewport = [
                (scene_rect.left() * ppp).round() as u32,
                (scene_rect.top() * ppp).round() as u32,
                ((scene_rect.width() * ppp).round() as u32).max(1),
                ((scene_rect.height() * ppp).round() as u32).max(1),
            ];
            // Its resolution: the chosen one, or half of it while the camera or a light moves
            // (and for a quarter of a second after) if frames at the chosen one are slow.
            let view_now = (m.orbit, m.lights.iter().map(|l| l.position).collect());
            if view_now != r.last_view {
                r.moved_at = now;
                r.last_view = view_now;
            }
            if r.at_chosen_scale && r.scene_fresh && !r.stats.baking && !r.built_fields {
                // The last frame drew the scene at the chosen resolution: was that slow?
                r.slow = r.stats.frame_ms.max(r.stats.gpu_ms.unwrap_or(0.0)) > ADAPTIVE_FRAME_MS;
            }
            let moving = now.duration_since(r.moved_at).as_secs_f32() < 0.25;
            let scale = frame_scale(m.render_scale, m.adaptive_resolution, moving, r.slow);
            r.at_chosen_scale = scale == m.render_scale;
            let (dw, dh) = scaled_size(viewport[2], viewport[3], scale);
            // Ambient occlusion bakes: drafts alone while a height scale or radius moves.
            let ao_now = [
                (m.a.height_scale, m.a.ao_radius),
                (m.b.height_scale, m.b.ao_radius),
            ];
            if ao_now != r.last_ao {
                r.ao_changed_at = Some(now);
                r.last_ao = ao_now;
            }
            let settling = r
                .ao_changed_at
                .is_some_and(|t| now.duration_since(t).as_secs_f32() < AO_SETTLE_SECONDS);
            // A screenshot's frame (the last of --frames or --seconds, or P) bakes whole.
            let shot =
                screenshot || self.args.frames.is_some_and(|n| r.frames + 1 >= n) || r.finishing;
            let pacing = (!shot).then(|| r.pacer.pacing(settling));
            r.renderer.set_ao_bake_pacing(pacing);
            r.stats.drawn = (dw, dh);
            r.stats.shown = (viewport[2], viewport[3]);
            if keep_sized(
                &mut r.scaled,
                &r.gpu.device,
                "relief view scene",
                (dw, dh),
                r.config.format,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            ) {
                r.scene_key = None;
            }
            let (_, target) = r.scaled.as_ref().unwrap();
            // The scene is drawn again only when something it shows changed: hovering over the
            // panel or typing into it repaints the panel alone.
            let key = SceneKey {
                orbit: m.orbit,
                lights: m.lights.clone(),
                a: m.a,
                b: m.b,
                split: m.split,
                size: (dw, dh),
                uploads: r.uploads,
                env_on: m.env_on,
            };
            // An unfinished bake is drawn on (or its draft replaced) in another frame.
            r.scene_fresh = r.scene_key.as_ref() != Some(&key) || r.stats.baking;
            // Whether this frame will build the material's exact fields (the renderer does, on
            // the first draw that reads them).
            r.built_fields = (m.a.reads_exact_fields() || m.b.reads_exact_fields())
                && objects.iter().any(|o| o.material.exact_fields().is_none());
            let base = Scene {
                objects: &objects,
                camera: m.orbit.camera(),
                lights: &m.lights,
                environment: r.environment.as_ref().filter(|_| m.env_on),
                shading: m.a,
                clear: m.background,
                scissor: None,
                viewport: None,
            };
            if std::mem::take(&mut m.measure) {
                let shadings: Vec<(&str, Shading)> = match m.split {
                    Some(_) => vec![("A ", m.a), ("B ", m.b)],
                    None => vec![("", m.a)],
                };
                let size = accuracy_size(viewport[2], viewport[3]);
                let rays = m.reference_rays();
                match measure_accuracy(&r.gpu, &base, &shadings, &m.material.height, size, rays) {
                    Ok(accuracy) => {
                        if self.args.verbose {
                            for line in &accuracy.lines {
                                eprintln!("accuracy: {line}");
                            }
                        }
                        m.accuracy = Some((m.accuracy_key(), accuracy));
                        m.heatmap_textures.clear();
                    }
                    Err(e) => m.message = Some(format!("{e:#}")),
                }
                // The panel shows the result in the next frame.
                r.dirty = true;
            }
            // Timestamps: the start of the first scene pass and the end of the last one.
            let timer = r.timer.as_ref().filter(|t| !t.in_flight && r.scene_fresh);
            if r.scene_fresh {
                let stamp = |begin: bool, end: bool| {
                    timer.map(|t| wgpu::RenderPassTimestampWrites {
                        query_set: &t.set,
                        beginning_of_pass_write_index: begin.then_some(0),
                        end_of_pass_write_index: end.then_some(1),
                    })
                };
                let split = m.split;
                r.renderer
                    .render_timed(&mut encoder, target, &base, stamp(true, split.is_none()));
                if let Some(f) = split {
                    let x = (f * dw as f32).round() as u32;
                    let b = Scene {
                        shading: m.b,
                        scissor: Some([x.min(dw), 0, dw.saturating_sub(x), dh]),
                        ..base
                    };
                    r.renderer
                        .render_timed(&mut encoder, target, &b, stamp(false, true));
                }
                r.scene_key = Some(key);
            }
            let bake = r.renderer.take_bake_report();
            if r.scene_fresh {
                r.stats.baking = bake.drew_draft;
                r.stats.bake_progress = bake.progress;
                bake_work = Some(bake.work);
            }
            // Onto the frame over the scene's area, stretched if drawn smaller (at render scale
            // 1, texel for texel).
            r.upscaler.draw(
                &r.gpu.device,
                &mut encoder,
                target,
                frame_view,
                viewport,
                base.clear,
            );
            if let Some(t) = timer {
                encoder.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
                encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.read, 0, 16);
            }
        }
        let timed =
            r.timer.as_ref().is_some_and(|t| !t.in_flight) && r.mesh.is_some() && r.scene_fresh;
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: full.pixels_per_point,
        };
        // Drained: epaint checks (in debug builds) that every delta was applied.
        let mut textures = std::mem::take(&mut full.textures_delta);
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                r.egui_renderer
                    .update_texture(&r.gpu.device, &r.gpu.queue, id, &delta);
            }
        }
        r.egui_renderer
            .update_buffers(&r.gpu.device, &r.gpu.queue, &mut encoder, &jobs, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: frame_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            r.egui_renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        for id in textures.free.drain() {
            r.egui_renderer.free_texture(&id);
        }
        // To the window.
        let surface_tex = match r.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                r.surface.configure(&r.gpu.device, &r.config);
                None
            }
            _ => None,
        };
        if let Some(st) = &surface_tex {
            if (st.texture.width(), st.texture.height()) == (w, h) {
                if r.config.usage.contains(wgpu::TextureUsages::COPY_DST) {
                    encoder.copy_texture_to_texture(
                        frame_tex.as_image_copy(),
                        st.texture.as_image_copy(),
                        wgpu::Extent3d {
                            width: w,
                            height: h,
                            depth_or_array_layers: 1,
                        },
                    );
                } else {
                    // Texel for texel: each pixel centre samples its texel's centre.
                    let view = st.texture.create_view(&Default::default());
                    r.upscaler.draw(
                        &r.gpu.device,
                        &mut encoder,
                        frame_view,
                        &view,
                        [0, 0, w, h],
                        [0.0, 0.0, 0.0, 1.0],
                    );
                }
            }
        }
        r.gpu.queue.submit([encoder.finish()]);
        if let Some(t) = r.timer.as_mut() {
            if timed {
                t.in_flight = true;
                let flag = t.mapped.clone();
                t.read.slice(..).map_async(wgpu::MapMode::Read, move |res| {
                    if res.is_ok() {
                        flag.store(true, std::sync::atomic::Ordering::Release);
                    }
                });
            }
            let _ = r.gpu.device.poll(wgpu::PollType::Poll);
            if let Some(ms) = t.poll() {
                r.stats.gpu_ms = Some(ms);
            }
        }
        if let Some(st) = surface_tex {
            r.window.pre_present_notify();
            r.gpu.queue.present(st);
        }
        r.stats.render_ms = t_render.elapsed().as_secs_f32() * 1e3;
        r.stats.frame_ms = now.elapsed().as_secs_f32() * 1e3;
        if let Some(work) = bake_work {
            r.pacer.frame_done(r.stats.frame_ms, work, r.stats.gpu_ms);
        }
        r.frames += 1;
        // What asks for the next frame: egui (at once, or after a delay), animated lights, and
        // the return to the chosen resolution once the view has stopped moving.
        let egui_delay = full
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay);
        let mut later = |at: Instant| {
            r.repaint_at = Some(r.repaint_at.map_or(at, |t| t.min(at)));
        };
        match egui_delay {
            Some(d) if d.is_zero() => r.dirty = true,
            Some(d) if d < std::time::Duration::from_secs(3600) => later(now + d),
            _ => {}
        }
        // An unfinished bake: its next band at once, or once the sliders have settled.
        if r.stats.baking {
            match r.ao_changed_at {
                Some(t) if now.duration_since(t).as_secs_f32() < AO_SETTLE_SECONDS => {
                    later(t + std::time::Duration::from_secs_f32(AO_SETTLE_SECONDS + 0.01))
                }
                _ => r.dirty = true,
            }
        }
        if !r.at_chosen_scale {
            later(r.moved_at + std::time::Duration::from_millis(300));
        }
        if m.orbit_lights || m.spin {
            r.dirty = true;
        }

        let done = self.args.frames.is_some_and(|n| r.frames >= n) || r.finishing;
        if screenshot || (done && self.args.screenshot.is_some()) {
            let path = match (&self.args.screenshot, done) {
                (Some(p), true) => p.clone(),
                _ => {
                    self.screenshots += 1;
                    PathBuf::from(format!("relief-screenshot-{}.png", self.screenshots))
                }
            };
            let mut rgba = relief_render::read_texture(&r.gpu, frame_tex)?;
            if matches!(
                r.config.format,
                wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
            ) {
                for p in rgba.chunks_exact_mut(4) {
                    p.swap(0, 2);
                }
            }
            relief_core::image_io::save_png_rgba8(&path, w, h, &rgba)?;
            let msg = format!("screenshot written to {}", path.display());
            println!("{msg}");
            self.model.message = Some(msg);
        }
        Ok(quit || done)
    }
}

impl App {
    /// After the GPU device was lost (`reason`): the window stays, a new device is opened for
    /// it and the scene uploaded again, and the panel says so; after [`MAX_DEVICE_LOSSES`] the
    /// viewer ends with the error.
    fn replace_lost_device(
        &mut self,
        el: &winit::event_loop::ActiveEventLoop,
        reason: String,
    ) -> Result<()> {
        self.device_losses += 1;
        if self.device_losses > MAX_DEVICE_LOSSES {
            anyhow::bail!(
                "the GPU device was lost {} times (last: {reason}); giving up",
                self.device_losses
            );
        }
        let window = self.running.take().expect("running").window;
        self.start_on(el, window)?;
        let msg = format!(
            "the GPU device was lost ({reason}); a new one was opened and the scene uploaded again"
        );
        eprintln!("warning: {msg}");
        self.model.message = Some(msg);
        Ok(())
    }
}

impl winit::application::ApplicationHandler for App {
    fn resumed(&mut self, el: &winit::event_loop::ActiveEventLoop) {
        if self.running.is_none() {
            if let Err(e) = self.start(el) {
                self.result = Err(e);
                el.exit();
            }
        }
    }

    fn window_event(
        &mut self,
        el: &winit::event_loop::ActiveEventLoop,
        _id: winit::window::WindowId,
        event: winit::event::WindowEvent,
    ) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        if r.egui_state.on_window_event(&r.window, &event).repaint {
            r.dirty = true;
        }
        match event {
            winit::event::WindowEvent::CloseRequested => el.exit(),
            winit::event::WindowEvent::Resized(size) => {
                r.dirty = true;
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.gpu.device, &r.config);
                r.window.request_redraw();
            }
            winit::event::WindowEvent::RedrawRequested => {
                // wgpu panics on some calls to a lost device: caught, and the device replaced.
                let outcome = relief_core::guard::contain(|| self.frame());
                let lost = self.running.as_ref().and_then(|r| {
                    let _ = r.gpu.device.poll(wgpu::PollType::Poll);
                    r.gpu.lost()
                });
                let outcome = match (outcome, lost) {
                    (_, Some(reason)) => self.replace_lost_device(el, reason).map(|()| {
                        if let Some(r) = &self.running {
                            r.window.request_redraw();
                        }
                        false
                    }),
                    (Ok(frame), None) => frame,
                    (Err(panic), None) => {
                        Err(anyhow!("the viewer failed drawing a frame: {panic}"))
                    }
                };
                match outcome {
                    Ok(true) => el.exit(),
                    Ok(false) => {}
                    Err(e) => {
                        self.result = Err(e);
                        el.exit();
                    }
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, el: &winit::event_loop::ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let now = Instant::now();
        if let Some(s) = self.args.seconds {
            if r.finishing || now.duration_since(r.started).as_secs_f32() >= s {
                if !r.finishing && self.args.verbose {
                    eprintln!("drew {} frames in {s} s", r.frames);
                }
                if self.args.screenshot.is_some() {
                    // The last frame writes it, then the loop ends.
                    r.finishing = true;
                    r.window.request_redraw();
                } else {
                    el.exit();
                }
                return;
            }
        }
        // Files on disk are looked at twice a second (a few `stat`s); a change wants a frame.
        let reload_every = std::time::Duration::from_millis(500);
        if now.duration_since(r.last_reload_check) >= reload_every {
            r.last_reload_check = now;
            if self.model.changed_on_disk() {
                r.dirty = true;
            }
        }
        if r.repaint_at.is_some_and(|t| now >= t) {
            r.repaint_at = None;
            r.dirty = true;
        }
        if self.args.frames.is_some() || r.dirty {
            // --frames runs the loop flat out (tests, screenshots).
            r.window.request_redraw();
            el.set_control_flow(winit::event_loop::ControlFlow::Poll);
        } else {
            let mut wake = r.last_reload_check + reload_every;
            if let Some(t) = r.repaint_at {
                wake = wake.min(t);
            }
            if let Some(s) = self.args.seconds {
                wake = wake.min(r.started + std::time::Duration::from_secs_f32(s));
            }
            el.set_control_flow(winit::event_loop::ControlFlow::WaitUntil(wake));
        }
    }
}
