//! Errors of the render crate; each names the thing that is wrong.

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no usable GPU adapter for backend {backend}{detail}; install a GPU driver, or Mesa's \
         software Vulkan driver (lavapipe) with `apt-get install mesa-vulkan-drivers`"
    )]
    NoAdapter { backend: String, detail: String },
    #[error(
        "backend {backend} exists on {only_on} only, not on {os}; use --backend vulkan or gl \
         (or auto)"
    )]
    BackendUnavailable {
        backend: &'static str,
        only_on: &'static str,
        os: &'static str,
    },
    #[error("cannot open the GPU device ({0})")]
    Device(String),
    #[error("{what}: {width}×{height} exceeds this device's texture limit of {max}×{max}")]
    TextureTooLarge {
        what: String,
        width: u32,
        height: u32,
        max: u32,
    },
    #[error("render size {width}×{height} is invalid (each side must be 1..={max})")]
    BadSize { width: u32, height: u32, max: u32 },
    #[error("mesh `{what}` has no tangents; generate them first (relief_core::tangent::generate)")]
    NoTangents { what: String },
    #[error(transparent)]
    Core(#[from] relief_core::CoreError),
    #[error(
        "{what}: the device ran out of memory for its textures ({mib:.0} MiB with mips and the \
         exact pyramid; {detail}); use smaller maps"
    )]
    OutOfMemory {
        what: String,
        mib: f64,
        detail: String,
    },
    #[error(
        "{what} of {width}×{height}{}: the device ran out of memory for it ({mib:.0} MiB; \
         {detail}); render a smaller size{}",
        if *.samples > 1 { format!(" with {}× MSAA", .samples) } else { String::new() },
        if *.samples > 1 { " or without MSAA" } else { "" }
    )]
    TargetOutOfMemory {
        what: String,
        width: u32,
        height: u32,
        samples: u32,
        mib: f64,
        detail: String,
    },
    #[error("GPU readback failed: {0}")]
    Readback(String),
    #[error(
        "the {backend} adapter cannot render into {format:?} targets, which {what} reads back; \
         use --backend vulkan"
    )]
    NoFloatTarget {
        backend: String,
        format: wgpu::TextureFormat,
        what: &'static str,
    },
}

pub type Result<T, E = RenderError> = std::result::Result<T, E>;

/// Error for a command-line spelling that names nothing; lists what is accepted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}` (expected one of: {expected})")]
pub struct ParseError {
    pub what: &'static str,
    pub got: String,
    pub expected: String,
}
