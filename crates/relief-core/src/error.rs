//! Errors of the core crate. Every variant names the thing (file, mesh, texture) that is wrong, so
//! the CLI can print it as a one-line message.

use std::path::PathBuf;

/// Result alias for the core crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// Why a load, a conversion or a write failed, with the file or thing it concerns.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// An input file does not exist.
    #[error("{path}: file not found")]
    NotFound {
        /// The file asked for.
        path: PathBuf,
    },
    /// An input file exists but could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// An image that does not decode, or whose channels or size do not fit its role.
    #[error("{path}: not a readable image ({reason})")]
    BadImage {
        /// The image file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// An image whose load would take more memory than the budget (`--max-memory`).
    #[error(
        "{path}: {width}×{height} would take about {:.1} GiB to load, over the memory budget of \
         {:.1} GiB; use a smaller map, or raise --max-memory",
        *.need as f64 / (1u64 << 30) as f64,
        *.budget as f64 / (1u64 << 30) as f64
    )]
    OverBudget {
        /// The image (a file, or a glTF and the image in it).
        path: PathBuf,
        /// Its width in texels.
        width: u32,
        /// Its height in texels.
        height: u32,
        /// The bytes its load would take.
        need: u64,
        /// The budget, in bytes.
        budget: u64,
    },
    /// Images loaded together (a material's maps) whose loads would take more memory than the
    /// budget, though each alone fits.
    #[error(
        "{maps} would together take about {:.1} GiB to load, over the memory budget of {:.1} \
        GiB; use smaller maps, or raise --max-memory",
        *.need as f64 / (1u64 << 30) as f64,
        *.budget as f64 / (1u64 << 30) as f64
    )]
    SetOverBudget {
        /// The images and their sizes, as `a.png (4096×4096), b.png (4096×4096)`.
        maps: String,
        /// The bytes their loads would take.
        need: u64,
        /// The budget, in bytes.
        budget: u64,
    },
    /// A mesh file that does not parse, or whose geometry cannot be drawn.
    #[error("{path}: {reason}")]
    BadMesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A value or an in-memory thing (a map, a mesh, a parameter) that is out of its range.
    #[error("{what}: {reason}")]
    Invalid {
        /// What it is.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An output could not be written (or renamed into place).
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The output file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
}

impl CoreError {
    /// A [`CoreError::Invalid`] naming `what` and `reason`.
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        CoreError::Invalid {
            what: what.into(),
            reason: reason.into(),
        }
    }
}
