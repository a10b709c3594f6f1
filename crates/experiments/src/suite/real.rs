//! The scenario-file suites: `gracht suite real` (scenario files that replay recorded boats
//! around autonomous vessels) and `gracht suite dense` (many autonomous vessels in one junction,
//! bridge or narrow canal: where planning jointly should pay), every method on every file, with
//! each encounter's closest approach and time to collision in the table.
//!
//! An *encounter* is an autonomous vessel and a vessel that is not autonomous whose hulls came
//! within [`ENCOUNTER_GAP_M`] of each other — and in the dense suite also two autonomous vessels
//! (each pair once, the lower id first). Per encounter: the closest approach (the smallest gap
//! between the hulls, m, and when) and the smallest time to collision — at every frame, how long
//! until the hulls would touch if both held their velocity (searched over [`TTC_HORIZON_S`];
//! none when they would not within it; 0 at a collision). Rows are kept per scenario and method
//! (`rows/`), so a suite resumes where it stopped.

use crate::EpisodeSetup;
use crate::error::ExperimentError;
use crate::methods::{Method, PredictorOptions, method_label, sail};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::files::write_atomic;
use gracht_world::log::{TrajectoryRecord, write_csv as write_trajectory_csv};
use gracht_world::{
    AgentId, Map, OutcomeKind, RouteConfig, RoutePlanner, Scenario, ScenarioFile, SimConfig,
    VesselParams, VesselState, VesselStatus,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Hulls closer than this make an encounter, m.
pub const ENCOUNTER_GAP_M: f64 = 20.0;
/// How far ahead the time to collision is searched, s.
pub const TTC_HORIZON_S: f64 = 10.0;

/// The name of the dense suite in its `config.toml`.
pub const DENSE: &str = "dense";

/// A scenario file, loaded: its map, vessel preset and vessels.
#[derive(Clone, Debug)]
pub struct RealScenario {
    /// The file's stem (`scenario-150`): the row's name.
    pub name: String,
    pub path: PathBuf,
    pub map: Arc<Map>,
    pub params: VesselParams,
    pub scenario: Scenario,
}

/// Loads a scenario file as `gracht run --scenario` does: its `map` (a shipped name, or a file
/// relative to it) and `vessel` (default `default_vessel`, else the map's), tracks relative to it.
pub fn load_scenario(path: &Path, default_vessel: &str) -> Result<RealScenario, ExperimentError> {
    let file = ScenarioFile::read(path)?;
    let base = path.parent().unwrap_or(Path::new(""));
    let Some(m) = &file.map else {
        return Err(ExperimentError::dataset(
            path,
            "no map: a scenario of the real suite names its map (`map = \"…\"`)",
        ));
    };
    let source = if gracht_world::shipped::find_shipped(m).is_some() || Path::new(m).is_absolute() {
        m.clone()
    } else {
        base.join(m).display().to_string()
    };
    let map = Arc::new(gracht_world::resolve_map(&source, None)?);
    let vessel = match &file.vessel {
        Some(v) => v.clone(),
        None if default_vessel.is_empty() => map.vessel.clone(),
        None => default_vessel.to_string(),
    };
    let params = VesselParams::preset(&vessel)?;
    let rp = RoutePlanner::new(&map, RouteConfig::for_beam(params.beam_m));
    let mut read = crate::traffic::track_reader(base);
    let scenario = file.scenario(&path.display().to_string(), &map, &rp, &params, &mut read)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    Ok(RealScenario {
        name,
        path: path.to_path_buf(),
        map,
        params,
        scenario,
    })
}

/// What defines a real-traffic suite's episodes (`config.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealSuiteConfig {
    pub suite: String,
    /// The scenario files, as given.
    pub scenarios: Vec<PathBuf>,
    pub methods: Vec<String>,
    pub sim: SimConfig,
    pub planner: PlannerConfig,
    pub cost: CostConfig,
    #[serde(default)]
    pub predictors: PredictorOptions,
}

impl RealSuiteConfig {
    /// The dense suite (`suite = "dense"`): encounters between autonomous vessels count too, and
    /// centralized planning sails the scenarios whose vessels are all autonomous.
    pub fn dense(&self) -> bool {
        self.suite == DENSE
    }

    /// The settings that decide the episodes (not which scenarios and methods are selected).
    fn same_episodes(&self, other: &RealSuiteConfig) -> bool {
        self.sim == other.sim
            && self.planner == other.planner
            && self.cost == other.cost
            && self.predictors == other.predictors
    }
}

