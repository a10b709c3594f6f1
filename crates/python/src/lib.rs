//! `gracht._gracht`: gracht's planner, predictor and simulator for Python (PyO3). The Python
//! package `gracht` (`python/gracht`) wraps it: `Map`, `Autopilot`, `Predictor`, `run` and
//! `Simulation`, and the PettingZoo / Gymnasium environments built on `Simulation`.
//!
//! States cross as NumPy arrays of six numbers — `x, y, heading, vx, vy, yaw_rate` (m, rad,
//! m/s, rad/s; the map frame, heading counter-clockwise from east) — and thrusts as four —
//! port surge, starboard surge, bow sway, stern sway (N). Planning and forecasting release the
//! GIL. Every error is a `gracht.GrachtError` with the message the command line would print.

use gracht_autopilot::simulation::{ScenarioSource, Simulation, load_scenario, status_word};
use gracht_autopilot::{Autopilot, AutopilotConfig, Command, Neighbour, Observation};
use gracht_experiments::methods::{Method, PredictorOptions, predictor_by_name};
use gracht_experiments::{EpisodeSetup, RunInfo, record_run};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::TrajectoryRecord;
use gracht_world::predict::{AgentHistory, PredictionScene, Predictor};
use gracht_world::{
    AgentId, Map, RegionTag, Scenario, SimConfig, Vec2, VesselParams, VesselState, resolve_map,
    shipped_names,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Arc;

create_exception!(
    _gracht,
    GrachtError,
    PyException,
    "What gracht refused: a bad map, scenario, model, configuration or observation (the message names the file, key or value)."
);

fn err(e: impl std::fmt::Display) -> PyErr {
    GrachtError::new_err(e.to_string())
}

/// A state from six numbers.
fn state_of(v: &[f64], what: &str) -> PyResult<VesselState> {
    match v {
        [x, y, heading, vx, vy, yaw_rate] => Ok(VesselState {
            x: *x,
            y: *y,
            heading: *heading,
            vx: *vx,
            vy: *vy,
            yaw_rate: *yaw_rate,
        }),
        _ => Err(err(format!(
            "{what}: a state is six numbers (x, y, heading, vx, vy, yaw_rate), got {}",
            v.len()
        ))),
    }
}

fn row(q: &VesselState) -> [f64; 6] {
    [q.x, q.y, q.heading, q.vx, q.vy, q.yaw_rate]
}

/// `rows` states as an `(n, 6)` array.
fn states_array<'py>(py: Python<'py>, rows: &[VesselState]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flat_map(row).collect();
    PyArray1::from_vec(py, flat).reshape([rows.len(), 6])
}

fn points_array<'py>(py: Python<'py>, pts: &[Vec2]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y]).collect();
    PyArray1::from_vec(py, flat).reshape([pts.len(), 2])
}

