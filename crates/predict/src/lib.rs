//! The learned local-goal predictor (LBM): a Social-VRNN adaptation for vessels (paper §III-A…C)
//! on burn's pure-Rust CPU backend.
//!
//! - [`features`]: resampling onto the 0.4 s grid, velocities, occupancy patches, interaction
//!   vectors (shared by training and inference);
//! - [`data`]: tracks and training windows from any trajectory dataset, with the per-step cache;
//! - [`model`]: the network and the map autoencoder;
//! - [`loss`]: Gaussian NLL + β·KL + L2;
//! - [`config`]: the training configuration (also what inference reads of a model);
//! - [`training`]: the hand-written training loop (early stopping, checkpoints, resume);
//! - [`model_folder`]: a model folder's files, the weights written and read, a model to
//!   fine-tune from; [`checksums`]: its `SHA256SUMS`; [`weights`]: safetensors bytes;
//! - [`inference`]: [`LbmPredictor`], a `gracht_world::Predictor` loaded from a model folder;
//! - [`metrics`]: displacement error per step, LBM vs CVM;
//! - [`shipped`]: the model of `models/lbm/`, compiled in.

pub mod bench;
pub mod checksums;
pub mod config;
pub mod data;
pub mod error;
pub mod fast;
pub mod features;
pub mod inference;
pub mod loss;
pub mod metrics;
pub mod model;
pub mod model_folder;
pub mod shipped;
pub mod synthetic;
pub mod training;
pub mod weights;

pub use error::PredictError;
pub use inference::LbmPredictor;
