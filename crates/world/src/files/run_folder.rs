//! The files of a run folder (`gracht run`): `summary.json` ([`RunSummary`]), `plans.json`
//! ([`PlansFile`]) and `trajectory.csv` (the [`crate::log`] format). One typed, versioned
//! definition that the writer (`gracht-experiments`) and every reader (the replay, the animation,
//! users' scripts) share.
//!
//! Versions of `summary.json`: 1 — written before the format was typed (no `format_version`,
//! no `dt_s`, no `caption`; read with `dt_s = 0.1`, which every version-1 run used); 2 — this
//! one. A summary from a newer gracht is refused with a message saying so.

use crate::error::WorldError;
use crate::sim::{AgentId, Outcome, OutcomeKind, VesselStatus};
use crate::traffic::VesselKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The version [`RunSummary`] writes.
pub const SUMMARY_FORMAT_VERSION: u32 = 2;

/// File names inside a run folder.
pub mod files {
    pub const SUMMARY: &str = "summary.json";
    pub const TRAJECTORY: &str = "trajectory.csv";
    pub const PLANS: &str = "plans.json";
    pub const PICTURE: &str = "run.png";
    pub const REPLAY: &str = "run.html";
    pub const CONFIG: &str = "config.toml";
}

/// `summary.json`: what a run was and how it went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// [`SUMMARY_FORMAT_VERSION`] when written by this version (1 when absent: see the module docs).
    #[serde(default = "version_one")]
    pub format_version: u32,
    /// The map's name.
    pub map: String,
    /// The map as given to `gracht run` (a shipped name or code, or a file path).
    pub map_source: String,
    /// One line for pictures and players: method, regions, seed, outcome.
    #[serde(default)]
    pub caption: String,
    /// Simulator step, s (= the log's frame interval).
    #[serde(default = "version_one_dt")]
    pub dt_s: f64,
    pub goal_tolerance_m: f64,
    /// Region tag the scenario was sampled from (`high`, `low`, `dataset`).
    pub regions: String,
    pub seed: u64,
    pub n_vessels: usize,
    /// Vessel preset.
    pub vessel: String,
    /// The preset's parameters, when it is not one shipped with gracht (a user's preset file):
    /// what the viewers draw the hulls with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vessel_params: Option<crate::vessel::VesselParams>,
    /// Method name (`centralized`, `ia-mppi-cvm`, …).
    pub method: String,
    pub outcome: Outcome,
    pub outcome_label: OutcomeKind,
    pub sim_time_s: f64,
    /// Simulator steps taken.
    pub steps: u64,
    pub wall_time_s: f64,
    pub planner_ms_per_step: PlannerTimes,
    /// Planner calls that failed (the vessel's thrusters were off for that step).
    pub planner_failures: usize,
    pub rule_violations: RuleViolations,
    /// Mean distance between estimated and true neighbour goals, m (methods that estimate goals).
    pub goal_de_m: Option<f64>,
    /// K.
    pub n_samples: usize,
    /// T.
    pub n_steps: usize,
    pub vessels: Vec<VesselSummary>,
    pub files: RunFiles,
}

fn version_one() -> u32 {
    1
}

fn version_one_dt() -> f64 {
    0.1
}

/// Planner time per simulator step (all planners of the step together), ms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerTimes {
    pub mean: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl PlannerTimes {
    /// Mean and nearest-rank percentiles of `ms` (all zero when empty).
    pub fn of(ms: &[f64]) -> Self {
        let mut sorted = ms.to_vec();
        sorted.sort_by(f64::total_cmp);
        let pct = |q: f64| {
            sorted
                .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        Self {
            mean: sorted.iter().sum::<f64>() / sorted.len().max(1) as f64,
            median: pct(0.5),
            p95: pct(0.95),
            max: pct(1.0),
        }
    }
}

/// Rule violations of a run (definitions in `gracht_experiments::metrics`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleViolations {
    pub head_on: usize,
    pub crossing: usize,
    /// Ordered pairs (violating vessel first) that passed head-on starboard to starboard.
    pub head_on_pairs: Vec<(AgentId, AgentId)>,
    /// Give-way vessels (first) that crossed ahead of the stand-on vessel.
    pub crossing_pairs: Vec<(AgentId, AgentId)>,
    /// Head-on and crossing encounters with a violation, each counted once (absent in summaries
    /// written before this count existed: 0).
    #[serde(default)]
    pub head_on_encounters: usize,
    #[serde(default)]
    pub crossing_encounters: usize,
    /// The inland rules' violations the autonomous vessels committed, by rule (`give_way`,
    /// `overtaking`, `speed`, `keep_starboard`; `docs/rules.md`); only the rules broken.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub inland: std::collections::BTreeMap<String, usize>,
}

