//! `relief view`: the interactive viewer (winit + egui), on the same render path as
//! `relief render`. Everything the panel edits lives in [`Model`], which needs no window, so the
//! loading and error paths are tested without one.
//!
//! Its parts: [`model`] (the scene state and its edits), [`files`] (loading, drops and hot
//! reload), [`orbit`] (the camera), [`panel`] (the egui side panel), [`accuracy`] (the panel's
//! measurement against the CPU reference), [`timing`] (frame pacing, bake pacing, GPU timers)
//! and [`app`] (the winit application: window, input, drawing, screenshots).

mod accuracy;
mod app;
mod files;
mod model;
mod orbit;
mod panel;
#[cfg(test)]
mod tests;
mod timing;

use crate::args::{SceneArgs, Size};
use accuracy::*;
use anyhow::{anyhow, bail, Context, Result};
use app::*;
use files::*;
use model::*;
use orbit::*;
use panel::*;
use relief_render::Technique;
use std::path::PathBuf;
use timing::*;

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Initial window size (logical pixels)
    #[arg(long, default_value = "1280x720", value_name = "WxH")]
    size: Size,
    /// Multisample anti-aliasing: 1 or 4
    #[arg(long, default_value = "4", value_parser = crate::render::parse_msaa, value_name = "1|4")]
    msaa: u32,
    /// Run this many frames of the window loop, then exit (for tests and screenshots)
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Run the window loop this many seconds, then exit (with -v: say how many frames it drew;
    /// an idle viewer draws only when something changes)
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    seconds: Option<f32>,
    /// With --frames or --seconds: write the window's contents (scene and panel) here before
    /// exiting
    #[arg(long, value_name = "PATH")]
    screenshot: Option<PathBuf>,
    /// Start in A/B split view: technique A left of the divider, B right of it
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    split: Vec<Technique>,
    /// Show the side panel: on or off
    #[arg(long, default_value = "on", value_parser = crate::args::parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    panel: bool,
    /// The scene's resolution as a fraction of its size on screen (each side), 0.25 to 1 (fewer
    /// pixels to shade, for software rasterisers and heavy settings), stretched to it bilinearly
    #[arg(long, default_value_t = 1.0, value_parser = parse_render_scale, allow_hyphen_values = true, value_name = "F")]
    render_scale: f32,
    /// Halve the resolution while the camera or a light moves, when frames at the chosen one take
    /// over 40 ms: on|off
    #[arg(long, default_value = "on", value_parser = crate::args::parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    adaptive_resolution: bool,
    /// Start with the camera turning about the vertical through its target (the panel's
    /// "turntable"), as `relief render --turntable` does
    #[arg(long)]
    spin: bool,
    /// Print the adapter and backend
    #[arg(short, long)]
    verbose: bool,
}

/// How fast the viewer's turntable turns the camera, radians a second (30°/s).
pub const SPIN_RATE: f32 = std::f32::consts::FRAC_PI_6;

/// The smallest render scale (`--render-scale`, the panel's slider).
pub const MIN_RENDER_SCALE: f32 = 0.25;

/// Frames slower than this at the chosen resolution are drawn at half of it while the view
/// moves (`--adaptive-resolution`): below about 25 frames a second, orbiting feels sticky.
const ADAPTIVE_FRAME_MS: f32 = 40.0;

fn parse_seconds(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

fn parse_render_scale(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (MIN_RENDER_SCALE..=1.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "render scale `{s}` is not a number in {MIN_RENDER_SCALE}..=1 (a fraction of the \
             scene's size on screen)"
        )),
    }
}

pub fn run(args: ViewArgs) -> Result<()> {
    if !(args.split.is_empty() || args.split.len() == 2) {
        bail!(
            "--split takes two techniques, A,B (got {})",
            args.split.len()
        );
    }
    if args.screenshot.is_some() && args.frames.is_none() && args.seconds.is_none() {
        bail!(
            "--screenshot needs --frames N or --seconds S (the screenshot is taken after N \
             frames or S seconds)"
        );
    }
    if let Some(p) = &args.screenshot {
        crate::args::check_output_is_not_input(p, &args.scene.input_paths())?;
    }
    args.scene.backend.check_platform()?;
    let techniques = match args.split[..] {
        [a, b] => vec![a, b],
        _ => vec![args.scene.technique],
    };
    // The panel can still switch to a technique they act on.
    for note in args.scene.unused_option_notes(&techniques) {
        eprintln!("note: {note}");
    }
    let mut model = Model::new(&args.scene)?;
    model.render_scale = args.render_scale;
    model.spin = args.spin;
    model.adaptive_resolution = args.adaptive_resolution;
    if let [a, b] = args.split[..] {
        model.a.technique = a;
        model.b.technique = b;
        model.split = Some(0.5);
    }
    let event_loop = winit::event_loop::EventLoop::new().map_err(|e| {
        anyhow!("cannot open a window ({e}); is a display available (DISPLAY / WAYLAND_DISPLAY)? Use `relief render` headless")
    })?;
    event_loop.set_control_flow(winit::event_loop::ControlFlow::Poll);
    let mut app = App {
        args,
        model,
        running: None,
        result: Ok(()),
        screenshots: 0,
        device_losses: 0,
    };
    event_loop.run_app(&mut app).context("window event loop")?;
    app.result
}