/// One encounter of an episode (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Encounter {
    pub autonomous: AgentId,
    pub other: AgentId,
    /// The smallest gap between the hulls, m, and when, s.
    pub closest_gap_m: f64,
    pub closest_at_s: f64,
    /// The smallest time to collision at constant velocity, s (`None`: never within the horizon).
    pub min_ttc_s: Option<f64>,
}

/// One scenario sailed by one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RealRow {
    pub scenario: String,
    pub method: String,
    pub outcome: OutcomeKind,
    pub sim_time_s: f64,
    /// The autonomous vessels, and those that arrived.
    pub autonomous: usize,
    pub arrived: usize,
    /// Per autonomous vessel: when it arrived, s.
    pub time_s: Vec<Option<f64>>,
    /// Rule violations the autonomous vessels committed (per ordered pair).
    pub rule_violations: usize,
    pub encounters: Vec<Encounter>,
    /// The last line of defence (`ia-mppi-*`): vessel-steps it fired and acted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defence: Option<(usize, usize)>,
    pub planner_ms: f64,
    pub wall_s: f64,
}

impl RealRow {
    /// The smallest gap and time to collision over its encounters.
    pub fn closest(&self) -> (Option<f64>, Option<f64>) {
        let gap = self
            .encounters
            .iter()
            .map(|e| e.closest_gap_m)
            .min_by(f64::total_cmp);
        let ttc = self
            .encounters
            .iter()
            .filter_map(|e| e.min_ttc_s)
            .min_by(f64::total_cmp);
        (gap, ttc)
    }
}

/// The encounters of an episode from its records (every vessel every frame); with
/// `between_autonomous`, pairs of autonomous vessels too (the dense suite).
pub fn encounters(
    records: &[TrajectoryRecord],
    scenario: &Scenario,
    params: &VesselParams,
    dt_s: f64,
    between_autonomous: bool,
) -> Vec<Encounter> {
    let own: BTreeMap<AgentId, (bool, VesselParams)> = scenario
        .vessels
        .iter()
        .map(|v| {
            (
                v.id,
                (v.behaviour.kind().is_autonomous(), v.own_params(params)),
            )
        })
        .collect();
    let mut frames: BTreeMap<i64, Vec<&TrajectoryRecord>> = BTreeMap::new();
    for r in records {
        frames
            .entry((r.timestamp / dt_s).round() as i64)
            .or_default()
            .push(r);
    }
    let mut out: BTreeMap<(AgentId, AgentId), Encounter> = BTreeMap::new();
    let state = |r: &TrajectoryRecord| VesselState {
        x: r.x,
        y: r.y,
        heading: r.heading,
        vx: r.vx,
        vy: r.vy,
        yaw_rate: 0.0,
    };
    let ttc_dt = 0.2;
    let ttc_steps = (TTC_HORIZON_S / ttc_dt).round() as usize;
    for (k, frame) in &frames {
        let t = *k as f64 * dt_s;
        for a in frame
            .iter()
            .filter(|r| own.get(&r.vessel_id).is_some_and(|o| o.0))
        {
            let Some((_, pa)) = own.get(&a.vessel_id) else {
                continue;
            };
            for o in frame.iter().filter(|r| {
                own.get(&r.vessel_id)
                    .is_some_and(|o| !o.0 || (between_autonomous && r.vessel_id > a.vessel_id))
            }) {
                let Some((_, po)) = own.get(&o.vessel_id) else {
                    continue;
                };
                let (qa, qo) = (state(a), state(o));
                let centre = qa.position().distance(qo.position());
                let reach = 0.5 * (pa.length_m.hypot(pa.beam_m) + po.length_m.hypot(po.beam_m));
                if centre - reach > ENCOUNTER_GAP_M + 3.0 * TTC_HORIZON_S {
                    continue;
                }
                let gap = pa
                    .hull(qa.position(), qa.heading)
                    .gap(&po.hull(qo.position(), qo.heading));
                // Time to collision if both held their velocity.
                let ttc = (0..=ttc_steps).find_map(|s| {
                    let dt = s as f64 * ttc_dt;
                    let pa_t = qa.position() + gracht_world::Vec2::new(qa.vx, qa.vy) * dt;
                    let po_t = qo.position() + gracht_world::Vec2::new(qo.vx, qo.vy) * dt;
                    (pa.hull(pa_t, qa.heading).gap(&po.hull(po_t, qo.heading)) <= 0.0).then_some(dt)
                });
                let e = out.entry((a.vessel_id, o.vessel_id)).or_insert(Encounter {
                    autonomous: a.vessel_id,
                    other: o.vessel_id,
                    closest_gap_m: f64::INFINITY,
                    closest_at_s: t,
                    min_ttc_s: None,
                });
                if gap < e.closest_gap_m {
                    e.closest_gap_m = gap;
                    e.closest_at_s = t;
                }
                if let Some(ttc) = ttc
                    && e.min_ttc_s.is_none_or(|m| ttc < m)
                {
                    e.min_ttc_s = Some(ttc);
                }
            }
        }
    }
    out.into_values()
        .filter(|e| e.closest_gap_m <= ENCOUNTER_GAP_M)
        .collect()
}

