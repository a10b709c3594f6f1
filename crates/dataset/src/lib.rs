//! # gracht-dataset
//!
//! The vessel trajectory dataset (paper §III-B) as files, for everything that writes or reads it —
//! the generator in `gracht-experiments`, the learned predictor's training in `gracht-predict`, and
//! users' own tools: the Parquet schema of [`gracht_world::log::TrajectoryRecord`] rows
//! ([`parquet`]), the names of a dataset folder's files ([`files`]) and its train / validation /
//! test split ([`Splits`]). It depends on nothing above the world crate, so the predictor can read
//! datasets without the planner.

pub mod error;
pub mod integrity;
pub mod parquet;
pub mod splits;

pub use error::DatasetError;
pub use splits::{Split, Splits};

/// The files of a finished dataset folder.
pub mod files {
    /// Every included experiment's records, in experiment id order.
    pub const TRAJECTORIES: &str = "trajectories.parquet";
    /// Software version, config, per-map counts and every experiment's summary.
    pub const METADATA: &str = "metadata.json";
    /// The train / validation / test split by experiment.
    pub const SPLITS: &str = "splits.json";
}
