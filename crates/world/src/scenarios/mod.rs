//! Scenarios: seeded start/goal sampling in a map's regions, and scenario files with every kind
//! of vessel. (Re-exported at the crate root: `gracht_world::scenario`, `scenario_file`.)

pub mod scenario;
pub mod scenario_file;