/// Sails one scenario with one method.
pub fn run_real_one(
    cfg: &RealSuiteConfig,
    s: &RealScenario,
    method: &Method,
) -> Result<(RealRow, Vec<TrajectoryRecord>), ExperimentError> {
    let setup = EpisodeSetup {
        map: s.map.clone(),
        params: &s.params,
        sim: &cfg.sim,
        planner: &cfg.planner,
        cost: &cfg.cost,
        scenario: &s.scenario,
    };
    let (result, metrics, wall_s) = sail(&setup, method)?;
    let autonomous: Vec<&gracht_world::SimVessel> = result
        .world
        .vessels
        .iter()
        .filter(|v| v.kind.is_autonomous())
        .collect();
    let time_s: Vec<Option<f64>> = autonomous
        .iter()
        .map(|v| match v.status {
            VesselStatus::Done { time_s } => Some(time_s),
            _ => None,
        })
        .collect();
    let row = RealRow {
        scenario: s.name.clone(),
        method: method.name().to_string(),
        outcome: result.outcome.kind(),
        sim_time_s: result.world.time_s,
        autonomous: autonomous.len(),
        arrived: time_s.iter().flatten().count(),
        time_s,
        rule_violations: metrics.rule_violations(),
        encounters: encounters(
            &result.records,
            &s.scenario,
            &s.params,
            cfg.sim.dt_s,
            cfg.dense(),
        ),
        defence: result.defence.map(|d| (d.fired, d.acted)),
        planner_ms: result.planner_ms.iter().sum::<f64>() / result.planner_ms.len().max(1) as f64,
        wall_s,
    };
    Ok((row, result.records))
}

fn row_path(dir: &Path, scenario: &str, method: &str) -> PathBuf {
    dir.join("rows").join(format!("{scenario}.{method}.json"))
}

/// Whether `method` can sail `s`: centralized planning steers every vessel, so only a scenario
/// whose vessels are all autonomous.
pub fn applies(s: &RealScenario, method: &Method) -> bool {
    !matches!(method, Method::Centralized)
        || s.scenario
            .vessels
            .iter()
            .all(|v| v.behaviour.kind().is_autonomous())
}

/// How many episodes `cfg` sails on `scenarios`: every method on every scenario it [`applies`] to.
pub fn episode_count(
    cfg: &RealSuiteConfig,
    scenarios: &[RealScenario],
) -> Result<usize, ExperimentError> {
    let mut methods = Vec::new();
    for m in &cfg.methods {
        methods.push(Method::parse_with(m, &cfg.predictors)?);
    }
    Ok(scenarios
        .iter()
        .map(|s| methods.iter().filter(|m| applies(s, m)).count())
        .sum())
}

