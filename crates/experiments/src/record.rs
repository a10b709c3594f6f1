//! One episode recorded as a run folder (`gracht run`): the trajectory log, every step's plans and
//! the typed [`RunSummary`] (`gracht_world::run_folder`), built here so that the CLI only parses
//! and calls, and any other caller (a script, a suite's chosen experiment) writes the same folder.

use crate::episode::EpisodeSetup;
use crate::error::ExperimentError;
use crate::methods::{Method, StepView, method_label, run_method};
use gracht_world::VesselParams;
use gracht_world::files::write_atomic;
use gracht_world::log::{TrajectoryRecord, TrajectoryRecorder, write_csv};
use gracht_world::run_folder::{
    CooperationEstimate, DefenceEvent, DefenceSteps, PlanFrame, PlannerTimes, PlansFile,
    RuleViolations, RunFiles, RunSummary, SUMMARY_FORMAT_VERSION, VesselPlan, VesselSummary, files,
};
use gracht_world::{AgentId, RegionTag, VesselState, VesselStatus, World};
use std::path::Path;
use std::time::Instant;

/// What the summary says about how the run was asked for (beyond the episode set-up).
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// The map as the user named it (a shipped name or code, or a file path).
    pub map_source: String,
    pub regions: RegionTag,
    pub seed: u64,
    /// Vessel preset name.
    pub vessel: String,
}

/// A finished, recorded run: what [`RecordedRun::write`] puts in a run folder.
#[derive(Clone, Debug)]
pub struct RecordedRun {
    pub summary: RunSummary,
    pub plans: PlansFile,
    pub records: Vec<TrajectoryRecord>,
}

/// Every 5th point of a planned trajectory: enough for pictures, a fifth of the bytes.
fn thin(traj: &[VesselState]) -> Vec<[f64; 2]> {
    traj.iter()
        .step_by(gracht_world::run_folder::PLAN_POINT_EVERY)
        .map(|q| [q.x, q.y])
        .collect()
}

/// The plans of one step as the replay shows them: each vessel's local goal, planned trajectory
/// and (decentralized) the goals it estimated for the others, at the time the plan started from.
fn plan_frame(world: &World, view: StepView<'_>) -> Option<PlanFrame> {
    let t = ((world.step_index - 1) as f64 * world.config.dt_s * 1e6).round() / 1e6;
    match view {
        StepView::Centralized(plan) => plan.failure.is_none().then(|| PlanFrame {
            t,
            vessels: plan
                .agents
                .iter()
                .map(|a| VesselPlan {
                    id: a.id,
                    goal: [a.goal.x, a.goal.y],
                    planned: thin(&a.trajectory),
                    estimated: Vec::new(),
                    cooperation: Vec::new(),
                    defence: None,
                    overtaking: None,
                })
                .collect(),
        }),
        StepView::Navigation(steps) => Some(PlanFrame {
            t,
            vessels: steps
                .iter()
                .filter(|s| s.plan.failure.is_none())
                .map(|s| VesselPlan {
                    id: s.id,
                    goal: [s.goal.x, s.goal.y],
                    planned: s
                        .plan
                        .agents
                        .first()
                        .map(|a| thin(&a.trajectory))
                        .unwrap_or_default(),
                    estimated: s.estimated.iter().map(|(o, g)| (*o, [g.x, g.y])).collect(),
                    cooperation: s
                        .cooperation
                        .iter()
                        .map(|&(of, estimate, joint)| CooperationEstimate {
                            of,
                            estimate,
                            joint,
                        })
                        .collect(),
                    defence: s.defence.map(|d| DefenceEvent {
                        other: d.threat.other,
                        gap_m: d.threat.gap_m,
                        in_s: d.threat.in_s,
                        evasive: d.acted,
                    }),
                    overtaking: s.overtaking,
                })
                .collect(),
        }),
    }
}