/// Rows of an `(n, k)` array, checked to be `k` wide.
fn rows_of(a: &PyReadonlyArray2<'_, f64>, k: usize, what: &str) -> PyResult<Vec<Vec<f64>>> {
    let v = a.as_array();
    if v.ncols() != k {
        return Err(err(format!(
            "{what}: expected an (n, {k}) array, got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows().into_iter().map(|r| r.to_vec()).collect())
}

/// A map: a shipped one (`prinsengracht`, `PG`, …), a gracht TOML file or a ROS `map_server`
/// YAML file.
#[pyclass(module = "gracht._gracht", name = "Map", frozen)]
#[derive(Debug)]
struct PyMap {
    inner: Arc<Map>,
    source: String,
}

#[pymethods]
impl PyMap {
    #[new]
    fn new(source: &str) -> PyResult<Self> {
        let map = resolve_map(source, None).map_err(err)?;
        Ok(Self {
            inner: Arc::new(map),
            source: source.to_string(),
        })
    }

    /// The map's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// What it was loaded from.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// `(min_x, min_y, max_x, max_y)`, m.
    #[getter]
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let b = self.inner.bounds();
        (b.min.x, b.min.y, b.max.x, b.max.y)
    }

    /// The vessel preset the map is sailed with by default.
    #[getter]
    fn vessel(&self) -> String {
        self.inner.vessel.clone()
    }

    /// Signed distance from `(x, y)` to the nearest quay or obstacle, m: negative on land.
    fn clearance(&self, x: f64, y: f64) -> f64 {
        self.inner.clearance(Vec2::new(x, y))
    }

    /// The clearance on a `cells × cells` grid of `size_m` centred on `(x, y)` and turned to
    /// `heading` (row-major, the first row astern-port): what a vessel sees of the quays.
    #[pyo3(signature = (x, y, heading, cells = 16, size_m = 32.0))]
    fn clearance_patch<'py>(
        &self,
        py: Python<'py>,
        x: f64,
        y: f64,
        heading: f64,
        cells: usize,
        size_m: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if cells == 0 || cells > 512 || !(size_m.is_finite() && size_m > 0.0) {
            return Err(err(format!(
                "clearance_patch: cells must be 1–512 and size_m > 0, got {cells} and {size_m}"
            )));
        }
        let v = clearance_patch(&self.inner, Vec2::new(x, y), heading, cells, size_m);
        PyArray1::from_vec(py, v).reshape([cells, cells])
    }

    fn __repr__(&self) -> String {
        format!("Map({:?})", self.source)
    }
}

fn clearance_patch(map: &Map, c: Vec2, heading: f64, cells: usize, size_m: f64) -> Vec<f64> {
    let (cos, sin) = (heading.cos(), heading.sin());
    let step = size_m / cells as f64;
    let mut out = Vec::with_capacity(cells * cells);
    for i in 0..cells {
        for j in 0..cells {
            // Body frame: forward along the rows' index, to port along the columns'.
            let fwd = (i as f64 + 0.5) * step - 0.5 * size_m;
            let port = 0.5 * size_m - (j as f64 + 0.5) * step;
            let p = Vec2::new(c.x + cos * fwd - sin * port, c.y + sin * fwd + cos * port);
            out.push(map.clearance(p));
        }
    }
    out
}

/// A configuration as `gracht run --config FILE` reads it (`configs/default.toml`'s sections,
/// every key optional): from a TOML file, or from a dict of the same shape.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
struct Settings {
    vessel: String,
    sim: SimConfig,
    planner: PlannerConfig,
    cost: CostConfig,
}

impl Settings {
    fn of(config: Option<&Bound<'_, PyAny>>) -> PyResult<Settings> {
        let Some(c) = config else {
            return Ok(Settings::default());
        };
        let s: Settings = if c.is_instance_of::<PyDict>() {
            let json = c.py().import("json")?.call_method1("dumps", (c,))?;
            let text: String = json.extract()?;
            serde_json::from_str(&text).map_err(|e| err(format!("config: {e}")))?
        } else {
            let path: PathBuf = c.extract()?;
            let text = gracht_world::files::read_text(&path).map_err(err)?;
            toml::from_str(&text).map_err(|e| err(format!("{}: {e}", path.display())))?
        };
        let origin = "config";
        s.sim.validate(origin).map_err(err)?;
        s.planner
            .validate()
            .map_err(|e| err(format!("{origin}: {e}")))?;
        s.cost
            .validate()
            .map_err(|e| err(format!("{origin}: {e}")))?;
        Ok(s)
    }
}

/// The planner settings a Python caller may change (the rest are gracht's defaults).
fn planner_config(
    n_samples: Option<usize>,
    n_steps: Option<usize>,
    n_threads: Option<usize>,
    seed: Option<u64>,
) -> PlannerConfig {
    let d = PlannerConfig::default();
    PlannerConfig {
        n_samples: n_samples.unwrap_or(d.n_samples),
        n_steps: n_steps.unwrap_or(d.n_steps),
        n_threads: n_threads.unwrap_or(d.n_threads),
        seed: seed.unwrap_or(d.seed),
        ..d
    }
}

/// The learned predictor's options as the command line sets them: the model folder (or the
/// shipped model) and, when a method uses it, its weights' id (recorded in summaries and suites).
fn predictor_options(model: Option<PathBuf>, methods: &[&str]) -> PyResult<PredictorOptions> {
    let uses_lbm = methods.iter().any(|m| m.ends_with("-lbm"));
    let Some(dir) = model else {
        return Ok(PredictorOptions {
            lbm_model: None,
            lbm_weights: uses_lbm.then(gracht_predict::shipped::shipped_weights_id),
        });
    };
    let abs = std::fs::canonicalize(&dir).map_err(|e| {
        err(format!(
            "model {}: no such model folder ({e})",
            dir.display()
        ))
    })?;
    let id = gracht_predict::shipped::folder_weights_id(&abs)
        .map_err(|e| err(format!("model {}: {e}", dir.display())))?;
    Ok(PredictorOptions {
        lbm_model: Some(abs),
        lbm_weights: uses_lbm.then_some(id),
    })
}

/// The planner of one boat: observation in, command out (`gracht_autopilot::Autopilot`).
#[pyclass(module = "gracht._gracht", name = "Autopilot")]
#[derive(Debug)]
struct PyAutopilot {
    inner: Autopilot,
    command: Command,
}

#[pymethods]
impl PyAutopilot {
    #[new]
    #[pyo3(signature = (map, method = "ia-mppi-lbm", vessel = None, own_id = 0, n_samples = None, n_steps = None, n_threads = None, seed = None, model = None, config = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        map: &PyMap,
        method: &str,
        vessel: Option<&str>,
        own_id: AgentId,
        n_samples: Option<usize>,
        n_steps: Option<usize>,
        n_threads: Option<usize>,
        seed: Option<u64>,
        model: Option<PathBuf>,
        config: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let settings = Settings::of(config)?;
        let preset = vessel
            .map(str::to_string)
            .or((!settings.vessel.is_empty()).then(|| settings.vessel.clone()));
        let params = match preset {
            Some(v) => Some(VesselParams::preset(&v).map_err(err)?),
            None => None,
        };
        let p = settings.planner;
        let config = AutopilotConfig {
            planner: PlannerConfig {
                n_samples: n_samples.unwrap_or(p.n_samples),
                n_steps: n_steps.unwrap_or(p.n_steps),
                n_threads: n_threads.unwrap_or(p.n_threads),
                seed: seed.unwrap_or(p.seed),
                ..p
            },
            cost: settings.cost,
            goal_tolerance_m: settings.sim.goal_tolerance_m,
            predictors: predictor_options(model, &[method])?,
            own_id,
        };
        let inner = Autopilot::new((*map.inner).clone(), params, method, config).map_err(err)?;
        Ok(Self {
            inner,
            command: Command::empty(),
        })
    }

    /// The method's name.
    #[getter]
    fn method(&self) -> String {
        self.inner.method().to_string()
    }

    /// Plans a route over the map from `start` to `goal` (`(x, y)` each); returns its waypoints
    /// as an `(n, 2)` array.
    fn set_goal<'py>(
        &mut self,
        py: Python<'py>,
        start: (f64, f64),
        goal: (f64, f64),
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let route = self
            .inner
            .set_goal(Vec2::new(start.0, start.1), Vec2::new(goal.0, goal.1))
            .map_err(err)?;
        points_array(py, &route.points)
    }

    /// Follows the waypoints of an `(n, 2)` array in straight lines.
    fn set_route(&mut self, waypoints: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let pts = rows_of(&waypoints, 2, "waypoints")?
            .into_iter()
            .map(|r| Vec2::new(r[0], r[1]))
            .collect();
        self.inner.set_route(pts).map_err(err)?;
        Ok(())
    }

    /// One control step. `own`: the boat's state (six numbers); `neighbours`: the tracked
    /// vessels' states (an `(n, 6)` array) with their `ids`. Returns a dict: `thrust` (4),
    /// `planned` (`(T + 1, 6)`), `local_goal`, `overtaking` (the id of the boat it is
    /// overtaking, or `None`), `neighbours` (each `id`, `estimated_goal`, `planned`,
    /// `cooperation`), `defence`, `arrived`, `step_ms` and `failure`.
    #[pyo3(signature = (time_s, own, neighbours = None, ids = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        time_s: f64,
        own: PyReadonlyArray1<'_, f64>,
        neighbours: Option<PyReadonlyArray2<'_, f64>>,
        ids: Option<Vec<AgentId>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let own = state_of(own.as_slice().map_err(err)?, "own")?;
        let rows = match &neighbours {
            Some(n) => rows_of(n, 6, "neighbours")?,
            None => Vec::new(),
        };
        let ids = ids.unwrap_or_default();
        if ids.len() != rows.len() {
            return Err(err(format!(
                "neighbours: {} states but {} ids",
                rows.len(),
                ids.len()
            )));
        }
        let mut seen = Vec::with_capacity(rows.len());
        for (i, (r, id)) in rows.iter().zip(&ids).enumerate() {
            seen.push(Neighbour::seen(
                *id,
                state_of(r, &format!("neighbours[{i}]"))?,
            ));
        }
        let obs = Observation {
            time_s,
            own,
            neighbours: seen,
        };
        let (inner, command) = (&mut self.inner, &mut self.command);
        py.detach(|| inner.step_into(&obs, command)).map_err(err)?;
        command_dict(py, &self.command)
    }
}

