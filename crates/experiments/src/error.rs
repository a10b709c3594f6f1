//! Errors of episodes and datasets; each names the file, experiment or key it is about.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    World(#[from] gracht_world::WorldError),
    #[error(transparent)]
    DatasetFile(#[from] gracht_dataset::DatasetError),
    #[error(transparent)]
    Plan(#[from] gracht_mppi::PlanError),
    /// A dataset file that is missing, malformed or inconsistent.
    #[error("{path}: {message}")]
    Dataset { path: PathBuf, message: String },
    #[error("{0}")]
    Invalid(String),
}

impl ExperimentError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        ExperimentError::World(gracht_world::WorldError::io(path, source))
    }
    pub fn dataset(path: &Path, message: impl Into<String>) -> Self {
        ExperimentError::Dataset {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}
