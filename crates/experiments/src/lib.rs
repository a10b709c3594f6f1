//! # gracht-experiments
//!
//! Runs the planner in the world and keeps the books: one episode with the centralized IA-MPPI
//! planner ([`episode`]), and the vessel trajectory dataset of the paper's §III-B ([`dataset`]):
//! generation (parallel, resumable, shardable), Parquet files, metadata, splits, statistics and
//! validation.

pub mod dataset;
pub mod episode;
pub mod error;
pub mod metrics;

pub use episode::{EpisodeResult, EpisodeSetup, run_centralized, run_decentralized};
pub use error::ExperimentError;