/// One vessel of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSummary {
    pub id: AgentId,
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub start_region: String,
    pub goal_region: String,
    pub status: VesselStatus,
    /// When it arrived, s.
    pub time_s: Option<f64>,
    pub distance_m: f64,
    pub route_length_m: f64,
    /// Who steered it (absent in older summaries: autonomous).
    #[serde(default, skip_serializing_if = "VesselKind::is_autonomous_ref")]
    pub kind: VesselKind,
    /// An autonomous vessel's closest approach (centre to centre) to each vessel that is not
    /// autonomous, m: `[other id, distance]` (mixed traffic only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub closest_approach_m: Vec<(AgentId, f64)>,
    /// The methods with the last line of defence (`ia-mppi-*`): how often it fired.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defence: Option<DefenceSteps>,
    /// A hull of its own, `[length, beam]` m (traffic from a scenario file; absent: the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_m: Option<[f64; 2]>,
}

/// The other files of the folder, by role.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFiles {
    pub trajectory: String,
    pub picture: String,
    pub replay: String,
    pub plans: String,
    pub config: String,
}

impl Default for RunFiles {
    fn default() -> Self {
        Self {
            trajectory: files::TRAJECTORY.into(),
            picture: files::PICTURE.into(),
            replay: files::REPLAY.into(),
            plans: files::PLANS.into(),
            config: files::CONFIG.into(),
        }
    }
}

impl RunSummary {
    /// Reads `summary.json` of any version this gracht knows; a newer or malformed one is an
    /// error naming the file and what is wrong.
    pub fn read(path: &Path) -> Result<Self, WorldError> {
        let text = crate::files::read_text(path)?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Parses the text of a `summary.json`; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, WorldError> {
        let parse = |message: String| WorldError::Parse {
            origin: origin.to_string(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| parse(format!("not valid JSON: {e}")))?;
        let version = value
            .get("format_version")
            .map(|v| {
                v.as_u64()
                    .ok_or_else(|| parse("`format_version` is not a number".into()))
            })
            .transpose()?
            .unwrap_or(1);
        if version > SUMMARY_FORMAT_VERSION as u64 {
            return Err(parse(format!(
                "format_version {version} is newer than this gracht reads ({SUMMARY_FORMAT_VERSION}); use a newer gracht"
            )));
        }
        let mut s: RunSummary = serde_json::from_value(value).map_err(|e| parse(e.to_string()))?;
        if s.caption.is_empty() {
            // What the replay of a version-1 run always showed.
            let method = if s.method == "centralized" {
                "centralized IA-MPPI"
            } else {
                &s.method
            };
            s.caption = format!(
                "{method}, {} regions, seed {}: {}",
                s.regions, s.seed, s.outcome_label
            );
        }
        if !(s.dt_s.is_finite() && s.dt_s > 0.0) {
            return Err(parse(format!(
                "`dt_s` must be a positive number, got {}",
                s.dt_s
            )));
        }
        Ok(s)
    }

    /// The text written to `summary.json`.
    pub fn to_json(&self) -> Result<String, WorldError> {
        let mut s = serde_json::to_string_pretty(self).map_err(|e| WorldError::Simulation {
            message: format!("cannot serialise the run summary: {e}"),
        })?;
        s.push('\n');
        Ok(s)
    }
}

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
    /// Cooperation-aware planning (`ca-mppi-*`): how much it estimated each neighbour within its
    /// sensing radius to cooperate, and whether it planned it jointly; absent otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cooperation: Vec<CooperationEstimate>,
    /// The last line of defence (`ia-mppi-*`), at a step where it fired: the chosen plan came
    /// within the margin of a neighbour holding its velocity; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defence: Option<DefenceEvent>,
    /// The slow vessel it was overtaking (`[planner.overtake]`; `goal` is then on the passing
    /// lane); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overtaking: Option<AgentId>,
}

/// A step at which a vessel's last line of defence fired.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DefenceEvent {
    /// The neighbour its chosen plan came closest to, holding its velocity.
    pub other: AgentId,
    /// The gap between the hulls, m, and when, s from then.
    pub gap_m: f64,
    pub in_s: f64,
    /// Whether it took the evasive plan (planned as if nobody reacted); `planned` is then that.
    pub evasive: bool,
}

