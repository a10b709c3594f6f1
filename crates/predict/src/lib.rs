//! The learned local-goal predictor (LBM): a Social-VRNN adaptation for vessels (paper §III-A…C)
//! on burn's pure-Rust CPU backend.
//!
//! - [`features`]: resampling onto the 0.4 s grid, velocities, occupancy patches, interaction
//!   vectors (shared by training and inference);
//! - [`data`]: tracks and training windows from any trajectory dataset, with the per-step cache;
//! - [`model`]: the network and the map autoencoder;
//! - [`loss`]: Gaussian NLL + β·KL + L2;
//! - [`training`]: the hand-written training loop (early stopping, checkpoints, resume);
//! - [`inference`]: [`LbmPredictor`], a `gracht_world::Predictor` loaded from a model folder;
//! - [`metrics`]: displacement error per step, LBM vs CVM;
//! - [`shipped`]: the model of `models/lbm/`, compiled in.

pub mod bench;
pub mod checksums;
pub mod data;
pub mod error;
pub mod fast;
pub mod features;
pub mod inference;
pub mod loss;
pub mod metrics;
pub mod model;
pub mod shipped;
pub mod synthetic;
pub mod training;
pub mod weights;

pub use error::PredictError;
pub use inference::LbmPredictor;
