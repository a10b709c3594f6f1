//! Experiment suites (paper §IV, SPEC §8): the same random experiments for every method, run in
//! parallel, one row per experiment and method, and the paper's tables.
//!
//! - `high`: HG, PG, BG × 20 experiments with `high` regions (paper Table I);
//! - `low`: HG, PG, BG, OC, AM × 40 with `low` regions (Table II);
//! - `decoupled`: 100 `low` experiments over the five maps, 20 per map (Table IV).
//!
//! Every experiment has four vessels. Experiment `index` of map `m` has the seed
//! `mix(suite seed, regions, m, index)`: the same for every method, whichever maps or methods a
//! call selects and however many cores run it (each episode plans on one thread), so results do
//! not depend on the machine's core count.
//!
//! Layout of a suite folder:
//! - `config.toml` — the resolved [`SuiteConfig`];
//! - `rows/<map>-<index>.<method>.json` — one finished episode ([`RunRow`]), written atomically:
//!   an interrupted suite resumes by skipping the rows that exist, and loses none;
//! - `trajectories/<map>-<index>.<method>.csv` — the episode's states at 10 Hz (the log format of
//!   `gracht run`), for pictures and re-scoring;
//! - `runs.csv` — every row of the selection (rewritten, atomically, after each episode);
//! - `table.md` — the paper-style table, written when the selection is complete.

use crate::episode::EpisodeSetup;
use crate::error::ExperimentError;
use crate::methods::{Method, method_label, run_method};
use crate::metrics::RuleMonitor;
use crate::util::{experiment_scenario, fnv, splitmix, write_atomic};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::{TrajectoryRecord, TrajectoryRecorder, write_csv as write_trajectory_csv};
use gracht_world::{AgentId, Map, RegionTag, SimConfig, VesselParams, VesselState, load_shipped};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Maps in the paper's order, with their codes.
pub const MAP_CODES: [(&str, &str); 5] = [
    ("herengracht", "HG"),
    ("prinsengracht", "PG"),
    ("bloemgracht", "BG"),
    ("open-crossing", "OC"),
    ("amstel", "AM"),
];

/// A map's short code (HG, PG, …), or its name.
pub fn map_code(name: &str) -> &str {
    MAP_CODES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, c)| *c)
        .unwrap_or(name)
}

/// How a suite is run; written to `config.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteConfig {
    /// high, low or decoupled.
    pub suite: String,
    pub seed: u64,
    /// Region tag the starts and goals are drawn in (`high` or `low`).
    pub regions: String,
    /// Maps, in the table's order.
    pub maps: Vec<String>,
    /// Experiments per map.
    pub experiments: usize,
    /// Method names (see [`crate::methods`]), in the table's order.
    pub methods: Vec<String>,
    pub n_vessels: usize,
    /// Vessel preset.
    pub vessel: String,
    pub sim: SimConfig,
    pub planner: PlannerConfig,
    pub cost: CostConfig,
}

