//! # gracht on a boat: ROS 2 and MCAP
//!
//! - [`node`]: `gracht ros2 node`, one autonomous vessel's planner as a ROS 2 node — odometry
//!   in, thrusts, paths, markers and a status out, at a fixed rate with a deadline.
//! - [`sim`]: `gracht ros2 sim`, the simulator as a ROS 2 node — every vessel's odometry and
//!   `/clock` out, the autonomous vessels' thrusts in — so that the closed loop runs as separate
//!   processes over DDS, as on a boat.
//! - [`mcap`]: `gracht export mcap`, a run as an MCAP file that Foxglove opens (its scene,
//!   frame, grid and log schemas) and `ros2 bag play` replays (CDR odometry and paths).
//! - [`msgs`]: the ROS 2 messages, serialized as CDR by serde; [`frames`]: between ROS frames
//!   and gracht's map frame.
//!
//! Everything is pure Rust (RustDDS via `ros2-client`): no ROS installation is needed to build,
//! and a ROS 2 node on the same DDS domain talks to it as to any other node. Topics, frames and
//! message types are in the README's "On a boat".

pub mod config;
pub mod dds;
pub mod frames;
pub mod mcap;
pub mod msgs;
pub mod node;
pub mod sim;

/// What can go wrong; every message names the file, key, topic or vessel.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    #[error("{0}")]
    Config(String),
    #[error("DDS: {0}")]
    Dds(String),
    #[error("{0}")]
    Io(String),
    #[error(transparent)]
    Autopilot(#[from] gracht_autopilot::AutopilotError),
    #[error(transparent)]
    World(#[from] gracht_world::WorldError),
}
