//! A recorded run as the animation and the HTML replay read it: `summary.json` (map, vessel
//! preset, outcome, per-vessel statuses), `trajectory.csv` (the states, SPEC §6 columns) and,
//! when the run recorded them, `plans.json` (per step, every vessel's local goal, planned
//! trajectory and the local goals it estimated for the others). Without `plans.json` a run
//! still replays, just without plans.

use crate::error::VizError;
use crate::scene::{Scene, VesselTrack};
use gracht_world::log::read_csv;
use gracht_world::{AgentId, Vec2, VesselParams, VesselState};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What one vessel planned at one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VesselPlan {
    pub id: AgentId,
    /// Its own local goal, m.
    pub goal: [f64; 2],
    /// Its planned trajectory (positions, thinned), m.
    pub planned: Vec<[f64; 2]>,
    /// The local goals it estimated for the other vessels: `(other id, goal)`.
    #[serde(default)]
    pub estimated: Vec<(AgentId, [f64; 2])>,
}

/// Every vessel's plan at one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFrame {
    /// Simulation time of the state the plan started from, s.
    pub t: f64,
    pub vessels: Vec<VesselPlan>,
}

/// `plans.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlansFile {
    pub frames: Vec<PlanFrame>,
}

/// One vessel of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayVessel {
    pub id: AgentId,
    pub label: String,
    pub length_m: f64,
    pub beam_m: f64,
    pub start: Vec2,
    pub goal: Vec2,
    /// (time s, state), 10 Hz, until it arrived or the episode ended.
    pub states: Vec<(f64, VesselState)>,
    /// `active`, `done` or `collided`, and the time it arrived if it did.
    pub status: String,
    pub done_time_s: Option<f64>,
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// Where it was read from.
    pub dir: PathBuf,
    /// The map as given to `gracht run` (a shipped name or a file path).
    pub map: String,
    /// One line: method, regions, seed, outcome.
    pub caption: String,
    pub outcome: String,
    pub dt_s: f64,
    pub goal_tolerance_m: f64,
    pub vessels: Vec<ReplayVessel>,
    /// Empty when the run recorded no plans.
    pub plans: Vec<PlanFrame>,
}

fn read_json(path: &Path) -> Result<serde_json::Value, VizError> {
    let text = std::fs::read_to_string(path).map_err(|source| VizError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| VizError::invalid(path, format!("not valid JSON: {e}")))
}

