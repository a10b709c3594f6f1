//! Canal maps: the TOML map format and ROS map_server maps, rasterised into an occupancy grid
//! with its signed distance field, the shipped maps, and the test canals every crate's tests
//! share. (Re-exported at the crate root: `gracht_world::map`, `grid`, `map_server`, `shipped`,
//! `test_maps`.)

pub mod grid;
pub mod map;
pub mod map_server;
pub mod shipped;
pub mod test_maps;
