//! Errors of the predictor crate. Every variant names the file (or the input) and what is wrong.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// A file that exists but is not what it should be (bad JSON, wrong tensors, wrong shapes).
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    /// A model folder lacks a file it needs.
    #[error(
        "{path}: missing (a model folder holds config.json, normalisation.json, encoder.safetensors and model.safetensors)"
    )]
    Missing { path: PathBuf },
    /// A configuration value that is not acceptable.
    #[error("configuration: `{key}` {message}")]
    Config { key: String, message: String },
    /// Training or evaluation data that cannot be used.
    #[error("data: {0}")]
    Data(String),
    /// A dataset file that cannot be read (the error names the file).
    #[error(transparent)]
    Dataset(#[from] gracht_dataset::DatasetError),
    /// A map or trajectory log of the world crate that cannot be read.
    #[error(transparent)]
    World(#[from] gracht_world::WorldError),
    /// A scene the predictor cannot forecast.
    #[error("scene: {0}")]
    Scene(String),
}

impl PredictError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        PredictError::World(gracht_world::WorldError::io(path, source))
    }
    pub fn file(path: &Path, message: impl Into<String>) -> Self {
        PredictError::File {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
    pub fn config(key: &str, message: impl Into<String>) -> Self {
        PredictError::Config {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Writes through a temporary file in the same folder and a rename (the world crate's helper),
/// so a reader (or a resumed run) never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PredictError> {
    Ok(gracht_world::files::write_atomic(path, bytes)?)
}

/// Serialises `value` as pretty JSON and writes it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), PredictError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| PredictError::file(path, format!("cannot serialise: {e}")))?;
    write_atomic(path, text.as_bytes())
}

/// Reads a JSON file; a missing file is [`PredictError::Missing`].
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, PredictError> {
    parse_json(&read_text(path)?, path)
}

/// The bytes of a file; a missing one is [`PredictError::Missing`].
/// Bounded as every reader of user files (`gracht_world::files::read_bytes`): a regular file of
/// at most 256 MiB.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, PredictError> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(PredictError::Missing {
            path: path.to_path_buf(),
        }),
        _ => Ok(gracht_world::files::read_bytes(
            path,
            gracht_world::files::MAX_TEXT_FILE_BYTES,
        )?),
    }
}

/// The text of a file (UTF-8); a missing one is [`PredictError::Missing`].
pub fn read_text(path: &Path) -> Result<String, PredictError> {
    String::from_utf8(read_bytes(path)?).map_err(|_| PredictError::file(path, "not UTF-8 text"))
}

/// JSON text of the file `path` (named in errors).
pub fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, PredictError> {
    serde_json::from_str(text).map_err(|e| PredictError::file(path, format!("invalid JSON: {e}")))
}

/// SplitMix64's finaliser: a well-mixed seed from any integer.
pub(crate) fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
