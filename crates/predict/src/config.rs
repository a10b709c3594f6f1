//! The training configuration (`config.json` of a model folder): what a model was trained with,
//! which inference reads too (its features and widths).

use crate::error::PredictError;
use crate::features::FeatureConfig;
use crate::model::ModelConfig;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
/// `lr(step) = initial · rate^(step / decay_steps)` (continuous). The original code:
/// 1e-3, 0.9, 1e4; the paper's "1e-4 decaying by 0.9": 1e-4, 0.9, 1e4 (per step would be
/// `decay_steps = 1`, which vanishes within a hundred steps).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LrSchedule {
    pub initial: f64,
    pub rate: f64,
    pub decay_steps: f64,
}

impl LrSchedule {
    pub fn at(&self, step: usize) -> f64 {
        self.initial * self.rate.powf(step as f64 / self.decay_steps)
    }
}

/// `β(step) = max · ½ (1 + tanh((step − centre) / width))` (the original: 1, 2e4, 5e3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KlSchedule {
    pub max: f64,
    pub centre_step: f64,
    pub width_steps: f64,
}

impl KlSchedule {
    pub fn at(&self, step: usize) -> f64 {
        self.max * 0.5 * (1.0 + ((step as f64 - self.centre_step) / self.width_steps).tanh())
    }
}

/// RMSProp settings (burn's defaults are α 0.99 and momentum 0.9: not what we want).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RmsProp {
    pub alpha: f64,
    pub momentum: f64,
    pub epsilon: f64,
}

/// Pre-training of the map autoencoder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutoencoderTraining {
    pub steps: usize,
    pub batch_size: usize,
    pub learning_rate: f64,
    /// At most this many distinct patches (cells of the training tracks) are used.
    pub max_patches: usize,
}

/// Everything that defines a training run (written as `config.json` before it starts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    pub seed: u64,
    pub features: FeatureConfig,
    pub model: ModelConfig,
    pub autoencoder_training: AutoencoderTraining,
    pub batch_size: usize,
    pub max_steps: usize,
    pub learning_rate: LrSchedule,
    pub rmsprop: RmsProp,
    /// Global-norm gradient clipping.
    pub grad_clip_norm: f64,
    /// L2 weight γ (the loss has γ/2·Σθ²).
    pub l2: f64,
    pub kl: KlSchedule,
    /// The NLL of every observed step of a window (each with its own future), or only the last.
    pub loss_on_last_step_only: bool,
    /// Stride over window ends in the training split.
    pub train_stride: usize,
    /// Draw every training window from a map chosen uniformly at random (then a window of that
    /// map uniformly, with replacement), instead of in proportion to the maps' window counts —
    /// which lets the map with the longest tracks dominate (default: false).
    pub balance_maps: bool,
    /// Stride over window ends in the validation split; at most `max_validation_windows`
    /// windows (evenly spaced) are evaluated.
    pub validation_stride: usize,
    pub max_validation_windows: usize,
    pub eval_every: usize,
    /// Stop after this many evaluations without a better validation NLL (after `min_steps`).
    pub patience: usize,
    pub min_steps: usize,
    pub checkpoint_every: usize,
    /// Stop (keeping the best model) after this many minutes of training; 0 = no limit.
    pub max_wall_minutes: f64,
    /// With `balance_maps`: the weight of a map in that draw (a map not named here weighs 1),
    /// e.g. `{ amsterdam-real = 2.0 }` to draw real tracks twice as often as each simulated map.
    #[serde(default)]
    pub map_weights: BTreeMap<String, f64>,
    /// What early stopping watches (default `nll`, the validation NLL).
    #[serde(default)]
    pub validation_metric: ValidationMetric,
    /// Moored and drifting boats added to the training tracks of every training map
    /// ([`crate::synthetic::moored`]; `None`: none, as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub moored: Option<MooredTracks>,
    /// The weights this run started from (fine-tuning; `None`: freshly initialised from `seed`).
    /// Their configuration, normalisation and map encoder are the run's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine_tuned_from: Option<FineTunedFrom>,
}

/// Synthetic moored and drifting boats for training (see [`crate::synthetic::moored`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MooredTracks {
    /// Boats per training map.
    pub tracks_per_map: usize,
    /// Length of each boat's track, s (sampled at 1 Hz, like a tracker).
    pub duration_s: f64,
    /// The largest drift speed, m/s.
    pub max_drift_mps: f64,
    /// Where they lie: clearance to the nearest obstacle between these, m.
    pub clearance_min_m: f64,
    pub clearance_max_m: f64,
    /// Positions rounded to this, m (a tracker's resolution; 0: not rounded).
    pub quantum_m: f64,
}

/// Experiment ids of the synthetic moored boats start here.
pub const MOORED_EXPERIMENT_BASE: u64 = 1 << 50;

/// What early stopping watches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidationMetric {
    /// The Gaussian NLL of the validation windows.
    #[default]
    Nll,
    /// The worst, over the validation split's maps, of the ratio of the model's FDE to the
    /// constant-velocity forecast's on the same windows (up to `max_validation_windows` windows
    /// of every map, so that a small map counts as much as a large one).
    WorstFdeRatio,
}

