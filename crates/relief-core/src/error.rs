//! Errors of the core crate. Every variant names the thing (file, mesh, texture) that is wrong, so
//! the CLI can print it as a one-line message.

use std::path::PathBuf;

/// Result alias for the core crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    #[error("{path}: file not found")]
    NotFound { path: PathBuf },
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable image ({reason})")]
    BadImage { path: PathBuf, reason: String },
    #[error("{path}: {reason}")]
    BadMesh { path: PathBuf, reason: String },
    #[error("{what}: {reason}")]
    Invalid { what: String, reason: String },
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl CoreError {
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        CoreError::Invalid {
            what: what.into(),
            reason: reason.into(),
        }
    }
}