impl SuiteConfig {
    /// A suite's defaults: the paper's maps, counts and regions, gracht's default planner
    /// (K = 4500, T = 100) on one thread per episode.
    pub fn preset(suite: &str) -> Result<SuiteConfig, ExperimentError> {
        let all: Vec<String> = MAP_CODES.iter().map(|(n, _)| n.to_string()).collect();
        let (regions, maps, experiments, methods): (&str, Vec<String>, usize, &[&str]) = match suite
        {
            "high" => (
                "high",
                all[..3].to_vec(),
                20,
                &["ia-mppi-cvm", "ia-mppi-comm"],
            ),
            "low" => ("low", all.clone(), 40, &["ia-mppi-cvm", "ia-mppi-comm"]),
            "decoupled" => ("low", all, 20, &["mppi-cvm", "ia-mppi-cvm", "ia-mppi-comm"]),
            other => {
                return Err(ExperimentError::Invalid(format!(
                    "unknown suite `{other}` (expected high, low or decoupled)"
                )));
            }
        };
        Ok(SuiteConfig {
            suite: suite.to_string(),
            seed: 1,
            regions: regions.into(),
            maps,
            experiments,
            methods: methods.iter().map(|m| m.to_string()).collect(),
            n_vessels: 4,
            vessel: "roboat-full".into(),
            sim: SimConfig::default(),
            planner: PlannerConfig {
                n_threads: 1,
                ..PlannerConfig::default()
            },
            cost: CostConfig::default(),
        })
    }

    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.sim.validate("suite config")?;
        self.planner.validate()?;
        self.cost.validate()?;
        self.region_tag()?;
        if self.n_vessels == 0 || self.n_vessels > 9 {
            return Err(ExperimentError::Invalid(format!(
                "n_vessels must be in 1..=9, got {}",
                self.n_vessels
            )));
        }
        if self.maps.is_empty() || self.methods.is_empty() || self.experiments == 0 {
            return Err(ExperimentError::Invalid(
                "a suite needs at least one map, one method and one experiment".into(),
            ));
        }
        for m in &self.methods {
            Method::parse(m)?;
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(ExperimentError::Invalid(format!(
                    "method `{m}` given twice"
                )));
            }
        }
        VesselParams::preset(&self.vessel)?;
        Ok(())
    }

    fn region_tag(&self) -> Result<RegionTag, ExperimentError> {
        self.regions
            .parse()
            .map_err(|e: String| ExperimentError::Invalid(format!("regions: {e}")))
    }

    /// What makes two folders' rows comparable: everything but the selection of maps, methods
    /// and experiment count.
    fn same_experiments(&self, other: &SuiteConfig) -> bool {
        let strip = |c: &SuiteConfig| SuiteConfig {
            maps: Vec::new(),
            methods: Vec::new(),
            experiments: 0,
            suite: String::new(),
            ..c.clone()
        };
        strip(self) == strip(other)
    }

    /// Every experiment of the selection, map by map.
    pub fn plan(&self) -> Vec<SuiteExperiment> {
        let mut out = Vec::new();
        for map in &self.maps {
            for index in 0..self.experiments {
                let seed = splitmix(
                    self.seed ^ splitmix(fnv(map) ^ splitmix(fnv(&self.regions) ^ index as u64)),
                );
                out.push(SuiteExperiment {
                    map: map.clone(),
                    index,
                    seed,
                });
            }
        }
        out
    }
}

/// One experiment (scenario) of a suite.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SuiteExperiment {
    pub map: String,
    pub index: usize,
    pub seed: u64,
}

impl SuiteExperiment {
    /// `prinsengracht-007`.
    pub fn key(&self) -> String {
        format!("{}-{:03}", self.map, self.index)
    }
}

/// One episode of one experiment with one method: a line of `runs.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRow {
    /// `<map>-<index>`.
    pub experiment: String,
    pub map: String,
    pub index: usize,
    pub seed: u64,
    pub method: String,
    /// success, collision or deadlock.
    pub outcome: String,
    pub sim_time_s: f64,
    pub n_vessels: usize,
    /// Rule violations per ordered pair (see [`crate::metrics`]).
    pub head_on_violations: usize,
    pub crossing_violations: usize,
    /// Rule violations per encounter (rows written before this count existed read 0).
    #[serde(default)]
    pub encounter_violations: usize,
    pub goal_de_m: Option<f64>,
    /// Per vessel: distance sailed, m.
    pub distance_m: Vec<f64>,
    /// Per vessel: time to the goal (or the episode's length), s.
    pub time_s: Vec<f64>,
    pub planner_failures: usize,
    /// Mean planner time per step (all of the step's planners), ms.
    pub planner_ms: f64,
    /// Wall time of the episode, s.
    pub wall_s: f64,
}

impl RunRow {
    pub fn rule_violations(&self) -> usize {
        self.head_on_violations + self.crossing_violations
    }
}

