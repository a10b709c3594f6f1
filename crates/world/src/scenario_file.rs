//! Scenario files: explicit vessels — start pose, goal — on any map, so that a map without
//! regions (a map_server map, say) can host an experiment, and a sampled scenario can be kept and
//! sailed again exactly (`gracht run --save-scenario` / `--scenario`).
//!
//! ```toml
//! map = "prinsengracht"      # a shipped name or code, or a map file relative to this file
//! vessel = "roboat-full"     # optional: the vessel preset of every vessel (default: the map's)
//!
//! [[vessels]]
//! start = [12.0, 30.5]       # m, world frame (x east, y north)
//! heading_deg = 90.0         # optional (or heading_rad): default along the route's first 3 m
//! goal = [40.0, 31.0]
//!
//! [[vessels]]
//! start = [50.0, 12.0]
//! goal = [20.0, 60.0]
//! ```
//!
//! Every vessel starts at rest and follows the route the route planner gives from its start to its
//! goal. A start hull on land or overlapping another's, a goal off the water, a goal without a
//! route, or an unknown key is an error naming the file and the vessel.

use crate::error::WorldError;
use crate::geometry::Vec2;
use crate::map::{Map, RegionTag};
use crate::route::RoutePlanner;
use crate::scenario::{Scenario, ScenarioVessel};
use crate::sim::AgentId;
use crate::vessel::{VesselParams, VesselState};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The region name that vessels of a scenario file carry in summaries.
pub const FILE_REGION: &str = "file";

/// A scenario file's contents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// The map: a shipped name or code, or a map file (relative to the scenario file). Optional
    /// when the command names the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// The vessel preset of every vessel (default: the map's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vessel: Option<String>,
    pub vessels: Vec<FileVessel>,
}

/// One vessel of a scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileVessel {
    /// Start position, m.
    pub start: [f64; 2],
    /// Heading at the start, degrees counter-clockwise from east.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
    /// Heading at the start, rad (what `--save-scenario` writes: exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_rad: Option<f64>,
    /// Goal position, m.
    pub goal: [f64; 2],
}

