//! Frame pacing: the render scale while the view moves, the ambient occlusion bakes spread over
//! frames, and frame times (GPU timestamps where the adapter has them).

use super::*;
use relief_render::Gpu;
use std::sync::Arc;

/// The render scale a frame is drawn at: the `chosen` one, or with `adaptive` half of it (not
/// below MIN_RENDER_SCALE) while the view is `moving`, if frames at the chosen one were `slow`.
pub fn frame_scale(chosen: f32, adaptive: bool, moving: bool, slow: bool) -> f32 {
    if adaptive && moving && slow {
        (chosen * 0.5).max(MIN_RENDER_SCALE)
    } else {
        chosen
    }
}

/// How long after the last change of a height scale or ambient occlusion radius the viewer
/// draws only ambient occlusion drafts: a slider being dragged changes it at every frame, and
/// each value would start a bake of its own (about 1.3 s for a 1024² map at the default radius
/// on lavapipe, more at larger radii).
pub const AO_SETTLE_SECONDS: f32 = 0.3;

/// The work a draft bake may take ([`relief_render::BakePacing`]'s texel steps): about 60 ms
/// on lavapipe (a 128² draft of a 1024² map at the default radius).
pub const DRAFT_BAKE_WORK: f64 = 1e6;

/// Spreads the ambient occlusion bakes over frames ([`relief_render::BakePacing`]): while the
/// height scales or radii are still changing, drafts alone; then bands of the full bake, each
/// sized from how long the last one took so that a frame with a band takes about
/// [`BAKE_FRAME_MS`] (or twice a plain frame, if that is longer), on a software rasteriser as
/// on a GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct BakePacer {
    /// The work of the next band.
    pub band: f64,
    /// A frame's time without baking (ms), what a band's time is measured against: the scene
    /// passes' GPU time where timestamp queries give it (they leave the bakes out), else the
    /// last frame's that baked nothing.
    pub plain_ms: f32,
}

/// The frame time a band of a bake aims at (ms): the viewer stays at about 10 frames a second
/// while it bakes.
pub const BAKE_FRAME_MS: f32 = 100.0;

impl Default for BakePacer {
    fn default() -> Self {
        BakePacer {
            band: DRAFT_BAKE_WORK,
            plain_ms: 30.0,
        }
    }
}

impl BakePacer {
    /// The pacing of the next frame's bakes: no bands while `settling`.
    pub fn pacing(&self, settling: bool) -> relief_render::BakePacing {
        relief_render::BakePacing {
            draft: DRAFT_BAKE_WORK,
            band: if settling { 0.0 } else { self.band },
        }
    }

    /// After a frame that took `frame_ms` and baked `work`, its scene passes `scene_ms` on
    /// the GPU if known: a frame with no work gives the plain time; one with some sets the next
    /// band to the work that, at the rate measured, fills the target frame time, within half
    /// and twice the last band.
    pub fn frame_done(&mut self, frame_ms: f32, work: f64, scene_ms: Option<f32>) {
        if let Some(ms) = scene_ms {
            self.plain_ms = ms;
        }
        if work <= 0.0 {
            if scene_ms.is_none() {
                self.plain_ms = frame_ms;
            }
            return;
        }
        let target = BAKE_FRAME_MS.max(2.0 * self.plain_ms);
        let spent = (frame_ms - self.plain_ms).max(1.0) as f64;
        let next = work / spent * (target - self.plain_ms) as f64;
        self.band = next.clamp(self.band * 0.5, self.band * 2.0).max(1e4);
    }
}

/// The scene's size in pixels drawn at `scale` of a `w`×`h` viewport (at least 1×1).
pub fn scaled_size(w: u32, h: u32, scale: f32) -> (u32, u32) {
    let s = |n: u32| ((n as f32 * scale).round() as u32).clamp(1, n.max(1));
    (s(w), s(h))
}

/// Frame timing shown in the panel.
#[derive(Clone, Copy, Default)]
pub(super) struct Stats {
    pub(super) frame_ms: f32,
    pub(super) render_ms: f32,
    /// GPU time of the scene passes, from timestamp queries (`None`: the adapter has none).
    pub(super) gpu_ms: Option<f32>,
    /// The scene's size in pixels as drawn, and on screen (they differ below render scale 1).
    pub(super) drawn: (u32, u32),
    pub(super) shown: (u32, u32),
    /// An ambient occlusion bake is unfinished and its draft is shown, and its share done.
    pub(super) baking: bool,
    pub(super) bake_progress: f32,
}

/// Timestamp queries around the scene passes, read back without stalling: a frame's result is
/// picked up on a later frame, once its buffer has mapped.
pub(super) struct GpuTimer {
    pub(super) set: wgpu::QuerySet,
    pub(super) resolve: wgpu::Buffer,
    pub(super) read: wgpu::Buffer,
    /// The read buffer is mapped or being mapped: do not write it this frame.
    pub(super) in_flight: bool,
    pub(super) mapped: Arc<std::sync::atomic::AtomicBool>,
    pub(super) period_ns: f32,
}

impl GpuTimer {
    pub(super) fn new(gpu: &Gpu) -> Option<GpuTimer> {
        if !gpu
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return None;
        }
        let buffer = |usage, label| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(GpuTimer {
            set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("relief view timing"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                "relief view timing resolve",
            ),
            read: buffer(
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                "relief view timing read",
            ),
            in_flight: false,
            mapped: Arc::new(std::sync::atomic::AtomicBool::new(false)),
            period_ns: gpu.queue.get_timestamp_period(),
        })
    }

    /// The last finished measurement, if one has arrived since the previous call.
    pub(super) fn poll(&mut self) -> Option<f32> {
        if !self.in_flight || !self.mapped.load(std::sync::atomic::Ordering::Acquire) {
            return None;
        }
        let ms = {
            let view = self.read.slice(..).get_mapped_range().ok()?;
            let t: &[u64] = bytemuck::cast_slice(&view);
            t[1].saturating_sub(t[0]) as f32 * self.period_ns / 1e6
        };
        self.read.unmap();
        self.in_flight = false;
        self.mapped
            .store(false, std::sync::atomic::Ordering::Release);
        Some(ms)
    }
}