/// The header of `runs.csv`; per-vessel lists are `;`-separated.
pub const CSV_HEADER: &str = "experiment,map,index,seed,method,outcome,sim_time_s,n_vessels,rule_violations,head_on_violations,crossing_violations,encounter_violations,goal_de_m,distance_m,time_s,planner_failures,planner_ms,wall_s";

fn csv_line(r: &RunRow) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(";")
    };
    format!(
        "{},{},{},{},{},{},{:.1},{},{},{},{},{},{},{},{},{},{:.2},{:.1}",
        r.experiment,
        r.map,
        r.index,
        r.seed,
        r.method,
        r.outcome,
        r.sim_time_s,
        r.n_vessels,
        r.rule_violations(),
        r.head_on_violations,
        r.crossing_violations,
        r.encounter_violations,
        r.goal_de_m.map(|g| format!("{g:.3}")).unwrap_or_default(),
        list(&r.distance_m),
        list(&r.time_s),
        r.planner_failures,
        r.planner_ms,
        r.wall_s
    )
}

fn row_path(dir: &Path, e: &SuiteExperiment, method: &str) -> PathBuf {
    dir.join("rows").join(format!("{}.{method}.json", e.key()))
}

/// Where an episode's trajectory log (the CSV of `gracht run`) is kept.
pub fn trajectory_path(dir: &Path, e: &SuiteExperiment, method: &str) -> PathBuf {
    dir.join("trajectories")
        .join(format!("{}.{method}.csv", e.key()))
}

/// Reads a suite folder's `config.toml`.
pub fn read_config(dir: &Path) -> Result<SuiteConfig, ExperimentError> {
    let path = dir.join("config.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
    toml::from_str(&text).map_err(|e| ExperimentError::dataset(&path, e.to_string()))
}

/// Writes `config.toml`, or checks that the folder being resumed ran the same experiments.
fn claim_folder(dir: &Path, cfg: &SuiteConfig) -> Result<(), ExperimentError> {
    for sub in ["rows", "trajectories"] {
        std::fs::create_dir_all(dir.join(sub)).map_err(|e| ExperimentError::io(dir, e))?;
    }
    let path = dir.join("config.toml");
    if path.exists() {
        let old = read_config(dir)?;
        if !old.same_experiments(cfg) {
            return Err(ExperimentError::dataset(
                &path,
                "this folder holds a suite run with a different seed, regions, vessel, simulator, planner or cost configuration; resume it with the same settings or use a new folder",
            ));
        }
    }
    let text = toml::to_string_pretty(cfg)
        .map_err(|e| ExperimentError::Invalid(format!("cannot write the suite config: {e}")))?;
    write_atomic(&path, text.as_bytes())
}

/// The rows of the selection that exist in `dir`, in plan order (experiment, then method).
pub fn load_rows(dir: &Path, cfg: &SuiteConfig) -> Result<Vec<RunRow>, ExperimentError> {
    let mut rows = Vec::new();
    for e in cfg.plan() {
        for m in &cfg.methods {
            let p = row_path(dir, &e, m);
            if p.exists() {
                let text =
                    std::fs::read_to_string(&p).map_err(|err| ExperimentError::io(&p, err))?;
                let row: RunRow = serde_json::from_str(&text)
                    .map_err(|err| ExperimentError::dataset(&p, err.to_string()))?;
                rows.push(row);
            }
        }
    }
    Ok(rows)
}

fn write_csv(dir: &Path, rows: &[RunRow]) -> Result<(), ExperimentError> {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&csv_line(r));
        s.push('\n');
    }
    write_atomic(&dir.join("runs.csv"), s.as_bytes())
}

