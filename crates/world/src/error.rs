//! Errors of the world crate. Every variant names where the problem is: file, key, line or agent.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file that is not valid TOML/YAML/CSV or does not match the expected layout.
    #[error("{origin}: {message}")]
    Parse { origin: String, message: String },
    /// A value that parses but is not acceptable.
    #[error("{origin}: `{key}` {message}")]
    Config {
        origin: String,
        key: String,
        message: String,
    },
    #[error("unknown vessel preset `{name}` (known: {known}; {origin})")]
    UnknownPreset {
        name: String,
        known: String,
        /// Where presets were looked for: the shipped `configs/vessels.toml`, and a user's file.
        origin: String,
    },
    #[error(
        "unknown map `{name}` (shipped maps: {known}; or give a path to a .toml or map_server .yaml file)"
    )]
    UnknownMap { name: String, known: String },
    #[error("map {map}: {message}")]
    Scenario { map: String, message: String },
    #[error("{message}")]
    Simulation { message: String },
}

impl WorldError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        WorldError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    pub fn config(
        origin: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        WorldError::Config {
            origin: origin.into(),
            key: key.into(),
            message: message.into(),
        }
    }
}
