//! Small maps shared by the tests, examples and benchmarks of every crate (and usable by
//! users' own tests): one definition of each test canal.

use crate::map::Map;

/// A straight 24 m canal along x (water for 8 ≤ y ≤ 32), 120 m long, nothing in it: the head-on
/// fixture of the planner and the decentralized methods.
pub const STRAIGHT_CANAL: &str = r#"
code = "SC"
name = "straight-canal"
description = "A straight 24 m canal, 120 m long (test fixture)"
width_m = 120.0
height_m = 40.0
[[water]]
name = "canal"
points = [[0.0, 8.0], [120.0, 8.0], [120.0, 32.0], [0.0, 32.0], [0.0, 8.0]]
"#;

/// A straight 24 m canal along x (water for 8 ≤ y ≤ 32), 100 m long, with a pier on the north
/// quay at x 49–51, a houseboat moored on the south quay at x 60–82, and two regions (west → east,
/// east → west) tagged for every use.
pub const STRAIGHT_WITH_PIER: &str = r#"
code = "ST"
name = "straight"
title = "Straight test canal"
description = "Test canal"
width_m = 100.0
height_m = 40.0
[[water]]
name = "canal"
points = [[0.0, 8.0], [100.0, 8.0], [100.0, 32.0], [0.0, 32.0], [0.0, 8.0]]
[[obstacle]]
name = "pier"
kind = "pier"
points = [[49.0, 28.0], [51.0, 28.0], [51.0, 32.0], [49.0, 32.0], [49.0, 28.0]]
[[obstacle]]
name = "houseboat"
kind = "houseboat"
points = [[60.0, 8.5], [82.0, 8.5], [82.0, 13.0], [60.0, 13.0], [60.0, 8.5]]
[[region]]
name = "west"
tags = ["low", "high", "dataset"]
min = [2.0, 11.0]
max = [20.0, 29.0]
goals = ["east"]
[[region]]
name = "east"
tags = ["low", "high", "dataset"]
min = [80.0, 14.0]
max = [98.0, 29.0]
goals = ["west"]
"#;

/// A fixture's text as a map rasterised at `resolution_m`.
///
/// # Panics
/// If the text is not a valid map: fixtures are constants of this module, tested below.
#[allow(clippy::expect_used)]
pub fn load(text: &str, resolution_m: f64) -> Map {
    Map::from_toml_str(text, "fixture.toml", Some(resolution_m)).expect("fixture maps are valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixtures_load() {
        for t in [STRAIGHT_CANAL, STRAIGHT_WITH_PIER] {
            assert!(Map::from_toml_str(t, "f.toml", Some(0.5)).is_ok());
        }
    }
}
