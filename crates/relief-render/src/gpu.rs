//! Adapter and device selection.

use crate::error::ParseError;
use crate::error::{RenderError, Result};
use std::fmt;
use std::str::FromStr;

/// Which wgpu backend to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// Whatever wgpu prefers on this machine (Vulkan, Metal or DX12 first, GL last).
    #[default]
    Auto,
    /// Vulkan (lavapipe on a machine without a GPU).
    Vulkan,
    /// OpenGL core profile (or GLES) through wgpu's GL backend: the API of the tutorial.
    Gl,
    /// Metal (macOS and iOS).
    Metal,
    /// DirectX 12 (Windows).
    Dx12,
}

impl Backend {
    /// Metal and DX12 exist on their vendors' systems only; asked for elsewhere, wgpu finds no
    /// adapter, and the advice to install a driver would be wrong.
    pub fn check_platform(self) -> Result<()> {
        let only_on = match self {
            Backend::Metal if !cfg!(target_vendor = "apple") => "macOS and iOS",
            Backend::Dx12 if !cfg!(windows) => "Windows",
            _ => return Ok(()),
        };
        Err(RenderError::BackendUnavailable {
            backend: self.name(),
            only_on,
            os: std::env::consts::OS,
        })
    }

    /// Every backend.
    pub const ALL: &'static [Backend] = &[
        Backend::Auto,
        Backend::Vulkan,
        Backend::Gl,
        Backend::Metal,
        Backend::Dx12,
    ];
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Vulkan => "vulkan",
            Backend::Gl => "gl",
            Backend::Metal => "metal",
            Backend::Dx12 => "dx12",
        }
    }
    /// The wgpu backends it lets an instance use.
    pub fn backends(self) -> wgpu::Backends {
        match self {
            Backend::Auto => wgpu::Backends::all(),
            Backend::Vulkan => wgpu::Backends::VULKAN,
            Backend::Gl => wgpu::Backends::GL,
            Backend::Metal => wgpu::Backends::METAL,
            Backend::Dx12 => wgpu::Backends::DX12,
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Backend {
    type Err = ParseError;
    fn from_str(s: &str) -> Result<Self, ParseError> {
        let lower = s.to_ascii_lowercase();
        let lower = if lower == "opengl" {
            "gl".into()
        } else {
            lower
        };
        Backend::ALL
            .iter()
            .copied()
            .find(|b| b.name() == lower)
            .ok_or_else(|| ParseError {
                what: "backend",
                got: s.into(),
                expected: "auto, vulkan, gl, metal, dx12".into(),
            })
    }
}

/// An opened device: everything the renderer needs from wgpu.
pub struct Gpu {
    /// The wgpu instance the adapter came from.
    pub instance: wgpu::Instance,
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device everything is created on.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The mip builder, made on the first material load and kept: its shader module and
    /// pipelines cost far more to create (a driver compile each) than the passes they draw.
    pub(crate) mipmapper: std::sync::Mutex<Option<crate::mips::Mipmapper>>,
    /// Why the device was lost (wgpu's device-lost callback), once it has been.
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

impl Gpu {
    /// Opens a headless device on `backend`.
    ///
    /// `auto` tries the native APIs (Vulkan, Metal, DX12) first and GL only when none has an
    /// adapter: probing GL opens EGL/Wayland connections that print noise on headless machines.
    pub fn new(backend: Backend) -> Result<Gpu> {
        backend.check_platform()?;
        let instance = |backends| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            wgpu::Instance::new(desc)
        };
        if backend == Backend::Auto {
            if let Ok(gpu) = Self::with_instance(instance(wgpu::Backends::PRIMARY), backend, None) {
                return Ok(gpu);
            }
            return Self::with_instance(instance(wgpu::Backends::GL), backend, None);
        }
        Self::with_instance(instance(backend.backends()), backend, None)
    }

    /// Opens a device that can present to `surface` (the viewer).
    pub fn with_instance(
        instance: wgpu::Instance,
        backend: Backend,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Gpu> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter {
            backend: backend.name().into(),
            // wgpu's NotFound text lists every backend it did not try: noise for a user.
            detail: match e {
                wgpu::RequestAdapterError::NotFound { .. } => String::new(),
                other => format!(" ({other})"),
            },
        })?;
        // Timestamp queries are optional: `relief bench` uses them where the adapter has them.
        // With adapter-specific format features the device validates a format's usages by what
        // the adapter reports, which is what the accuracy harness checks before it renders into
        // RGBA32F (`accuracy::render_floats`; wgpu's GL backend on llvmpipe reports no
        // rendering into it, and gets a clear error instead of a validation panic).
        // BC formats where the adapter has them: KTX2 / DDS maps are then uploaded as they are.
        // 16-bit unorm formats where the adapter has them: one-channel maps (heights) are then
        // stored at a 16-bit file's precision (resources::linear_format).
        let wanted = wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TEXTURE_COMPRESSION_BC
            | wgpu::Features::TEXTURE_FORMAT_16BIT_NORM
            | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES;
        let required_features = adapter.features() & wanted;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("relief"),
            required_features,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Gpu::from_wgpu(instance, adapter, device, queue))
    }

    /// Wraps a device you made yourself (to draw relief into your own frames): relief needs no
    /// feature beyond WebGPU's defaults, uses `TIMESTAMP_QUERY` for timings where the device
    /// has it, and is bound by the device's limits (its `max_texture_dimension_2d` caps the maps,
    /// which are downscaled or refused above it).
    pub fn from_wgpu(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Gpu {
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let record = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            *record.lock().unwrap_or_else(|e| e.into_inner()) = Some(match message.trim() {
                "" => format!("{reason:?}"),
                m => format!("{reason:?}: {m}"),
            });
        });
        Gpu {
            instance,
            adapter,
            device,
            queue,
            mipmapper: std::sync::Mutex::new(None),
            lost,
        }
    }

    /// Why the device was lost, once it has been (a driver reset, a removed GPU, or
    /// `Device::destroy`): from then on every upload, target and frame is an error naming it
    /// ([`RenderError::DeviceLost`]).
    pub fn lost(&self) -> Option<String> {
        self.lost.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Runs `f` (uploads, targets, a frame) so that a lost device, before or during it, is an
    /// error naming `what` was being done rather than wgpu's panic: wgpu panics on some calls
    /// to a lost device (a buffer created mapped cannot be mapped) and, by default, on every
    /// error no scope catches. A panic of another cause is an error too ([`RenderError::Gpu`]).
    pub fn guarded<T>(&self, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        self.check_lost(what)?;
        let outcome = relief_core::guard::contain(f);
        if !matches!(outcome, Ok(Ok(_))) {
            // wgpu reports a loss (its callback) when the device is next maintained.
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
        if let Some(reason) = self.lost() {
            if !matches!(outcome, Ok(Ok(_))) {
                return Err(RenderError::DeviceLost {
                    what: what.to_owned(),
                    reason,
                });
            }
        }
        outcome.unwrap_or_else(|detail| {
            Err(RenderError::Gpu {
                what: what.to_owned(),
                detail,
            })
        })
    }

    /// An error naming `what` was being done if the device has been lost.
    pub fn check_lost(&self, what: &str) -> Result<()> {
        match self.lost() {
            Some(reason) => Err(RenderError::DeviceLost {
                what: what.to_owned(),
                reason,
            }),
            None => Ok(()),
        }
    }

    /// What this device lets `format` do: the adapter's own format features where the device
    /// was opened with `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES` (as [`Gpu::new`] opens it),
    /// else WebGPU's guaranteed ones, which are all a device without it validates against.
    pub fn format_features(&self, format: wgpu::TextureFormat) -> wgpu::TextureFormatFeatures {
        let features = self.device.features();
        if features.contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES) {
            self.adapter.get_texture_format_features(format)
        } else {
            format.guaranteed_format_features(features)
        }
    }

    /// Whether this device can render into `format` (wgpu's GL backend cannot into RGBA32F, and
    /// would fail validation rather than say so).
    pub fn renders_into(&self, format: wgpu::TextureFormat) -> bool {
        self.format_features(format)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
    }

    /// One line describing the adapter, for `-v`.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!(
            "adapter: {} ({:?}, backend {:?}, driver {} {})",
            i.name, i.device_type, i.backend, i.driver, i.driver_info
        )
    }

    /// Whether the device samples BC1–BC7 textures (`TEXTURE_COMPRESSION_BC`): a material's
    /// block-compressed maps ([`relief_core::material::NativeMaps`]) are uploaded as they are.
    pub fn has_bc(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TEXTURE_COMPRESSION_BC)
    }

    /// The adapter's backend.
    pub fn backend(&self) -> wgpu::Backend {
        self.adapter.get_info().backend
    }

    /// The device's largest 2D texture side (maps over it are downscaled or refused).
    pub fn max_texture_size(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Runs `allocate` (texture and buffer creation) inside an out-of-memory error scope and
    /// returns wgpu's message if the device ran out on the way. Without the scope wgpu's
    /// default handler panics (WebGPU reports allocation failure only through error scopes),
    /// so every large allocation goes through this and the caller names what did not fit.
    /// A validation scope inside it takes what follows from a failed allocation (a view of
    /// the texture that could not be made is invalid), which would panic as well.
    pub fn catch_out_of_memory<T>(&self, allocate: impl FnOnce() -> T) -> Result<T, String> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = allocate();
        let invalid = pollster::block_on(validation.pop());
        match (pollster::block_on(memory.pop()), invalid) {
            (Some(e), _) | (None, Some(e)) => Err(e.to_string()),
            (None, None) => Ok(value),
        }
    }
}
