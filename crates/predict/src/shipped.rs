//! The model shipped with gracht: the repository's `models/lbm/` (see its `README.md`, the model
//! card), compiled into the program so that `ia-mppi-lbm` works from any folder and any copy of
//! the binary.

use crate::PredictError;
use crate::inference::LbmPredictor;
use crate::model_folder::ModelFiles;
use std::path::Path;

/// Where the shipped model lives in the repository (and how errors name it).
pub const DIR: &str = "models/lbm";

const MODEL: &[u8] = include_bytes!("../../../models/lbm/model.safetensors");
const ENCODER: &[u8] = include_bytes!("../../../models/lbm/encoder.safetensors");

/// What identifies a model's weights: the SHA-256 (hex, first 16 digits) of its
/// `model.safetensors` followed by its `encoder.safetensors`. Suites record it, so that rows of
/// two different models are never mixed, even when both were "the shipped model".
pub fn weights_id(model: &[u8], encoder: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(model);
    h.update(encoder);
    let d = h.finalize();
    d.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// [`weights_id`] of the shipped model.
pub fn shipped_weights_id() -> String {
    weights_id(MODEL, ENCODER)
}

/// [`weights_id`] of the model folder `dir`.
pub fn folder_weights_id(dir: &Path) -> Result<String, PredictError> {
    let model = crate::error::read_bytes(&dir.join(crate::model_folder::MODEL_FILE))?;
    let encoder = crate::error::read_bytes(&dir.join(crate::model_folder::ENCODER_FILE))?;
    Ok(weights_id(&model, &encoder))
}

/// The shipped model's files, checked against the `SHA256SUMS` compiled in with them.
pub fn files() -> Result<ModelFiles, PredictError> {
    let f = ModelFiles {
        config: include_str!("../../../models/lbm/config.json").to_string(),
        normalisation: include_str!("../../../models/lbm/normalisation.json").to_string(),
        encoder: ENCODER.to_vec(),
        model: MODEL.to_vec(),
    };
    f.verify(
        Path::new(DIR),
        include_str!("../../../models/lbm/SHA256SUMS"),
    )?;
    Ok(f)
}

/// The shipped model.
pub fn load() -> Result<LbmPredictor, PredictError> {
    LbmPredictor::from_files(files()?, Path::new(DIR))
}