fn command_dict<'py>(py: Python<'py>, c: &Command) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("thrust", PyArray1::from_slice(py, &c.thrust))?;
    d.set_item("planned", states_array(py, &c.planned)?)?;
    let rows: Vec<Vec<f64>> = c.planned_thrust.iter().map(|u| u.to_vec()).collect();
    d.set_item(
        "planned_thrust",
        PyArray2::from_vec2(py, &rows).map_err(err)?,
    )?;
    d.set_item("local_goal", (c.local_goal.x, c.local_goal.y))?;
    d.set_item("overtaking", c.overtaking)?;
    let neighbours = PyList::empty(py);
    for n in &c.neighbours {
        let e = PyDict::new(py);
        e.set_item("id", n.id)?;
        e.set_item("estimated_goal", (n.estimated_goal.x, n.estimated_goal.y))?;
        e.set_item("planned", states_array(py, &n.planned)?)?;
        e.set_item("cooperation", n.cooperation)?;
        neighbours.append(e)?;
    }
    d.set_item("neighbours", neighbours)?;
    match &c.defence {
        Some(r) => {
            let e = PyDict::new(py);
            e.set_item("other", r.threat.other)?;
            e.set_item("gap_m", r.threat.gap_m)?;
            e.set_item("in_s", r.threat.in_s)?;
            e.set_item("acted", r.acted)?;
            e.set_item("manoeuvre", r.manoeuvre)?;
            d.set_item("defence", e)?;
        }
        None => d.set_item("defence", py.None())?,
    }
    d.set_item("arrived", c.arrived)?;
    d.set_item("step_ms", c.step_ms)?;
    d.set_item("failure", c.failure.clone())?;
    Ok(d)
}

