//! # gracht-mppi — Interaction-Aware MPPI for vessels
//!
//! For an ego vessel i the planned system is i plus its neighbours (within the sensing radius).
//! Their states and inputs are stacked; each iteration samples K input sequences
//! `Ũ_k = U + ε_k`, `ε_k ~ N(0, νΣ)` (clamped to the thruster limits, the unperturbed prior U among
//! them), rolls them out for T steps of dt with the vessel model, scores each with the total cost
//! `S_k` (agent-centric terms per vessel towards its own local goal p_g, system-wide terms per pair:
//! collision and the navigation rules), weights them with `w_k = exp(−(S_k − S_min)/λ)/η` and
//! averages `U* = Σ_k w_k Ũ_k`. The ego applies the first input of U*; U* shifted by one step warm-
//! starts the next iteration.
//!
//! - [`config`]: K, T, dt, λ, ν, Σ and every cost weight, with defaults, from TOML.
//! - [`system`]: the planned system as the hot loop sees it (structure of arrays, f32).
//! - [`dynamics`]: the batched vessel model.
//! - [`costs`]: one file per cost term behind [`costs::CostTerm`].
//! - [`rules`]: crossing encounters decided at the start of the horizon.
//! - [`optimizer`]: the iteration itself ([`Planner`]), deterministic for any thread count.
//! - [`centralized`]: one planner for all vessels.
//! - [`goals`]: local goals extracted from forecast trajectories (paper §III-D).
//! - [`navigator`]: decentralized navigation, one planner per vessel with estimated goals.
//! - [`cooperation`]: how much each neighbour reacts to the ego, estimated online.
//! - [`defence`]: the last line of defence, the chosen plan checked against constant velocity.

pub mod centralized;
pub mod config;
pub mod cooperation;
pub mod costs;
pub mod defence;
pub mod dynamics;
pub mod error;
pub mod fastmath;
pub mod fixtures;
pub mod goals;
pub mod inland;
pub mod navigator;
pub mod noise;
pub mod optimizer;
pub mod overtake;
pub mod plan;
pub mod rules;
pub mod simd;
pub mod system;

pub use centralized::CentralizedController;
pub use config::{CostConfig, PlannerConfig};
pub use error::PlanError;
pub use optimizer::{Planner, WarmStart, select_system};
pub use plan::{AgentPlan, MovingObstacle, Plan, PlanTimings, TermCost};
pub use system::{PlanAgent, PlannerField};