/// Sails every scenario with every method not yet in `dir`, writes `runs.csv`,
/// `encounters.csv` and `table.md`, and returns every row (scenario order, then method order).
/// In the dense suite centralized planning sails only the scenarios it [`applies`] to (no row for
/// the others). `progress` sees each row as it is finished.
pub fn run_real_suite(
    dir: &Path,
    cfg: &RealSuiteConfig,
    scenarios: &[RealScenario],
    progress: &(dyn Fn(&RealRow) + Sync),
) -> Result<Vec<RealRow>, ExperimentError> {
    let mut methods = Vec::new();
    for m in &cfg.methods {
        let method = Method::parse_with(m, &cfg.predictors)?;
        if matches!(method, Method::Centralized) && !cfg.dense() {
            return Err(ExperimentError::Invalid(
                "the real suite's recorded boats cannot be steered: centralized planning does not apply (use ia-mppi-cvm, ia-mppi-lbm, mppi-lbm, …)".into(),
            ));
        }
        methods.push(method);
    }
    let _lock = super::rows::claim_suite_folder(
        dir,
        cfg,
        |old: &RealSuiteConfig| old.same_episodes(cfg),
        "this folder holds a real-traffic suite run with other simulator, planner, cost or predictor settings; resume it with the same settings or use a new folder",
    )?;
    let todo: Vec<(&RealScenario, &Method)> = scenarios
        .iter()
        .flat_map(|s| methods.iter().map(move |m| (s, m)))
        .filter(|(s, m)| applies(s, m) && !row_path(dir, &s.name, m.name()).exists())
        .collect();
    let failed: Mutex<Option<ExperimentError>> = Mutex::new(None);
    todo.par_iter().for_each(|(s, m)| {
        if failed.lock().map(|f| f.is_some()).unwrap_or(true) {
            return;
        }
        let done = run_real_one(cfg, s, m).and_then(|(row, records)| {
            let log = dir
                .join("trajectories")
                .join(format!("{}.{}.csv", s.name, m.name()));
            write_trajectory_csv(&log, &records)?;
            let json = serde_json::to_string_pretty(&row)
                .map_err(|e| ExperimentError::Invalid(format!("cannot serialise the row: {e}")))?;
            write_atomic(&row_path(dir, &s.name, m.name()), json.as_bytes())?;
            Ok(row)
        });
        match done {
            Ok(row) => progress(&row),
            Err(e) => {
                if let Ok(mut f) = failed.lock() {
                    f.get_or_insert(ExperimentError::Invalid(format!(
                        "{} with {}: {e}",
                        s.path.display(),
                        m.name()
                    )));
                }
            }
        }
    });
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut rows = Vec::new();
    for s in scenarios {
        for m in methods.iter().filter(|m| applies(s, m)) {
            let p = row_path(dir, &s.name, m.name());
            rows.push(super::rows::read_row(&p)?);
        }
    }
    write_tables(dir, &rows, cfg.dense())?;
    Ok(rows)
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map(|v| format!("{v:.digits$}")).unwrap_or_default()
}

