//! Errors of dataset files; each names the file it is about.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file that cannot be read or written, or a reader's bound (the error names the file).
    #[error(transparent)]
    World(#[from] gracht_world::WorldError),
    /// A dataset file that is missing, malformed or inconsistent.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
}

impl DatasetError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        DatasetError::World(gracht_world::WorldError::io(path, source))
    }
    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        DatasetError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}
