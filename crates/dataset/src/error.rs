//! Errors of dataset files; each names the file it is about.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A dataset file that is missing, malformed or inconsistent.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
}

impl DatasetError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        DatasetError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        DatasetError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

impl From<gracht_world::WorldError> for DatasetError {
    fn from(e: gracht_world::WorldError) -> Self {
        match e {
            gracht_world::WorldError::Io { path, source } => DatasetError::Io { path, source },
            other => DatasetError::Format {
                path: PathBuf::new(),
                message: other.to_string(),
            },
        }
    }
}