impl Replay {
    /// Reads a run folder written by `gracht run`.
    pub fn load(dir: &Path) -> Result<Replay, VizError> {
        let sp = dir.join("summary.json");
        let s = read_json(&sp)?;
        let field = |k: &str| {
            s.get(k)
                .ok_or_else(|| VizError::invalid(&sp, format!("missing key `{k}`")))
        };
        let str_of = |k: &str| -> Result<String, VizError> {
            field(k)?
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| VizError::invalid(&sp, format!("`{k}` is not a string")))
        };
        let map = s
            .get("map_source")
            .and_then(|v| v.as_str())
            .map(str::to_string)
            .map_or_else(|| str_of("map"), Ok)?;
        let preset = str_of("vessel")?;
        let params =
            VesselParams::preset(&preset).map_err(|e| VizError::invalid(&sp, e.to_string()))?;
        let outcome = str_of("outcome_label")?;
        let method = s
            .get("method")
            .and_then(|v| v.as_str())
            .unwrap_or("centralized");
        let caption = format!(
            "{}, {} regions, seed {}: {}",
            if method == "centralized" {
                "centralized IA-MPPI"
            } else {
                method
            },
            s.get("regions").and_then(|v| v.as_str()).unwrap_or("?"),
            s.get("seed").and_then(|v| v.as_u64()).unwrap_or(0),
            outcome
        );
        let cp = dir.join("trajectory.csv");
        let records = read_csv(&cp).map_err(|e| VizError::invalid(&cp, e.to_string()))?;
        let list = field("vessels")?
            .as_array()
            .ok_or_else(|| VizError::invalid(&sp, "`vessels` is not a list"))?;
        let mut vessels = Vec::new();
        for (i, v) in list.iter().enumerate() {
            let bad = |k: &str| {
                VizError::invalid(&sp, format!("vessels[{i}].{k} is missing or malformed"))
            };
            let id = v
                .get("id")
                .and_then(|x| x.as_u64())
                .ok_or_else(|| bad("id"))? as AgentId;
            let pt = |k: &str| -> Result<Vec2, VizError> {
                let a = v.get(k).and_then(|x| x.as_array()).ok_or_else(|| bad(k))?;
                match (
                    a.first().and_then(|x| x.as_f64()),
                    a.get(1).and_then(|x| x.as_f64()),
                ) {
                    (Some(x), Some(y)) => Ok(Vec2::new(x, y)),
                    _ => Err(bad(k)),
                }
            };
            let status = v
                .get("status")
                .and_then(|x| x.get("status"))
                .and_then(|x| x.as_str())
                .unwrap_or("active")
                .to_string();
            let states: Vec<(f64, VesselState)> = records
                .iter()
                .filter(|r| r.vessel_id == id)
                .map(|r| (r.timestamp, r.state()))
                .collect();
            if states.is_empty() {
                return Err(VizError::invalid(&cp, format!("no rows for vessel {id}")));
            }
            vessels.push(ReplayVessel {
                id,
                label: format!("vessel {id}"),
                length_m: params.length_m,
                beam_m: params.beam_m,
                start: pt("start")?,
                goal: pt("goal")?,
                states,
                status,
                done_time_s: v.get("time_s").and_then(|x| x.as_f64()),
            });
        }
        let pp = dir.join("plans.json");
        let plans = if pp.exists() {
            let text = std::fs::read_to_string(&pp).map_err(|source| VizError::Io {
                path: pp.clone(),
                source,
            })?;
            serde_json::from_str::<PlansFile>(&text)
                .map_err(|e| VizError::invalid(&pp, format!("malformed: {e}")))?
                .frames
        } else {
            Vec::new()
        };
        Ok(Replay {
            dir: dir.to_path_buf(),
            map,
            caption,
            outcome,
            dt_s: 0.1,
            goal_tolerance_m: gracht_viz_default_tolerance(&s),
            vessels,
            plans,
        })
    }

    /// Duration of the recording, s.
    pub fn duration_s(&self) -> f64 {
        self.vessels
            .iter()
            .filter_map(|v| v.states.last().map(|s| s.0))
            .fold(0.0, f64::max)
    }

    /// The plans in force at time `t` (the last frame at or before it).
    pub fn plans_at(&self, t: f64) -> Option<&PlanFrame> {
        let n = self.plans.partition_point(|f| f.t <= t + 1e-9);
        n.checked_sub(1).map(|i| &self.plans[i])
    }

    /// The scene of the whole run (`time_s: None`) or of one moment.
    pub fn scene(&self, time_s: Option<f64>) -> Scene {
        let plans = time_s.and_then(|t| self.plans_at(t));
        let vessels = self
            .vessels
            .iter()
            .map(|v| {
                let p = plans.and_then(|f| f.vessels.iter().find(|p| p.id == v.id));
                VesselTrack {
                    id: v.id,
                    label: v.label.clone(),
                    length_m: v.length_m,
                    beam_m: v.beam_m,
                    states: v.states.clone(),
                    start: v.start,
                    goal: v.goal,
                    planned: p
                        .map(|p| p.planned.iter().map(|q| Vec2::new(q[0], q[1])).collect())
                        .unwrap_or_default(),
                    local_goal: p.map(|p| Vec2::new(p.goal[0], p.goal[1])),
                }
            })
            .collect();
        Scene {
            title: None,
            caption: Some(match time_s {
                Some(t) => format!("{}   t = {t:5.1} s", self.caption),
                None => self.caption.clone(),
            }),
            vessels,
            time_s,
            goal_tolerance_m: self.goal_tolerance_m,
        }
    }
}

fn gracht_viz_default_tolerance(summary: &serde_json::Value) -> f64 {
    summary
        .get("goal_tolerance_m")
        .and_then(|v| v.as_f64())
        .unwrap_or(crate::scene::DEFAULT_GOAL_TOLERANCE_M)
}