/// Runs experiment `e` with `method` and returns its row and its trajectory records.
pub fn run_one(
    cfg: &SuiteConfig,
    maps: &BTreeMap<String, Arc<Map>>,
    e: &SuiteExperiment,
    method: &Method,
) -> Result<(RunRow, Vec<TrajectoryRecord>), ExperimentError> {
    let (map, params, scenario) = experiment_scenario(
        maps,
        &e.map,
        &cfg.vessel,
        cfg.n_vessels,
        cfg.region_tag()?,
        e.seed,
    )?;
    let planner = PlannerConfig {
        seed: e.seed,
        ..cfg.planner.clone()
    };
    let setup = EpisodeSetup {
        map,
        params: &params,
        sim: &cfg.sim,
        planner: &planner,
        cost: &cfg.cost,
        scenario: &scenario,
    };
    let wall = Instant::now();
    let (result, metrics) = run_method(
        &setup,
        method,
        TrajectoryRecorder::new(0, 0.0, 0),
        |_, _| {},
    )?;
    let row = RunRow {
        experiment: e.key(),
        map: e.map.clone(),
        index: e.index,
        seed: e.seed,
        method: method.name().to_string(),
        outcome: result.outcome.label().to_string(),
        sim_time_s: result.world.time_s,
        n_vessels: scenario.vessels.len(),
        head_on_violations: metrics.head_on_pairs.len(),
        crossing_violations: metrics.crossing_pairs.len(),
        encounter_violations: metrics.encounter_violations(),
        goal_de_m: metrics.goal_de_m,
        distance_m: metrics.distance_m,
        time_s: metrics.time_s,
        planner_failures: result.failures,
        planner_ms: result.planner_ms.iter().sum::<f64>() / result.planner_ms.len().max(1) as f64,
        wall_s: wall.elapsed().as_secs_f64(),
    };
    Ok((row, result.records))
}

/// What a `run_suite` call did.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteReport {
    /// Episodes of the selection (experiments × methods).
    pub planned: usize,
    /// Already in the folder (resumed).
    pub skipped: usize,
    pub ran: usize,
    /// Every row of the selection, in plan order.
    pub rows: Vec<RunRow>,
}

/// Runs (or resumes) the suite into `dir` on the current rayon pool, one episode per worker;
/// `progress` is called after each finished episode with its row. Writes `runs.csv` as rows
/// arrive and `table.md` at the end.
pub fn run_suite(
    dir: &Path,
    cfg: &SuiteConfig,
    progress: &(dyn Fn(&RunRow) + Sync),
) -> Result<SuiteReport, ExperimentError> {
    cfg.validate()?;
    claim_folder(dir, cfg)?;
    let methods: Vec<Method> = cfg
        .methods
        .iter()
        .map(|m| Method::parse(m))
        .collect::<Result<_, _>>()?;
    let plan = cfg.plan();
    let jobs: Vec<(&SuiteExperiment, &Method)> = plan
        .iter()
        .flat_map(|e| methods.iter().map(move |m| (e, m)))
        .collect();
    let pending: Vec<(&SuiteExperiment, &Method)> = jobs
        .iter()
        .copied()
        .filter(|(e, m)| !row_path(dir, e, m.name()).exists())
        .collect();
    let maps: BTreeMap<String, Arc<Map>> = cfg
        .maps
        .iter()
        .map(|n| Ok((n.clone(), Arc::new(load_shipped(n, None)?))))
        .collect::<Result<_, ExperimentError>>()?;
    // Workers take the next pending episode in plan order, so finished rows stay paired.
    let next = AtomicUsize::new(0);
    let first_error: Mutex<Option<ExperimentError>> = Mutex::new(None);
    let csv_lock = Mutex::new(());
    let workers = rayon::current_num_threads().min(pending.len().max(1));
    (0..workers).into_par_iter().for_each(|_| {
        loop {
            if first_error.lock().map(|e| e.is_some()).unwrap_or(true) {
                return;
            }
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some((e, m)) = pending.get(i) else {
                return;
            };
            let done = run_one(cfg, &maps, e, m).and_then(|(row, records)| {
                // The trajectory first, the row last: a row marks a finished episode.
                let csv = trajectory_path(dir, e, m.name());
                let tmp = csv.with_extension("tmp");
                write_trajectory_csv(&tmp, &records)?;
                std::fs::rename(&tmp, &csv).map_err(|err| ExperimentError::io(&csv, err))?;
                let path = row_path(dir, e, m.name());
                let json = serde_json::to_string_pretty(&row).unwrap_or_default();
                write_atomic(&path, json.as_bytes())?;
                let _guard = csv_lock.lock();
                write_csv(dir, &load_rows(dir, cfg)?)?;
                progress(&row);
                Ok(())
            });
            if let Err(err) = done {
                if let Ok(mut slot) = first_error.lock() {
                    slot.get_or_insert(ExperimentError::Invalid(format!(
                        "experiment {} with {}: {err}",
                        e.key(),
                        m.name()
                    )));
                }
                return;
            }
        }
    });
    if let Some(err) = first_error.into_inner().ok().flatten() {
        return Err(err);
    }
    let rows = load_rows(dir, cfg)?;
    write_csv(dir, &rows)?;
    write_atomic(&dir.join("table.md"), table_markdown(cfg, &rows).as_bytes())?;
    Ok(SuiteReport {
        planned: jobs.len(),
        skipped: jobs.len() - pending.len(),
        ran: pending.len(),
        rows,
    })
}