/// A trajectory predictor: `cvm` (constant velocity) or `lbm` (the learned model, the shipped
/// one or a model folder).
#[pyclass(module = "gracht._gracht", name = "Predictor", frozen)]
#[derive(Debug)]
struct PyPredictor {
    inner: Arc<dyn Predictor>,
}

#[pymethods]
impl PyPredictor {
    #[new]
    #[pyo3(signature = (kind = "lbm", model = None))]
    fn new(kind: &str, model: Option<PathBuf>) -> PyResult<Self> {
        let method = format!("mppi-{kind}");
        let inner = predictor_by_name(kind, &predictor_options(model, &[&method])?).map_err(err)?;
        Ok(Self { inner })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Forecasts on `map` from `histories` — one `(n_i, 7)` array per vessel of the scene, rows
    /// `t, x, y, heading, vx, vy, yaw_rate`, oldest first — of the vessels `agents` (indices
    /// into `histories`; default all) over `horizon_s`, in one batch: a list of `(H, 2)`
    /// arrays of positions `dt, 2·dt, …` after each one's last state, and the step `dt`.
    #[pyo3(signature = (map, histories, agents = None, horizon_s = 10.0))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        map: &PyMap,
        histories: Vec<PyReadonlyArray2<'_, f64>>,
        agents: Option<Vec<usize>>,
        horizon_s: f64,
    ) -> PyResult<(Bound<'py, PyList>, f64)> {
        let mut hs = Vec::with_capacity(histories.len());
        for (i, h) in histories.iter().enumerate() {
            let rows = rows_of(h, 7, &format!("histories[{i}]"))?;
            let mut states = Vec::with_capacity(rows.len());
            for r in rows {
                states.push((r[0], state_of(&r[1..], &format!("histories[{i}]"))?));
            }
            hs.push(AgentHistory {
                id: i as AgentId,
                states,
            });
        }
        let agents = agents.unwrap_or_else(|| (0..hs.len()).collect());
        if let Some(a) = agents.iter().find(|a| **a >= hs.len()) {
            return Err(err(format!("agents: index {a} but {} histories", hs.len())));
        }
        let predictor = self.inner.clone();
        let m = map.inner.clone();
        let made = py.detach(move || {
            let scene = PredictionScene {
                map: &m,
                agents: &hs,
            };
            predictor.predict_scene(&scene, &agents, horizon_s)
        });
        let out = PyList::empty(py);
        let mut dt = 0.0;
        for f in made {
            let f = f.map_err(err)?;
            dt = f.dt_s;
            out.append(points_array(py, &f.positions)?)?;
        }
        Ok((out, dt))
    }
}