/// Per method over every scenario it sailed: outcomes, vessels arrived, the mean time per
/// vessel over the scenarios that every method of the rows sailed and won (so that the methods
/// are compared on the same vessels), the closest gap, the smallest TTC, rule violations and the
/// defence.
pub fn summary_markdown(rows: &[RealRow]) -> String {
    let mut methods: Vec<&str> = Vec::new();
    for r in rows {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    let won_by_all = |scenario: &str| {
        methods.iter().all(|m| {
            rows.iter()
                .find(|r| r.scenario == scenario && r.method == *m)
                .is_some_and(|r| r.outcome == OutcomeKind::Success)
        })
    };
    let mut common: Vec<&str> = Vec::new();
    for r in rows {
        if !common.contains(&r.scenario.as_str()) && won_by_all(&r.scenario) {
            common.push(&r.scenario);
        }
    }
    let mut md = format!(
        "| Method | Scenarios won / deadlocked / collided | Vessels arrived | Time / vessel ({} scenarios every method won) | Closest gap | Min. TTC | Rule viol. | Defence fired / acted | Planner ms / step |\n|---|---|---|---|---|---|---|---|---|\n",
        common.len()
    );
    for m in &methods {
        let own: Vec<&RealRow> = rows.iter().filter(|r| r.method == *m).collect();
        let count = |k: OutcomeKind| own.iter().filter(|r| r.outcome == k).count();
        let (s, d) = (count(OutcomeKind::Success), count(OutcomeKind::Deadlock));
        let c = own.len() - s - d;
        let times: Vec<f64> = own
            .iter()
            .filter(|r| common.contains(&r.scenario.as_str()))
            .flat_map(|r| r.time_s.iter().flatten().copied())
            .collect();
        let closest: Vec<(Option<f64>, Option<f64>)> = own.iter().map(|r| r.closest()).collect();
        let gap = closest.iter().filter_map(|c| c.0).min_by(f64::total_cmp);
        let ttc = closest.iter().filter_map(|c| c.1).min_by(f64::total_cmp);
        let defence = own
            .iter()
            .filter_map(|r| r.defence)
            .reduce(|a, b| (a.0 + b.0, a.1 + b.1));
        md.push_str(&format!(
            "| {} | {s} / {d} / {c} | {} / {} | {} | {} | {} | {} | {} | {:.1} |\n",
            method_label(m),
            own.iter().map(|r| r.arrived).sum::<usize>(),
            own.iter().map(|r| r.autonomous).sum::<usize>(),
            if times.is_empty() {
                "—".into()
            } else {
                format!("{:.1} s", times.iter().sum::<f64>() / times.len() as f64)
            },
            gap.map(|g| format!("{g:.2} m")).unwrap_or("—".into()),
            ttc.map(|t| format!("{t:.1} s")).unwrap_or("—".into()),
            own.iter().map(|r| r.rule_violations).sum::<usize>(),
            defence
                .map(|(f, a)| format!("{f} / {a}"))
                .unwrap_or("—".into()),
            own.iter().map(|r| r.planner_ms).sum::<f64>() / own.len().max(1) as f64,
        ));
    }
    md
}

/// `runs.csv`, `encounters.csv` and `table.md` of the rows; `dense`: the dense suite's (its
/// encounters include pairs of autonomous vessels).
pub fn write_tables(dir: &Path, rows: &[RealRow], dense: bool) -> Result<(), ExperimentError> {
    let mut runs = String::from(
        "scenario,method,outcome,sim_time_s,autonomous,arrived,time_s,rule_violations,encounters,min_gap_m,min_ttc_s,defence_fired,defence_acted\n",
    );
    let mut enc =
        String::from("scenario,method,autonomous,other,closest_gap_m,closest_at_s,min_ttc_s\n");
    let mut md = String::from(
        "| Scenario | Method | Outcome | Arrived | Time / vessel | Rule viol. | Encounters | Closest gap | Min. TTC | Defence fired / acted |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (gap, ttc) = r.closest();
        let times: Vec<String> = r.time_s.iter().map(|t| opt(*t, 1)).collect();
        let (fired, acted) = match r.defence {
            Some((f, a)) => (f.to_string(), a.to_string()),
            None => (String::new(), String::new()),
        };
        runs.push_str(&format!(
            "{},{},{},{:.1},{},{},{},{},{},{},{},{fired},{acted}\n",
            r.scenario,
            r.method,
            r.outcome.label(),
            r.sim_time_s,
            r.autonomous,
            r.arrived,
            times.join(";"),
            r.rule_violations,
            r.encounters.len(),
            opt(gap, 3),
            opt(ttc, 1),
        ));
        for e in &r.encounters {
            enc.push_str(&format!(
                "{},{},{},{},{:.3},{:.1},{}\n",
                r.scenario,
                r.method,
                e.autonomous,
                e.other,
                e.closest_gap_m,
                e.closest_at_s,
                opt(e.min_ttc_s, 1)
            ));
        }
        let arrived: Vec<f64> = r.time_s.iter().flatten().copied().collect();
        md.push_str(&format!(
            "| {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {} |\n",
            r.scenario,
            method_label(&r.method),
            r.outcome.label(),
            r.arrived,
            r.autonomous,
            if arrived.is_empty() {
                "—".into()
            } else {
                format!(
                    "{:.1} s",
                    arrived.iter().sum::<f64>() / arrived.len() as f64
                )
            },
            r.rule_violations,
            r.encounters.len(),
            gap.map(|g| format!("{g:.2} m")).unwrap_or("—".into()),
            ttc.map(|t| format!("{t:.1} s")).unwrap_or("—".into()),
            r.defence
                .map(|(f, a)| format!("{f} / {a}"))
                .unwrap_or("—".into()),
        ));
    }
    let who = if dense {
        "an autonomous vessel and any other vessel (two autonomous ones: each pair once)"
    } else {
        "an autonomous vessel and a recorded boat"
    };
    md.push_str(&format!(
        "\nEncounters: {who} whose hulls came within {ENCOUNTER_GAP_M} m. Closest gap: the smallest gap between their hulls over the episode; min. TTC: the smallest time until the hulls would touch if both held their velocity (searched over {TTC_HORIZON_S} s; — never). Per encounter in `encounters.csv`; definitions in gracht's docs/metrics.md.\n\n## Per method\n\n{}",
        summary_markdown(rows)
    ));
    write_atomic(&dir.join("runs.csv"), runs.as_bytes())?;
    write_atomic(&dir.join("encounters.csv"), enc.as_bytes())?;
    Ok(write_atomic(&dir.join("table.md"), md.as_bytes())?)
}
