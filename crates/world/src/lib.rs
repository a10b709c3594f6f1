//! # gracht-world
//!
//! The world the planner lives in (paper Fig. 1, left): the 3-DOF vessel model
//! `M ν̇ = B u − C(ν) ν − D ν` stepped at dt = 0.1 s, canal maps (water polygons minus obstacles,
//! rasterised into an occupancy grid and a signed Euclidean distance field), global routes,
//! start/goal regions and scenario sampling, the multi-vessel simulator with its episode outcomes,
//! trajectory logs in the dataset format, and the `Predictor` trait with the constant-velocity
//! model.
//!
//! Conventions: metres, seconds, radians; ENU world frame (x east, y north), headings counter-
//! clockwise from +x, world-frame velocities. State `q = [x, y, ψ, vx, vy, r]`, input
//! `u = [u1, u2, u3, u4]` thruster forces in newtons.

pub mod error;
pub mod files;
pub mod geometry;
pub mod grid;
pub mod log;
pub mod map;
pub mod map_server;
pub mod predict;
pub mod route;
pub mod run_folder;
pub mod scenario;
pub mod scenario_file;
pub mod seed;
pub mod shipped;
pub mod sim;
pub mod test_maps;
pub mod traffic;
pub mod vessel;

pub use error::WorldError;
pub use geometry::{OrientedRect, Polygon, Vec2, wrap_angle};
pub use map::{Map, Region, RegionTag};
pub use predict::{AgentHistory, ConstantVelocity, Forecast, PredictionScene, Predictor};
pub use route::{Route, RouteConfig, RouteFollower, RoutePlanner};
pub use scenario::{Scenario, ScenarioRequest, ScenarioVessel, sample_scenario};
pub use scenario_file::ScenarioFile;
pub use shipped::{load_shipped, map_code, resolve_map, resolve_map_in, shipped_names};
pub use sim::{
    AgentId, Contact, DeadlockReason, Outcome, OutcomeKind, SimConfig, SimVessel, VesselStatus,
    World,
};
pub use vessel::{Thrust, VesselParams, VesselState, holding_thrust};