/// How often a vessel's last line of defence fired over a run (steps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DefenceSteps {
    pub fired: usize,
    /// Of those, the steps at which it took the evasive plan.
    pub acted: usize,
}

/// One neighbour's estimated cooperation, as a vessel saw it at one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CooperationEstimate {
    /// The neighbour.
    pub of: AgentId,
    /// The estimated probability that it cooperates (reacts as the joint plan expects), 0–1.
    pub estimate: f64,
    /// Planned jointly (`true`) or as a fixed obstacle on its forecast.
    pub joint: bool,
}

/// Every vessel's plan at one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFrame {
    /// Simulation time of the state the plan started from, s.
    pub t: f64,
    pub vessels: Vec<VesselPlan>,
}

/// `plans.json` keeps every this many points of a planned trajectory (one per planner step).
pub const PLAN_POINT_EVERY: usize = 5;

/// `plans.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlansFile {
    pub frames: Vec<PlanFrame>,
}

impl PlansFile {
    /// Reads `plans.json`; malformed is an error naming the file.
    pub fn read(path: &Path) -> Result<Self, WorldError> {
        let text = crate::files::read_text(path)?;
        serde_json::from_str(&text).map_err(|e| WorldError::Parse {
            origin: path.display().to_string(),
            message: format!("malformed: {e}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> RunSummary {
        RunSummary {
            format_version: SUMMARY_FORMAT_VERSION,
            map: "prinsengracht".into(),
            map_source: "PG".into(),
            caption: "centralized IA-MPPI, high regions, seed 1: success after 88.8 s".into(),
            dt_s: 0.1,
            goal_tolerance_m: 2.0,
            regions: "high".into(),
            seed: 1,
            n_vessels: 1,
            vessel: "roboat-full".into(),
            vessel_params: None,
            method: "centralized".into(),
            outcome: Outcome::Success { time_s: 88.8 },
            outcome_label: OutcomeKind::Success,
            sim_time_s: 88.8,
            steps: 888,
            wall_time_s: 9.0,
            planner_ms_per_step: PlannerTimes::of(&[1.0, 3.0, 2.0]),
            planner_failures: 0,
            rule_violations: RuleViolations::default(),
            goal_de_m: None,
            n_samples: 4500,
            n_steps: 100,
            vessels: vec![VesselSummary {
                id: 0,
                start: [1.0, 2.0],
                goal: [3.0, 4.0],
                start_region: "a".into(),
                goal_region: "b".into(),
                status: VesselStatus::Done { time_s: 88.8 },
                time_s: Some(88.8),
                distance_m: 50.0,
                route_length_m: 49.0,
                kind: VesselKind::Autonomous,
                closest_approach_m: Vec::new(),
                defence: None,
                hull_m: None,
            }],
            files: RunFiles::default(),
        }
    }

    #[test]
    fn round_trips_and_reads_version_one() {
        let s = summary();
        assert_eq!(s.planner_ms_per_step.median, 2.0);
        let text = s.to_json().unwrap();
        assert_eq!(RunSummary::from_json(&text, "s.json").unwrap(), s);
        // Version 1: no format_version, dt_s or caption.
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for k in ["format_version", "dt_s", "caption"] {
            v.as_object_mut().unwrap().remove(k);
        }
        let old = RunSummary::from_json(&v.to_string(), "old.json").unwrap();
        assert_eq!((old.format_version, old.dt_s), (1, 0.1));
        assert_eq!(
            old.caption,
            "centralized IA-MPPI, high regions, seed 1: success"
        );
    }

    #[test]
    fn newer_or_malformed_summaries_are_refused() {
        let mut v: serde_json::Value = serde_json::from_str(&summary().to_json().unwrap()).unwrap();
        v["format_version"] = 99.into();
        let e = RunSummary::from_json(&v.to_string(), "s.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.json") && e.contains("newer"), "{e}");
        v["format_version"] = 2.into();
        v.as_object_mut().unwrap().remove("vessels");
        let e = RunSummary::from_json(&v.to_string(), "s.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("vessels"), "{e}");
        v["vessels"] = serde_json::json!([]);
        v["dt_s"] = (-1.0).into();
        let e = RunSummary::from_json(&v.to_string(), "s.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dt_s"), "{e}");
    }
}