/// The scenario of `gracht run`: from a scenario file, or `vessels` sampled in the map's
/// `regions` with `seed`.
fn scenario_for(
    map: &Map,
    params: &VesselParams,
    scenario: Option<&Path>,
    vessels: usize,
    regions: &str,
    seed: u64,
) -> PyResult<Scenario> {
    let source = match scenario {
        Some(p) => ScenarioSource::File(p),
        None => ScenarioSource::Sampled {
            vessels,
            regions,
            seed,
        },
    };
    load_scenario(map, params, source).map_err(err)
}

fn trajectory_array<'py>(
    py: Python<'py>,
    records: &[TrajectoryRecord],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = records
        .iter()
        .flat_map(|r| {
            [
                r.timestamp,
                r.vessel_id as f64,
                r.x,
                r.y,
                r.heading,
                r.vx,
                r.vy,
                r.yaw_rate,
            ]
        })
        .collect();
    PyArray1::from_vec(py, flat).reshape([records.len(), 8])
}

/// One episode as `gracht run` sails it (the same scenario, seeds and planner): its
/// `summary.json` as a JSON string, and its trajectory as an `(n, 8)` array of rows
/// `t, id, x, y, heading, vx, vy, yaw_rate` (`trajectory.csv`'s numbers).
#[pyfunction]
#[pyo3(signature = (map, method = "centralized", vessels = 4, regions = "high", seed = 1, scenario = None, n_samples = None, n_steps = None, model = None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    map: &str,
    method: &str,
    vessels: usize,
    regions: &str,
    seed: u64,
    scenario: Option<PathBuf>,
    n_samples: Option<usize>,
    n_steps: Option<usize>,
    model: Option<PathBuf>,
) -> PyResult<(String, Bound<'py, PyArray2<f64>>)> {
    let m = Arc::new(resolve_map(map, None).map_err(err)?);
    let params = VesselParams::preset(&m.vessel).map_err(err)?;
    let s = scenario_for(&m, &params, scenario.as_deref(), vessels, regions, seed)?;
    let method = Method::parse_with(method, &predictor_options(model, &[method])?).map_err(err)?;
    // The threads of `gracht run`: all cores (results do not depend on it).
    let planner = planner_config(n_samples, n_steps, None, Some(seed));
    let (sim, cost) = (SimConfig::default(), CostConfig::default());
    let tag: RegionTag = regions.parse().map_err(err)?;
    let info = RunInfo {
        map_source: map.to_string(),
        regions: tag,
        seed,
        vessel: m.vessel.clone(),
    };
    let recorded = py.detach(|| {
        let setup = EpisodeSetup {
            map: m.clone(),
            params: &params,
            sim: &sim,
            planner: &planner,
            cost: &cost,
            scenario: &s,
        };
        record_run(&setup, &method, &info, |_, _, _| {})
    });
    let recorded = recorded.map_err(err)?;
    let json = recorded.summary.to_json().map_err(err)?;
    Ok((json, trajectory_array(py, &recorded.records)?))
}

