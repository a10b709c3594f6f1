//! A model folder's files: their names, the safetensors weights written and read, the files'
//! contents as one value (`ModelFiles`, checked against `SHA256SUMS` when read), and a trained
//! model to fine-tune from (`InitModel`).

use crate::config::TrainingConfig;
use crate::data::Normalisation;
use crate::error::{PredictError, read_bytes, read_text, write_atomic};
use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use std::path::{Path, PathBuf};

/// File names in a model folder.
pub const CONFIG_FILE: &str = "config.json";
pub const NORMALISATION_FILE: &str = "normalisation.json";
pub const ENCODER_FILE: &str = "encoder.safetensors";
pub const MODEL_FILE: &str = "model.safetensors";
pub const CURVE_FILE: &str = "curve.csv";
/// The lock a training holds in its model folder while it runs.
pub const LOCK_FILE: &str = ".lock";
/// Every validation's FDE per map, the model's and CVM's.
pub const VALIDATION_FILE: &str = "validation.csv";
pub const CHECKPOINT_DIR: &str = "checkpoint";

/// Saves a module as safetensors atomically.
pub fn save_module<M: Module + ModuleSnapshot>(
    module: &M,
    path: &Path,
) -> Result<(), PredictError> {
    let mut store = SafetensorsStore::from_bytes(None);
    module
        .save_into(&mut store)
        .map_err(|e| PredictError::file(path, format!("cannot serialise the weights: {e}")))?;
    let bytes = store
        .get_bytes()
        .map_err(|e| PredictError::file(path, format!("cannot serialise the weights: {e}")))?;
    let bytes = crate::weights::canonical(&bytes)
        .map_err(|e| PredictError::file(path, format!("cannot serialise the weights: {e}")))?;
    write_atomic(path, &bytes)
}

/// Loads safetensors weights into `module`; every tensor must be there with its shape, and no
/// other tensor may be in the file.
pub fn load_module<M: Module + ModuleSnapshot>(module: M, path: &Path) -> Result<M, PredictError> {
    load_module_bytes(module, crate::error::read_bytes(path)?, path)
}

/// [`load_module`] from the file's bytes; `path` names it in errors.
pub fn load_module_bytes<M: Module + ModuleSnapshot>(
    mut module: M,
    bytes: Vec<u8>,
    path: &Path,
) -> Result<M, PredictError> {
    match crate::weights::first_non_finite(&bytes) {
        Ok(Some(name)) => {
            return Err(PredictError::file(
                path,
                format!(
                    "weight `{name}` holds a value that is not finite (NaN or infinite): the file is damaged"
                ),
            ));
        }
        Ok(None) => {}
        Err(e) => {
            return Err(PredictError::file(
                path,
                format!("not readable as safetensors weights: {e}"),
            ));
        }
    }
    let mut store = SafetensorsStore::from_bytes(Some(bytes)).allow_partial(true);
    let res = module.load_from(&mut store).map_err(|e| {
        let text = e.to_string();
        if text.contains("Mismatch") {
            let short: String = text.chars().take(400).collect();
            PredictError::file(
                path,
                format!("weights do not match the configuration (config.json): {short}"),
            )
        } else {
            PredictError::file(path, format!("not readable as safetensors weights: {text}"))
        }
    })?;
    if let Some(e) = res.errors.first() {
        return Err(PredictError::file(
            path,
            format!("weights do not match the configuration: {e}"),
        ));
    }
    if let Some((p, _)) = res.missing.first() {
        return Err(PredictError::file(
            path,
            format!(
                "weights do not match the configuration: tensor `{p}` missing ({} missing in all)",
                res.missing.len()
            ),
        ));
    }
    if let Some(p) = res.unused.first() {
        return Err(PredictError::file(
            path,
            format!(
                "weights do not match the configuration: unexpected tensor `{p}` ({} unexpected in all)",
                res.unused.len()
            ),
        ));
    }
    Ok(module)
}

/// The starting point of a fine-tuning run: a trained model's files.
#[derive(Clone, Debug)]
pub struct InitModel {
    pub config: TrainingConfig,
    pub normalisation: Normalisation,
    pub encoder: Vec<u8>,
    pub model: Vec<u8>,
    /// Where it came from (errors name it).
    pub dir: PathBuf,
}

impl InitModel {
    /// The files of a model folder.
    pub fn load(dir: &Path) -> Result<Self, PredictError> {
        Self::from_files(ModelFiles::read(dir)?, dir.to_path_buf())
    }

    /// The shipped model's files.
    pub fn shipped() -> Result<Self, PredictError> {
        Self::from_files(crate::shipped::files()?, PathBuf::from(crate::shipped::DIR))
    }

    fn from_files(f: ModelFiles, dir: PathBuf) -> Result<Self, PredictError> {
        let config: TrainingConfig = crate::error::parse_json(&f.config, &dir.join(CONFIG_FILE))?;
        config
            .validate()
            .map_err(|e| PredictError::file(&dir.join(CONFIG_FILE), e.to_string()))?;
        let np = dir.join(NORMALISATION_FILE);
        let normalisation: Normalisation = crate::error::parse_json(&f.normalisation, &np)?;
        normalisation.validate(&np)?;
        Ok(Self {
            config,
            normalisation,
            encoder: f.encoder,
            model: f.model,
            dir,
        })
    }

    pub fn weights_id(&self) -> String {
        crate::shipped::weights_id(&self.model, &self.encoder)
    }
}

/// The contents of a model folder's files.
#[derive(Clone, Debug)]
pub struct ModelFiles {
    /// `config.json`
    pub config: String,
    /// `normalisation.json`
    pub normalisation: String,
    /// `encoder.safetensors`
    pub encoder: Vec<u8>,
    /// `model.safetensors`
    pub model: Vec<u8>,
}

impl ModelFiles {
    /// Reads the four files of a model folder and checks them against its `SHA256SUMS`
    /// ([`crate::checksums`]); any missing, unlisted or changed file is an error naming it.
    pub fn read(dir: &Path) -> Result<Self, PredictError> {
        let files = Self::read_unverified(dir)?;
        files.verify(dir, &crate::checksums::read(dir)?)?;
        Ok(files)
    }

    /// [`ModelFiles::read`] without the checksums (for [`crate::checksums::seal`]'s caller, who
    /// vouches for the files).
    pub fn read_unverified(dir: &Path) -> Result<Self, PredictError> {
        if !dir.is_dir() {
            return Err(PredictError::file(
                dir,
                "not a model folder (no such directory)",
            ));
        }
        let files = Self {
            config: read_text(&dir.join(CONFIG_FILE))?,
            normalisation: read_text(&dir.join(NORMALISATION_FILE))?,
            encoder: read_bytes(&dir.join(ENCODER_FILE))?,
            model: read_bytes(&dir.join(MODEL_FILE))?,
        };
        Ok(files)
    }

    /// Checks the contents against a checksum file's text `sums` (`dir` names them in errors).
    pub fn verify(&self, dir: &Path, sums: &str) -> Result<(), PredictError> {
        crate::checksums::verify(
            dir,
            sums,
            [
                self.config.as_bytes(),
                self.normalisation.as_bytes(),
                &self.encoder,
                &self.model,
            ],
        )
    }
}
