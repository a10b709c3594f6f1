//! The simulation: the vessel model and its presets, the multi-vessel `World` with its
//! collisions and outcomes, and the `Predictor` trait with the constant-velocity model.
//! (Re-exported at the crate root: `gracht_world::vessel`, `sim`, `predict`.)

pub mod predict;
pub mod sim;
pub mod vessel;