/// An experiment suite as `gracht suite NAME --out OUT` runs it (`high`, `low`, `decoupled` or
/// `mixed`; resumable in `out`, the same folder layout), on `threads` cores (0: all). Returns the
/// folder; its `runs.csv` holds the rows.
#[pyfunction]
#[pyo3(signature = (name, out, methods = None, experiments = None, maps = None, seed = 1, n_samples = None, n_steps = None, threads = 0, model = None))]
#[allow(clippy::too_many_arguments)]
fn suite(
    py: Python<'_>,
    name: &str,
    out: PathBuf,
    methods: Option<Vec<String>>,
    experiments: Option<usize>,
    maps: Option<Vec<String>>,
    seed: u64,
    n_samples: Option<usize>,
    n_steps: Option<usize>,
    threads: usize,
    model: Option<PathBuf>,
) -> PyResult<PathBuf> {
    use gracht_experiments::suite::{SuiteConfig, run_suite};
    let mut cfg = SuiteConfig::preset(name).map_err(err)?;
    cfg.seed = seed;
    if let Some(m) = methods {
        cfg.methods = m;
    }
    if let Some(n) = experiments {
        cfg.experiments = n;
    }
    if let Some(maps) = maps {
        cfg.maps.clear();
        for m in maps {
            let shipped = gracht_world::shipped::find_shipped(&m).ok_or_else(|| {
                err(format!(
                    "maps: `{m}` is not a shipped map (a suite of your own maps: `gracht suite --maps`)"
                ))
            })?;
            cfg.maps.push(shipped.name.to_string());
        }
    }
    if let Some(k) = n_samples {
        cfg.planner.n_samples = k;
    }
    if let Some(t) = n_steps {
        cfg.planner.n_steps = t;
    }
    let names: Vec<&str> = cfg.methods.iter().map(String::as_str).collect();
    cfg.predictors = predictor_options(model, &names)?;
    cfg.validate().map_err(err)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(err)?;
    let dir = out.clone();
    py.detach(move || pool.install(|| run_suite(&dir, &cfg, &|_| {})))
        .map_err(err)?;
    Ok(out)
}

