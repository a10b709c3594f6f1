//! A recorded run as the animation and the HTML replay read it: `summary.json` (map, vessel
//! preset, outcome, per-vessel statuses), `trajectory.csv` (the states, the columns of `docs/trajectory-schema.md`) and,
//! when the run recorded them, `plans.json` (per step, every vessel's local goal, planned
//! trajectory and the local goals it estimated for the others). Without `plans.json` a run
//! still replays, just without plans.

use crate::error::VizError;
use crate::scene::{Scene, VesselTrack};
use gracht_world::log::read_csv;
pub use gracht_world::run_folder::{PlanFrame, PlansFile, VesselPlan};
use gracht_world::run_folder::{RunSummary, files};
use gracht_world::traffic::VesselKind;
use gracht_world::{AgentId, Vec2, VesselParams, VesselState, VesselStatus};
use std::path::{Path, PathBuf};

/// One vessel of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayVessel {
    pub id: AgentId,
    pub label: String,
    /// Who steered it (mixed traffic: the label names it too).
    pub kind: VesselKind,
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

impl Replay {
    /// Reads a run folder written by `gracht run` (its `summary.json` of any known version).
    pub fn load(dir: &Path) -> Result<Replay, VizError> {
        let sp = dir.join(files::SUMMARY);
        let summary = RunSummary::read(&sp).map_err(|e| VizError::reading(&sp, e))?;
        let params = match &summary.vessel_params {
            Some(p) => p.clone(),
            None => VesselParams::preset(&summary.vessel)
                .map_err(|e| VizError::invalid(&sp, e.to_string()))?,
        };
        let cp = dir.join(files::TRAJECTORY);
        let records = read_csv(&cp).map_err(|e| VizError::reading(&cp, e))?;
        let mixed = summary.vessels.iter().any(|v| !v.kind.is_autonomous());
        let mut vessels = Vec::new();
        for v in &summary.vessels {
            let states: Vec<(f64, VesselState)> = records
                .iter()
                .filter(|r| r.vessel_id == v.id)
                .map(|r| (r.timestamp, r.state()))
                .collect();
            if states.is_empty() {
                return Err(VizError::invalid(
                    &cp,
                    format!("no rows for vessel {}", v.id),
                ));
            }
            check_track(&cp, &summary, v, &states)?;
            vessels.push(ReplayVessel {
                id: v.id,
                label: if mixed {
                    format!("vessel {} · {}", v.id, v.kind.label())
                } else {
                    format!("vessel {}", v.id)
                },
                kind: v.kind,
                length_m: v.hull_m.map_or(params.length_m, |h| h[0]),
                beam_m: v.hull_m.map_or(params.beam_m, |h| h[1]),
                start: Vec2::new(v.start[0], v.start[1]),
                goal: Vec2::new(v.goal[0], v.goal[1]),
                states,
                status: match v.status {
                    VesselStatus::Active => "active",
                    VesselStatus::Done { .. } => "done",
                    VesselStatus::Collided => "collided",
                }
                .to_string(),
                done_time_s: v.time_s,
            });
        }
        let pp = dir.join(files::PLANS);
        let plans = if pp.exists() {
            PlansFile::read(&pp)
                .map_err(|e| VizError::reading(&pp, e))?
                .frames
        } else {
            Vec::new()
        };
        Ok(Replay {
            dir: dir.to_path_buf(),
            map: summary.map_source,
            caption: summary.caption,
            outcome: summary.outcome_label.label().to_string(),
            dt_s: summary.dt_s,
            goal_tolerance_m: summary.goal_tolerance_m,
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
                    autonomous: v.kind.is_autonomous(),
                    cooperation: p
                        .map(|p| {
                            p.cooperation
                                .iter()
                                .map(|c| (c.of, c.estimate, c.joint))
                                .collect()
                        })
                        .unwrap_or_default(),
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

/// A vessel's rows must go forward in time, one frame apart, and end when the summary says the
/// vessel arrived (or the episode ended): a shuffled, gappy or truncated log is refused, by the
/// one reader both players use.
fn check_track(
    path: &Path,
    summary: &RunSummary,
    v: &gracht_world::run_folder::VesselSummary,
    states: &[(f64, VesselState)],
) -> Result<(), VizError> {
    let dt = summary.dt_s;
    for w in states.windows(2) {
        let step = w[1].0 - w[0].0;
        if !(step > 0.5 * dt && step < 1.5 * dt) {
            return Err(VizError::invalid(
                path,
                format!(
                    "vessel {}: rows at {:.3} s and {:.3} s are not one frame ({dt} s) apart: the log is out of order or has gaps",
                    v.id, w[0].0, w[1].0
                ),
            ));
        }
    }
    let last = states.last().map(|s| s.0).unwrap_or(0.0);
    let end = v.time_s.unwrap_or(summary.sim_time_s);
    if (last - end).abs() > 0.5 * dt {
        return Err(VizError::invalid(
            path,
            format!(
                "vessel {}: the log ends at {last:.1} s but the summary says {end:.1} s: the log is truncated or belongs to another run",
                v.id
            ),
        ));
    }
    Ok(())
}