/// Rule violations of a recorded episode, from its trajectory log: the records of every instant
/// after the start (what [`run_method`] observes), fed to a fresh [`RuleMonitor`].
pub fn rescore_rules(records: &[TrajectoryRecord]) -> RuleMonitor {
    let mut m = RuleMonitor::default();
    let t0 = records.first().map(|r| r.timestamp);
    let mut frame: Vec<(AgentId, VesselState)> = Vec::new();
    let mut t = None;
    for r in records {
        if Some(r.timestamp) == t0 {
            continue;
        }
        if t != Some(r.timestamp) && !frame.is_empty() {
            m.observe(&frame);
            frame.clear();
        }
        t = Some(r.timestamp);
        frame.push((r.vessel_id, r.state()));
    }
    if !frame.is_empty() {
        m.observe(&frame);
    }
    m.finish();
    m
}

/// Recounts the rule violations of every finished row of the selection from its trajectory log
/// (after a change to the definitions in [`crate::metrics`]), rewrites the rows, `runs.csv` and
/// `table.md`, and returns the rows.
pub fn rescore(dir: &Path, cfg: &SuiteConfig) -> Result<Vec<RunRow>, ExperimentError> {
    let plan = cfg.plan();
    for e in &plan {
        for m in &cfg.methods {
            let path = row_path(dir, e, m);
            if !path.exists() {
                continue;
            }
            let text =
                std::fs::read_to_string(&path).map_err(|err| ExperimentError::io(&path, err))?;
            let mut row: RunRow = serde_json::from_str(&text)
                .map_err(|err| ExperimentError::dataset(&path, err.to_string()))?;
            let log = trajectory_path(dir, e, m);
            let records = gracht_world::log::read_csv(&log)?;
            let rules = rescore_rules(&records);
            row.head_on_violations = rules.head_on_count();
            row.crossing_violations = rules.crossing_count();
            row.encounter_violations =
                rules.head_on_encounter_count() + rules.crossing_encounter_count();
            let json = serde_json::to_string_pretty(&row).unwrap_or_default();
            write_atomic(&path, json.as_bytes())?;
        }
    }
    let rows = load_rows(dir, cfg)?;
    write_csv(dir, &rows)?;
    write_atomic(&dir.join("table.md"), table_markdown(cfg, &rows).as_bytes())?;
    Ok(rows)
}