/// The model a fine-tuning run started from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FineTunedFrom {
    /// Its weights id ([`crate::shipped::weights_id`]).
    pub weights_id: String,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            features: FeatureConfig::default(),
            model: ModelConfig::default(),
            autoencoder_training: AutoencoderTraining {
                steps: 2000,
                batch_size: 32,
                learning_rate: 1e-3,
                max_patches: 20_000,
            },
            batch_size: 16,
            max_steps: 40_000,
            learning_rate: LrSchedule {
                initial: 1e-4,
                rate: 0.9,
                decay_steps: 1e4,
            },
            rmsprop: RmsProp {
                alpha: 0.9,
                momentum: 0.0,
                epsilon: 1e-5,
            },
            grad_clip_norm: 1.0,
            l2: 1e-4,
            kl: KlSchedule {
                max: 1.0,
                centre_step: 20_000.0,
                width_steps: 5_000.0,
            },
            loss_on_last_step_only: false,
            train_stride: 1,
            balance_maps: false,
            validation_stride: 4,
            max_validation_windows: 2000,
            eval_every: 500,
            patience: 10,
            min_steps: 5000,
            checkpoint_every: 500,
            max_wall_minutes: 110.0,
            map_weights: BTreeMap::new(),
            validation_metric: ValidationMetric::Nll,
            moored: None,
            fine_tuned_from: None,
        }
    }
}

impl TrainingConfig {
    /// A configuration that trains in seconds (tests, smoke runs).
    pub fn smoke() -> Self {
        Self {
            model: ModelConfig::tiny(),
            features: FeatureConfig {
                patch_cells: 20,
                ..FeatureConfig::default()
            },
            autoencoder_training: AutoencoderTraining {
                steps: 20,
                batch_size: 8,
                learning_rate: 1e-3,
                max_patches: 500,
            },
            batch_size: 8,
            max_steps: 100,
            learning_rate: LrSchedule {
                initial: 1e-3,
                rate: 0.9,
                decay_steps: 1e4,
            },
            kl: KlSchedule {
                max: 1.0,
                centre_step: 50.0,
                width_steps: 12.5,
            },
            validation_stride: 4,
            max_validation_windows: 200,
            eval_every: 50,
            min_steps: 0,
            checkpoint_every: 50,
            max_wall_minutes: 0.0,
            ..Self::default()
        }
    }

    pub fn validate(&self) -> Result<(), PredictError> {
        self.features.validate()?;
        self.model.validate()?;
        let positive = [
            ("batch_size", self.batch_size as f64),
            ("learning_rate.initial", self.learning_rate.initial),
            ("learning_rate.rate", self.learning_rate.rate),
            ("learning_rate.decay_steps", self.learning_rate.decay_steps),
            ("kl.width_steps", self.kl.width_steps),
            ("grad_clip_norm", self.grad_clip_norm),
            ("eval_every", self.eval_every as f64),
            ("checkpoint_every", self.checkpoint_every as f64),
            ("train_stride", self.train_stride as f64),
            ("validation_stride", self.validation_stride as f64),
            (
                "autoencoder_training.batch_size",
                self.autoencoder_training.batch_size as f64,
            ),
            (
                "autoencoder_training.learning_rate",
                self.autoencoder_training.learning_rate,
            ),
            ("rmsprop.alpha", self.rmsprop.alpha),
            ("rmsprop.epsilon", self.rmsprop.epsilon),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(PredictError::config(k, format!("must be > 0, got {v}")));
            }
        }
        for (k, v) in [
            ("l2", self.l2),
            ("kl.max", self.kl.max),
            ("rmsprop.momentum", self.rmsprop.momentum),
            ("max_wall_minutes", self.max_wall_minutes),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PredictError::config(k, format!("must be ≥ 0, got {v}")));
            }
        }
        if let Some(m) = &self.moored {
            for (k, v) in [
                ("moored.duration_s", m.duration_s),
                ("moored.clearance_max_m", m.clearance_max_m),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(PredictError::config(k, format!("must be > 0, got {v}")));
                }
            }
            for (k, v) in [
                ("moored.max_drift_mps", m.max_drift_mps),
                ("moored.clearance_min_m", m.clearance_min_m),
                ("moored.quantum_m", m.quantum_m),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(PredictError::config(k, format!("must be ≥ 0, got {v}")));
                }
            }
            if m.clearance_min_m > m.clearance_max_m {
                return Err(PredictError::config(
                    "moored.clearance_min_m",
                    "must not exceed moored.clearance_max_m",
                ));
            }
            if m.tracks_per_map > 100_000 || m.duration_s > 1e5 {
                return Err(PredictError::config(
                    "moored",
                    "at most 100 000 tracks per map of at most 100 000 s",
                ));
            }
        }
        for (m, w) in &self.map_weights {
            if !(w.is_finite() && *w > 0.0) {
                return Err(PredictError::config(
                    &format!("map_weights.{m}"),
                    format!("must be > 0, got {w}"),
                ));
            }
        }
        Ok(())
    }
}