impl ScenarioFile {
    /// Reads and parses a scenario file (not yet checked against a map).
    pub fn read(path: &Path) -> Result<Self, WorldError> {
        let text = std::fs::read_to_string(path).map_err(|e| WorldError::io(path, e))?;
        toml::from_str(&text).map_err(|e| WorldError::Parse {
            origin: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The file of a scenario (sampled or loaded): exact starts, headings and goals.
    pub fn from_scenario(s: &Scenario, map: Option<String>, vessel: Option<String>) -> Self {
        Self {
            map,
            vessel,
            vessels: s
                .vessels
                .iter()
                .map(|v| FileVessel {
                    start: [v.start.x, v.start.y],
                    heading_deg: None,
                    heading_rad: Some(v.start.heading),
                    goal: [v.goal.x, v.goal.y],
                })
                .collect(),
        }
    }

    /// The file as TOML.
    pub fn to_toml(&self) -> Result<String, WorldError> {
        toml::to_string_pretty(self).map_err(|e| WorldError::Parse {
            origin: "scenario".into(),
            message: format!("cannot write the scenario: {e}"),
        })
    }

    /// The scenario on `map`: each vessel checked (start hull clear of land and of the other
    /// starts, goal in open water, a route from start to goal); errors name `origin` (the file)
    /// and the vessel.
    pub fn scenario(
        &self,
        origin: &str,
        map: &Map,
        planner: &RoutePlanner,
        params: &VesselParams,
    ) -> Result<Scenario, WorldError> {
        let err = |key: String, message: String| WorldError::Config {
            origin: origin.to_string(),
            key,
            message,
        };
        if self.vessels.is_empty() {
            return Err(err(
                "vessels".into(),
                "is empty: a scenario needs at least one vessel".into(),
            ));
        }
        let mut vessels: Vec<ScenarioVessel> = Vec::with_capacity(self.vessels.len());
        let mut routes = Vec::with_capacity(self.vessels.len());
        for (i, v) in self.vessels.iter().enumerate() {
            let key = format!("vessels[{i}]");
            let finite = |p: [f64; 2], what: &str| {
                if p.iter().all(|c| c.is_finite()) {
                    Ok(Vec2::new(p[0], p[1]))
                } else {
                    Err(err(
                        format!("{key}.{what}"),
                        "is not a finite position".into(),
                    ))
                }
            };
            let (start, goal) = (finite(v.start, "start")?, finite(v.goal, "goal")?);
            let half_beam = 0.5 * params.beam_m;
            if map.clearance(goal) < half_beam {
                return Err(err(
                    format!("{key}.goal"),
                    format!(
                        "({:.1}, {:.1}) is not in open water on {} (clearance {:.2} m, the vessel needs {half_beam:.2} m)",
                        goal.x,
                        goal.y,
                        map.name,
                        map.clearance(goal)
                    ),
                ));
            }
            let route = planner
                .plan(start, goal)
                .map_err(|e| err(key.clone(), e.to_string()))?;
            let heading = match (v.heading_deg, v.heading_rad) {
                (Some(_), Some(_)) => {
                    return Err(err(
                        key.clone(),
                        "give heading_deg or heading_rad, not both".into(),
                    ));
                }
                (Some(d), None) if d.is_finite() => d.to_radians(),
                (None, Some(r)) if r.is_finite() => r,
                (None, None) => (route.point_at(3.0) - start).angle(),
                _ => return Err(err(key.clone(), "the heading must be finite".into())),
            };
            let hull = params.hull(start, heading);
            if map.hull_collides(&hull) {
                return Err(err(
                    format!("{key}.start"),
                    format!(
                        "({:.1}, {:.1}): the hull at heading {:.0}° touches land on {}",
                        start.x,
                        start.y,
                        heading.to_degrees(),
                        map.name
                    ),
                ));
            }
            for (j, o) in vessels.iter().enumerate() {
                if params
                    .hull(o.start.position(), o.start.heading)
                    .overlaps(&hull)
                {
                    return Err(err(
                        format!("{key}.start"),
                        format!("overlaps the hull of vessels[{j}]"),
                    ));
                }
            }
            vessels.push(ScenarioVessel {
                id: i as AgentId,
                start: VesselState::at_rest(start, heading),
                goal,
                start_region: FILE_REGION.into(),
                goal_region: FILE_REGION.into(),
            });
            routes.push(route);
        }
        // Not sampled: no regions and no seed decided it (the tag and seed fields of a sampled
        // scenario; nothing downstream reads them from a scenario file's).
        Ok(Scenario {
            map: map.name.clone(),
            tag: RegionTag::Low,
            seed: 0,
            vessels,
            routes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::tests::straight;
    use crate::route::RouteConfig;
    use crate::scenario::{ScenarioRequest, sample_scenario};

    /// The straight test canal, its vessel and route planner.
    fn fixture() -> (Map, VesselParams, RoutePlanner) {
        let map = straight();
        let p = VesselParams::preset("roboat-full").unwrap();
        let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
        (map, p, rp)
    }

    #[test]
    fn a_sampled_scenario_saved_and_loaded_is_the_same() {
        let (map, p, rp) = fixture();
        let s = sample_scenario(
            &map,
            &rp,
            &p,
            &ScenarioRequest::new(2, RegionTag::Low, 7, &p),
        )
        .unwrap();
        let text = ScenarioFile::from_scenario(&s, Some("straight".into()), None)
            .to_toml()
            .unwrap();
        let file: ScenarioFile = toml::from_str(&text).unwrap();
        let back = file.scenario("s.toml", &map, &rp, &p).unwrap();
        assert_eq!(back.vessels.len(), 2);
        for (a, b) in s.vessels.iter().zip(&back.vessels) {
            assert_eq!(a.start, b.start);
            assert_eq!(a.goal, b.goal);
        }
        assert_eq!(back.routes, s.routes);
    }

    #[test]
    fn bad_vessels_are_errors_naming_the_file_and_vessel() {
        let (map, p, rp) = fixture();
        let s = sample_scenario(
            &map,
            &rp,
            &p,
            &ScenarioRequest::new(1, RegionTag::Low, 3, &p),
        )
        .unwrap();
        let v = &s.vessels[0];
        let ok = FileVessel {
            start: [v.start.x, v.start.y],
            heading_deg: None,
            heading_rad: None,
            goal: [v.goal.x, v.goal.y],
        };
        let check = |vessels: Vec<FileVessel>| {
            ScenarioFile {
                map: None,
                vessel: None,
                vessels,
            }
            .scenario("my.toml", &map, &rp, &p)
            .map(|_| ())
            .map_err(|e| e.to_string())
        };
        check(vec![ok.clone()]).unwrap();
        let e = check(vec![]).unwrap_err();
        assert!(e.contains("my.toml") && e.contains("at least one"), "{e}");
        let e = check(vec![ok.clone(), ok.clone()]).unwrap_err();
        assert!(e.contains("vessels[1].start` overlaps"), "{e}");
        let far = FileVessel {
            goal: [1e4, 1e4],
            ..ok.clone()
        };
        let e = check(vec![far]).unwrap_err();
        assert!(e.contains("vessels[0].goal"), "{e}");
        let both = FileVessel {
            heading_deg: Some(0.0),
            heading_rad: Some(0.0),
            ..ok.clone()
        };
        assert!(check(vec![both]).unwrap_err().contains("not both"));
        let e = toml::from_str::<ScenarioFile>(
            "vessels = [{ start = [1, 2], goal = [3, 4], kind = \"x\" }]",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("kind"), "{e}");
    }
}