/// One method on one map, aggregated as in the paper's tables.
#[derive(Clone, Debug, PartialEq)]
pub struct Aggregate {
    pub map: String,
    pub method: String,
    pub success: usize,
    pub deadlock: usize,
    pub collision: usize,
    /// Experiments that succeeded with every method (the next fields are over these).
    pub common: usize,
    /// Summed per ordered pair, and per encounter.
    pub rule_violations: usize,
    pub encounter_violations: usize,
    pub goal_de_m: Option<f64>,
    /// Mean distance and time per vessel.
    pub mean_distance_m: Option<f64>,
    pub mean_time_s: Option<f64>,
}

/// Experiments of `map` that succeeded with every method of `cfg`.
pub fn common_successes(cfg: &SuiteConfig, rows: &[RunRow], map: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in cfg.plan().iter().filter(|e| e.map == map) {
        let key = e.key();
        let ok = cfg.methods.iter().all(|m| {
            rows.iter()
                .any(|r| r.experiment == key && &r.method == m && r.outcome == "success")
        });
        if ok {
            out.push(key);
        }
    }
    out
}

/// Per map and method: outcomes over all rows, the rest over the common successes.
pub fn aggregate(cfg: &SuiteConfig, rows: &[RunRow]) -> Vec<Aggregate> {
    let mut out = Vec::new();
    for map in &cfg.maps {
        let common = common_successes(cfg, rows, map);
        for m in &cfg.methods {
            let mine: Vec<&RunRow> = rows
                .iter()
                .filter(|r| &r.map == map && &r.method == m)
                .collect();
            let count = |o: &str| mine.iter().filter(|r| r.outcome == o).count();
            let ok: Vec<&&RunRow> = mine
                .iter()
                .filter(|r| common.contains(&r.experiment))
                .collect();
            let mean =
                |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
            out.push(Aggregate {
                map: map.clone(),
                method: m.clone(),
                success: count("success"),
                deadlock: count("deadlock"),
                collision: count("collision"),
                common: ok.len(),
                rule_violations: ok.iter().map(|r| r.rule_violations()).sum(),
                encounter_violations: ok.iter().map(|r| r.encounter_violations).sum(),
                goal_de_m: mean(ok.iter().filter_map(|r| r.goal_de_m).collect()),
                mean_distance_m: mean(ok.iter().flat_map(|r| r.distance_m.clone()).collect()),
                mean_time_s: mean(ok.iter().flat_map(|r| r.time_s.clone()).collect()),
            });
        }
    }
    out
}

