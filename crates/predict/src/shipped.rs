//! The model shipped with gracht: the repository's `models/lbm/` (see its `README.md`, the model
//! card), compiled into the program so that `ia-mppi-lbm` works from any folder and any copy of
//! the binary.

use crate::PredictError;
use crate::inference::{LbmPredictor, ModelFiles};
use std::path::Path;

/// Where the shipped model lives in the repository (and how errors name it).
pub const DIR: &str = "models/lbm";

/// The shipped model.
pub fn load() -> Result<LbmPredictor, PredictError> {
    LbmPredictor::from_files(
        ModelFiles {
            config: include_str!("../../../models/lbm/config.json").to_string(),
            normalisation: include_str!("../../../models/lbm/normalisation.json").to_string(),
            encoder: include_bytes!("../../../models/lbm/encoder.safetensors").to_vec(),
            model: include_bytes!("../../../models/lbm/model.safetensors").to_vec(),
        },
        Path::new(DIR),
    )
}