/// The canal simulator, stepped from Python: the vessels of a scenario (sampled as `gracht run`
/// does, or from a scenario file), the autonomous ones taking thrusts, the others driven by
/// their behaviour (replayed tracks, skippers, stubborn vessels).
#[pyclass(module = "gracht._gracht", name = "Simulation")]
#[derive(Debug)]
struct PySimulation {
    sim: Simulation,
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (map, vessels = 4, regions = "high", seed = 1, scenario = None))]
    fn new(
        map: &PyMap,
        vessels: usize,
        regions: &str,
        seed: u64,
        scenario: Option<PathBuf>,
    ) -> PyResult<Self> {
        let m = map.inner.clone();
        let params = VesselParams::preset(&m.vessel).map_err(err)?;
        let s = scenario_for(&m, &params, scenario.as_deref(), vessels, regions, seed)?;
        let sim = Simulation::new(m, &s).map_err(err)?;
        Ok(Self { sim })
    }

    /// Every vessel's id, in order.
    #[getter]
    fn ids(&self) -> Vec<AgentId> {
        self.sim.ids()
    }

    /// Whether each vessel is autonomous (takes thrusts) or traffic.
    #[getter]
    fn autonomous(&self) -> Vec<bool> {
        self.sim
            .world()
            .vessels
            .iter()
            .map(|v| v.kind.is_autonomous())
            .collect()
    }

    #[getter]
    fn time_s(&self) -> f64 {
        self.sim.world().time_s
    }

    #[getter]
    fn dt_s(&self) -> f64 {
        self.sim.world().config.dt_s
    }

    /// The episode's timeout, s.
    #[getter]
    fn timeout_s(&self) -> f64 {
        self.sim.world().timeout_s
    }

    /// The largest thrust of a thruster, N.
    #[getter]
    fn max_thrust_n(&self) -> f64 {
        self.sim.params().max_thrust_n
    }

    /// `(length, beam)` of the hulls, m.
    #[getter]
    fn hull_m(&self) -> (f64, f64) {
        (self.sim.params().length_m, self.sim.params().beam_m)
    }

    /// Every vessel's state, an `(n, 6)` array.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        states_array(py, &self.sim.states())
    }

    /// Every vessel's goal (its route's end), an `(n, 2)` array.
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g: Vec<Vec2> = self
            .sim
            .world()
            .followers
            .iter()
            .map(|f| f.route.goal())
            .collect();
        points_array(py, &g)
    }

    /// Every vessel's route, a list of `(n_i, 2)` arrays.
    fn routes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for f in &self.sim.world().followers {
            out.append(points_array(py, &f.route.points)?)?;
        }
        Ok(out)
    }

    /// Each vessel's status: `sailing`, `arrived` or `collided`.
    fn statuses(&self) -> Vec<&'static str> {
        self.sim
            .world()
            .vessels
            .iter()
            .map(|v| status_word(&v.status))
            .collect()
    }

    /// Rule violations so far, per vessel (as the give-way vessel of a head-on or crossing
    /// encounter it did not keep to the rules in).
    fn rule_violations(&self) -> Vec<usize> {
        self.sim.rule_violations()
    }

    /// Per vessel, the closest hull gap to any other vessel so far, m.
    fn closest_approach(&self) -> Vec<f64> {
        self.sim.closest_approach().to_vec()
    }

    /// The outcome once the episode is over: `None`, or a dict (`outcome`: success, collision
    /// or deadlock; `time_s`; the vessels involved).
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = self.sim.world().outcome() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("outcome", o.label())?;
        d.set_item("time_s", o.time_s())?;
        d.set_item("text", o.to_string())?;
        Ok(Some(d))
    }

    /// One step: `thrusts` is an `(n, 4)` array with a row per vessel (the rows of traffic and
    /// of vessels no longer sailing are ignored). Returns whether the episode is over.
    fn step(&mut self, py: Python<'_>, thrusts: PyReadonlyArray2<'_, f64>) -> PyResult<bool> {
        let rows = rows_of(&thrusts, 4, "thrusts")?;
        let n = self.sim.world().vessels.len();
        if rows.len() != n {
            return Err(err(format!("thrusts: {} rows for {n} vessels", rows.len())));
        }
        let mut inputs = Vec::with_capacity(rows.len());
        for (i, r) in rows.iter().enumerate() {
            if r.iter().any(|v| !v.is_finite()) {
                return Err(err(format!("thrusts[{i}] is not finite: {r:?}")));
            }
            inputs.push([r[0], r[1], r[2], r[3]]);
        }
        let over = py.detach(|| self.sim.step(&inputs)).map_err(err)?;
        Ok(over)
    }
}

/// The state of a vessel (preset `vessel`, default `roboat-full`) after `dt_s` of `thrust` from
/// `state`, by the simulator's model: a boat's own loop for an autopilot without the simulator.
#[pyfunction]
#[pyo3(signature = (state, thrust, dt_s = 0.1, vessel = "roboat-full"))]
fn vessel_step<'py>(
    py: Python<'py>,
    state: PyReadonlyArray1<'_, f64>,
    thrust: PyReadonlyArray1<'_, f64>,
    dt_s: f64,
    vessel: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let q = state_of(state.as_slice().map_err(err)?, "state")?;
    let u: [f64; 4] = thrust
        .as_slice()
        .map_err(err)?
        .try_into()
        .map_err(|_| err("thrust: four numbers (port, starboard, bow, stern), N"))?;
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(err(format!("dt_s must be > 0, got {dt_s}")));
    }
    let p = VesselParams::preset(vessel).map_err(err)?;
    let next = gracht_world::vessel::step(&p, &q, &u, dt_s);
    Ok(PyArray1::from_slice(py, &row(&next)))
}

/// The shipped maps' names.
#[pyfunction]
fn shipped_maps() -> Vec<&'static str> {
    shipped_names()
}

#[pymodule]
fn _gracht(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("GrachtError", m.py().get_type::<GrachtError>())?;
    m.add_class::<PyMap>()?;
    m.add_class::<PyAutopilot>()?;
    m.add_class::<PyPredictor>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(suite, m)?)?;
    m.add_function(wrap_pyfunction!(shipped_maps, m)?)?;
    m.add_function(wrap_pyfunction!(vessel_step, m)?)?;
    Ok(())
}