/// The paper's table (Table I / II / IV layout) as markdown, with the counts it is over.
pub fn table_markdown(cfg: &SuiteConfig, rows: &[RunRow]) -> String {
    let aggs = aggregate(cfg, rows);
    let knows = |m: &str| Method::parse(m).map(|m| m.knows_goals()).unwrap_or(false);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Suite `{}`: {} experiments per map, {} vessels, `{}` regions, K = {}, T = {}, seed {}.\n",
        cfg.suite,
        cfg.experiments,
        cfg.n_vessels,
        cfg.regions,
        cfg.planner.n_samples,
        cfg.planner.n_steps,
        cfg.seed
    );
    s.push_str("| Map | Method | Succ. / Deadl. / Coll. | Rule Viol. | Viol. / encounter | Goal DE | Distance / vessel | Time / vessel | Common succ. |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for a in &aggs {
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} / {} | {} | {} | {} | {} | {} | {} |",
            map_code(&a.map),
            method_label(&a.method),
            a.success,
            a.deadlock,
            a.collision,
            a.rule_violations,
            a.encounter_violations,
            match a.goal_de_m {
                Some(g) if !knows(&a.method) => format!("{g:.2} m"),
                _ => "—".into(),
            },
            a.mean_distance_m
                .map(|d| format!("{d:.1} m"))
                .unwrap_or_else(|| "—".into()),
            a.mean_time_s
                .map(|t| format!("{t:.1} s"))
                .unwrap_or_else(|| "—".into()),
            a.common
        );
    }
    let missing = cfg.plan().len() * cfg.methods.len() - rows.len();
    s.push('\n');
    s.push_str("Succ. / Deadl. / Coll. count every experiment; Rule Viol. (summed per ordered pair, as SPEC §8 counts them) and Viol. / encounter (each encounter with a violation once), Goal DE, distance and time (means per vessel) are over the experiments that succeeded with every method (Common succ.). Goal DE is blank for methods that know the true goals.\n");
    if missing > 0 {
        let _ = writeln!(s, "\n**Incomplete: {missing} episodes have not run yet.**");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(e: &str, method: &str, outcome: &str, viol: usize, de: Option<f64>, d: f64) -> RunRow {
        RunRow {
            experiment: e.into(),
            map: "prinsengracht".into(),
            index: e[e.len() - 1..].parse().unwrap_or(0),
            seed: 0,
            method: method.into(),
            outcome: outcome.into(),
            sim_time_s: 50.0,
            n_vessels: 2,
            head_on_violations: viol,
            crossing_violations: 0,
            encounter_violations: viol,
            goal_de_m: de,
            distance_m: vec![d, d],
            time_s: vec![40.0, 50.0],
            planner_failures: 0,
            planner_ms: 1.0,
            wall_s: 1.0,
        }
    }

    #[test]
    fn aggregates_are_over_experiments_that_succeeded_with_every_method() {
        let mut cfg = SuiteConfig::preset("high").unwrap_or_else(|e| panic!("{e}"));
        cfg.maps = vec!["prinsengracht".into()];
        cfg.experiments = 3;
        cfg.methods = vec!["ia-mppi-cvm".into(), "ia-mppi-comm".into()];
        let rows = vec![
            row(
                "prinsengracht-000",
                "ia-mppi-cvm",
                "success",
                2,
                Some(4.0),
                60.0,
            ),
            row(
                "prinsengracht-000",
                "ia-mppi-comm",
                "success",
                1,
                Some(0.0),
                50.0,
            ),
            // Collided with CVM: left out of every method's aggregates.
            row(
                "prinsengracht-001",
                "ia-mppi-cvm",
                "collision",
                9,
                Some(20.0),
                10.0,
            ),
            row(
                "prinsengracht-001",
                "ia-mppi-comm",
                "success",
                7,
                Some(0.0),
                99.0,
            ),
            row(
                "prinsengracht-002",
                "ia-mppi-cvm",
                "success",
                0,
                Some(6.0),
                80.0,
            ),
            row(
                "prinsengracht-002",
                "ia-mppi-comm",
                "deadlock",
                5,
                Some(0.0),
                99.0,
            ),
        ];
        assert_eq!(
            common_successes(&cfg, &rows, "prinsengracht"),
            vec!["prinsengracht-000"]
        );
        let a = aggregate(&cfg, &rows);
        assert_eq!((a[0].success, a[0].deadlock, a[0].collision), (2, 0, 1));
        assert_eq!((a[1].success, a[1].deadlock, a[1].collision), (2, 1, 0));
        assert_eq!((a[0].common, a[0].rule_violations), (1, 2));
        assert_eq!(a[1].rule_violations, 1);
        assert_eq!(a[0].encounter_violations, 2);
        assert_eq!(a[0].goal_de_m, Some(4.0));
        assert_eq!(a[0].mean_distance_m, Some(60.0));
        assert_eq!(a[1].mean_time_s, Some(45.0));
        let t = table_markdown(&cfg, &rows);
        assert!(
            t.contains("| PG | IA-MPPI-CVM | 2 / 0 / 1 | 2 | 2 | 4.00 m | 60.0 m | 45.0 s | 1 |"),
            "{t}"
        );
        // Communication knows the goals: no Goal DE.
        assert!(
            t.contains("| PG | IA-MPPI-w/comm. | 2 / 1 / 0 | 1 | 1 | — |"),
            "{t}"
        );
        assert!(!t.contains("Incomplete"));
        assert!(table_markdown(&cfg, &rows[..5]).contains("Incomplete: 1 episodes"));
    }
}
