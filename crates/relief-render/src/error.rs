//! Errors of the render crate; each names the thing that is wrong.

/// Why the renderer could not do what it was asked, naming the device, the thing or the size.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter of the backend asked for.
    #[error(
        "no usable GPU adapter for backend {backend}{detail}; install a GPU driver, or Mesa's \
         software Vulkan driver (lavapipe) with `apt-get install mesa-vulkan-drivers`"
    )]
    NoAdapter {
        /// The backend's name.
        backend: String,
        /// wgpu's reason, in parentheses, or empty.
        detail: String,
    },
    /// A backend of another platform (Metal, DX12).
    #[error(
        "backend {backend} exists on {only_on} only, not on {os}; use --backend vulkan or gl \
         (or auto)"
    )]
    BackendUnavailable {
        /// The backend's name.
        backend: &'static str,
        /// The systems it exists on.
        only_on: &'static str,
        /// This system.
        os: &'static str,
    },
    /// The device was lost (a driver reset, a removed GPU) before or while doing `what`.
    #[error(
        "the GPU device was lost while {what} ({reason}); nothing more can be drawn on it: run \
         relief again"
    )]
    DeviceLost {
        /// What was being done: "rendering a frame", "uploading material bricks", ...
        what: String,
        /// wgpu's reason.
        reason: String,
    },
    /// wgpu failed while doing `what` (its panic, caught: [`crate::Gpu::guarded`]).
    #[error("the GPU failed while {what}: {detail}")]
    Gpu {
        /// What was being done.
        what: String,
        /// wgpu's message.
        detail: String,
    },
    /// The adapter was found but its device could not be opened (wgpu's reason).
    #[error("cannot open the GPU device ({0})")]
    Device(String),
    /// A texture larger than the device's limit.
    #[error("{what}: {width}×{height} exceeds this device's texture limit of {max}×{max}")]
    TextureTooLarge {
        /// The map or material.
        what: String,
        /// Its width in texels.
        width: u32,
        /// Its height in texels.
        height: u32,
        /// The device's largest side.
        max: u32,
    },
    /// A render target of no pixels or over the device's limit.
    #[error("render size {width}×{height} is invalid (each side must be 1..={max})")]
    BadSize {
        /// The width asked for.
        width: u32,
        /// The height asked for.
        height: u32,
        /// The device's largest side.
        max: u32,
    },
    /// A mesh uploaded without tangents.
    #[error("mesh `{what}` has no tangents; generate them first (relief_core::tangent::generate)")]
    NoTangents {
        /// The mesh's name.
        what: String,
    },
    /// A load or conversion of the core crate failed.
    #[error(transparent)]
    Core(#[from] relief_core::CoreError),
    /// The device ran out of memory for a material's textures.
    #[error(
        "{what}: the device ran out of memory for its textures ({mib:.0} MiB with mips and the \
         exact pyramid; {detail}); use smaller maps"
    )]
    OutOfMemory {
        /// The material.
        what: String,
        /// What its textures needed, in MiB.
        mib: f64,
        /// wgpu's message.
        detail: String,
    },
    /// The device ran out of memory for a render target and its attachments.
    #[error(
        "{what} of {width}×{height}{}: the device ran out of memory for it ({mib:.0} MiB; \
         {detail}); render a smaller size{}",
        if *.samples > 1 { format!(" with {}× MSAA", .samples) } else { String::new() },
        if *.samples > 1 { " or without MSAA" } else { "" }
    )]
    TargetOutOfMemory {
        /// The target (a render target, a float debug target, a readback buffer).
        what: String,
        /// Its width in pixels.
        width: u32,
        /// Its height in pixels.
        height: u32,
        /// Its samples per pixel.
        samples: u32,
        /// What it needed, in MiB.
        mib: f64,
        /// wgpu's message.
        detail: String,
    },
    /// Mapping a readback buffer failed (wgpu's reason).
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// The adapter cannot render into the float format a measurement reads back.
    #[error(
        "the {backend} adapter cannot render into {format:?} targets, which {what} reads back; \
         use --backend vulkan"
    )]
    NoFloatTarget {
        /// The adapter's backend.
        backend: String,
        /// The format it cannot render into.
        format: wgpu::TextureFormat,
        /// What needed it.
        what: &'static str,
    },
}

/// Result alias for the render crate.
pub type Result<T, E = RenderError> = std::result::Result<T, E>;

/// Error for a command-line spelling that names nothing; lists what is accepted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}` (expected one of: {expected})")]
pub struct ParseError {
    /// What was being named (a technique, a debug view, a backend, ...).
    pub what: &'static str,
    /// The spelling given.
    pub got: String,
    /// The spellings accepted, comma separated.
    pub expected: String,
}