/// Runs one episode with `method` and records it. `progress` sees the world after every step,
/// the step's planner time (ms) and its first planning failure, if any.
pub fn record_run(
    setup: &EpisodeSetup<'_>,
    method: &Method,
    info: &RunInfo,
    mut progress: impl FnMut(&World, f64, Option<String>),
) -> Result<RecordedRun, ExperimentError> {
    let wall = Instant::now();
    let mut plans = PlansFile::default();
    let mut defence: std::collections::BTreeMap<AgentId, DefenceSteps> = Default::default();
    let defended = matches!(
        method,
        Method::Decentralized {
            defence: Some(_),
            ..
        }
    );
    let (result, metrics) = run_method(
        setup,
        method,
        TrajectoryRecorder::new(0, 0.0, 0),
        |world, view| {
            if let Some(f) = plan_frame(world, view) {
                plans.frames.push(f);
            }
            if let StepView::Navigation(steps) = view {
                for st in steps {
                    if let Some(d) = st.defence {
                        let e = defence.entry(st.id).or_default();
                        e.fired += 1;
                        e.acted += d.acted as usize;
                    }
                }
            }
            progress(world, view.planner_ms(), view.failure());
        },
    )?;
    let wall_time_s = wall.elapsed().as_secs_f64();
    let (world, outcome, scenario) = (&result.world, result.outcome, setup.scenario);
    let vessels = vessel_summaries(&result, scenario, &defence, defended);
    let summary = RunSummary {
        format_version: SUMMARY_FORMAT_VERSION,
        map: setup.map.name.clone(),
        map_source: info.map_source.clone(),
        caption: caption(method, info, world, scenario, outcome),
        dt_s: setup.sim.dt_s,
        goal_tolerance_m: setup.sim.goal_tolerance_m,
        regions: info.regions.as_str().to_string(),
        seed: info.seed,
        n_vessels: scenario.vessels.len(),
        vessel: info.vessel.clone(),
        // A preset of the user's (not shipped): recorded, so that the viewers can draw it.
        vessel_params: (VesselParams::preset(&info.vessel).ok().as_ref() != Some(setup.params))
            .then(|| setup.params.clone()),
        method: method.name().to_string(),
        outcome,
        outcome_label: outcome.kind(),
        sim_time_s: world.time_s,
        steps: world.step_index,
        wall_time_s,
        planner_ms_per_step: PlannerTimes::of(&result.planner_ms),
        planner_failures: result.failures,
        rule_violations: RuleViolations {
            head_on: metrics.head_on_pairs.len(),
            crossing: metrics.crossing_pairs.len(),
            head_on_pairs: metrics.head_on_pairs.clone(),
            crossing_pairs: metrics.crossing_pairs.clone(),
            head_on_encounters: metrics.head_on_encounters,
            crossing_encounters: metrics.crossing_encounters,
            inland: metrics.inland.by_rule(),
        },
        goal_de_m: metrics.goal_de_m,
        n_samples: setup.planner.n_samples,
        n_steps: setup.planner.n_steps,
        vessels,
        files: RunFiles::default(),
    };
    Ok(RecordedRun {
        summary,
        plans,
        records: result.records,
    })
}

/// Each vessel's line of `summary.json`.
fn vessel_summaries(
    result: &crate::EpisodeResult,
    scenario: &gracht_world::Scenario,
    defence: &std::collections::BTreeMap<AgentId, DefenceSteps>,
    defended: bool,
) -> Vec<VesselSummary> {
    let world = &result.world;
    world
        .vessels
        .iter()
        .zip(scenario.vessels.iter().zip(&scenario.routes))
        .map(|(v, (s, route))| VesselSummary {
            id: v.id,
            start: [s.start.x, s.start.y],
            goal: [v.goal.x, v.goal.y],
            start_region: s.start_region.clone(),
            goal_region: s.goal_region.clone(),
            status: v.status,
            time_s: match v.status {
                VesselStatus::Done { time_s } => Some(time_s),
                _ => None,
            },
            distance_m: v.distance_m,
            route_length_m: route.length(),
            kind: v.kind,
            closest_approach_m: result
                .closest_approach
                .iter()
                .filter(|(a, _, _)| *a == v.id)
                .map(|(_, o, d)| (*o, *d))
                .collect(),
            defence: (defended && v.kind.is_autonomous())
                .then(|| defence.get(&v.id).copied().unwrap_or_default()),
            hull_m: s.hull_m,
        })
        .collect()
}

/// The one line under a picture's title: method, traffic, regions or scenario file, seed,
/// outcome.
fn caption(
    method: &Method,
    info: &RunInfo,
    world: &World,
    scenario: &gracht_world::Scenario,
    outcome: gracht_world::Outcome,
) -> String {
    let from_file = scenario
        .vessels
        .iter()
        .all(|v| v.start_region == gracht_world::scenario_file::FILE_REGION);
    let driven = world
        .vessels
        .iter()
        .filter(|v| !v.kind.is_autonomous())
        .count();
    format!(
        "{}{}, {}, seed {}: {outcome}",
        method_label(method.name()),
        if driven > 0 {
            format!(
                " ({} autonomous among {driven} non-cooperative)",
                world.vessels.len() - driven
            )
        } else {
            String::new()
        },
        if from_file {
            "scenario file".to_string()
        } else {
            format!("{} regions", info.regions.as_str())
        },
        info.seed
    )
}

impl RecordedRun {
    /// Writes `trajectory.csv`, `plans.json` and, last (it marks the folder complete),
    /// `summary.json` into `dir`, each through a temporary file and a rename.
    pub fn write(&self, dir: &Path) -> Result<(), ExperimentError> {
        write_csv(&dir.join(files::TRAJECTORY), &self.records)?;
        let plans = serde_json::to_string(&self.plans)
            .map_err(|e| ExperimentError::Invalid(format!("cannot serialise the plans: {e}")))?;
        write_atomic(&dir.join(files::PLANS), plans.as_bytes())?;
        write_atomic(
            &dir.join(files::SUMMARY),
            self.summary.to_json()?.as_bytes(),
        )?;
        Ok(())
    }
}
