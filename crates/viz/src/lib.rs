//! # gracht-viz
//!
//! Pictures of canal maps and of runs on them (paper Figs. 1, 5), as PNG or SVG.
//!
//! - [`render_map`] draws a [`gracht_world::Map`] — from its water and obstacle polygons when it
//!   has them, otherwise (ROS `map_server` maps) from its occupancy grid — at an equal aspect ratio
//!   with axes in metres, a scale bar, its start/goal regions and a legend, and optionally a
//!   [`Scene`] over it.
//! - A [`Scene`] is the format-independent description of what happened: per vessel a
//!   [`VesselTrack`] (states over time, start, goal, hull size, the planned trajectory and local
//!   goal at the scene's moment). Animations and the HTML replay build on the same description.
//! - [`style`] holds the colours, so every view gives a vessel the same colour.
//!
//! - [`boxplot`] draws distributions per group and series (distance and time per map and method).
//! - [`replay`] reads a recorded run folder; [`animate`] turns it into a GIF and [`html`] into a
//!   self-contained HTML replay viewer.
//!
//! Text uses the embedded DejaVu Sans (no system fonts needed).

pub mod animate;
pub mod boxplot;
mod chart;
mod error;
pub mod errorplot;
mod font;
pub mod html;
mod layout;
mod render;
pub mod replay;
mod scene;
pub mod style;

pub use animate::{AnimateOptions, AnimationReport, write_gif};
pub use boxplot::{BoxGroup, write_box_plot};
pub use error::VizError;
pub use errorplot::{ErrorSeries, write_error_plot};
pub use html::write_replay_html;
pub use render::{RenderOptions, render_map, render_rgb};
pub use replay::Replay;
pub use scene::{DEFAULT_GOAL_TOLERANCE_M, Scene, VesselTrack};

#[cfg(test)]
mod tests;
