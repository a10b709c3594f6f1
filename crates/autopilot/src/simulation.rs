//! The canal simulator for a loop of your own: the vessels of a scenario (sampled as
//! `gracht run` samples them, or read from a scenario file), the autonomous ones taking the
//! thrusts you give them, the others driven by their behaviour (replayed tracks, skippers,
//! stubborn vessels). The Python `Simulation` and `gracht ros2 sim` are this type.

use gracht_experiments::episode::place_driven;
use gracht_experiments::metrics::RuleMonitor;
use gracht_experiments::traffic::track_reader;
use gracht_world::traffic::Driver;
use gracht_world::{
    AgentId, Map, RegionTag, RouteConfig, RoutePlanner, Scenario, ScenarioFile, ScenarioRequest,
    SimConfig, VesselParams, VesselState, VesselStatus, World, WorldError, sample_scenario,
};
use std::path::Path;
use std::sync::Arc;

/// Where a simulation's vessels come from.
#[derive(Clone, Copy, Debug)]
pub enum ScenarioSource<'a> {
    /// A scenario file (its tracks read relative to its folder).
    File(&'a Path),
    /// `vessels` sampled in the map's `regions` (`high`, `low`, `all`) with `seed`.
    Sampled {
        vessels: usize,
        regions: &'a str,
        seed: u64,
    },
}

/// The scenario of `gracht run` on `map` for hulls `params`.
pub fn load_scenario(
    map: &Map,
    params: &VesselParams,
    source: ScenarioSource<'_>,
) -> Result<Scenario, WorldError> {
    let rp = RoutePlanner::new(map, RouteConfig::for_beam(params.beam_m));
    match source {
        ScenarioSource::File(p) => {
            let file = ScenarioFile::read(p)?;
            let base = p.parent().unwrap_or(Path::new(""));
            let mut read = track_reader(base);
            file.scenario(&p.display().to_string(), map, &rp, params, &mut read)
        }
        ScenarioSource::Sampled {
            vessels,
            regions,
            seed,
        } => {
            let tag: RegionTag = regions.parse().map_err(|message| WorldError::Config {
                origin: "the scenario".into(),
                key: "regions".into(),
                message,
            })?;
            let req = ScenarioRequest::new(vessels, tag, seed, params);
            sample_scenario(map, &rp, params, &req)
        }
    }
}

/// A vessel's status as a word: `sailing`, `arrived` or `collided`.
pub fn status_word(s: &VesselStatus) -> &'static str {
    match s {
        VesselStatus::Active => "sailing",
        VesselStatus::Done { .. } => "arrived",
        VesselStatus::Collided => "collided",
    }
}

/// The simulator with its traffic, rule monitor and closest approaches.
#[derive(Debug)]
pub struct Simulation {
    world: World,
    drivers: Vec<Option<Driver>>,
    params: VesselParams,
    rules: RuleMonitor,
    /// Per vessel, the closest hull gap to any other so far, m.
    closest: Vec<f64>,
}

impl Simulation {
    /// The scenario on `map` with the map's vessel preset and the default simulator settings.
    pub fn new(map: impl Into<Arc<Map>>, scenario: &Scenario) -> Result<Self, WorldError> {
        Self::with_config(map, scenario, SimConfig::default())
    }

    /// [`Simulation::new`] with simulator settings of your own (step, timeout, tolerance).
    pub fn with_config(
        map: impl Into<Arc<Map>>,
        scenario: &Scenario,
        sim: SimConfig,
    ) -> Result<Self, WorldError> {
        let map = map.into();
        let params = VesselParams::preset(&map.vessel)?;
        let world = World::new(
            map,
            sim,
            scenario.sim_vessels(&params),
            scenario.routes.clone(),
        )?;
        let drivers = scenario
            .vessels
            .iter()
            .zip(&scenario.routes)
            .map(|(v, r)| Driver::new(&v.behaviour, r, &params))
            .collect();
        let n = world.vessels.len();
        let mut sim = Self {
            world,
            drivers,
            params,
            rules: RuleMonitor::default(),
            closest: vec![f64::INFINITY; n],
        };
        sim.observe();
        Ok(sim)
    }

    /// The world: its vessels (states, kinds, statuses), time, settings and routes.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The hull and thrusters of the scenario's vessels.
    pub fn params(&self) -> &VesselParams {
        &self.params
    }

    /// Each vessel's state, in order.
    pub fn states(&self) -> Vec<VesselState> {
        self.world.vessels.iter().map(|v| v.state).collect()
    }

    /// Rule violations so far, per vessel (as the give-way vessel of a head-on or crossing
    /// encounter it did not keep to the rules in).
    pub fn rule_violations(&self) -> Vec<usize> {
        self.world
            .vessels
            .iter()
            .map(|v| {
                self.rules
                    .head_on_violations
                    .iter()
                    .chain(&self.rules.crossing_violations)
                    .filter(|(a, _)| *a == v.id)
                    .count()
            })
            .collect()
    }

    /// Per vessel, the closest hull gap to any other vessel so far, m.
    pub fn closest_approach(&self) -> &[f64] {
        &self.closest
    }

    /// One step of `dt_s`: `inputs` has a thrust per vessel (those of traffic and of vessels no
    /// longer sailing are ignored). Returns whether the episode is over.
    pub fn step(&mut self, inputs: &[[f64; 4]]) -> Result<bool, WorldError> {
        let mut placed = Vec::with_capacity(self.world.vessels.len());
        place_driven(&self.world, &mut self.drivers, &mut placed);
        let over = self.world.step_mixed(inputs, &placed)?.is_some();
        self.observe();
        if over {
            self.rules.finish();
        }
        Ok(over)
    }

    /// The ids of the vessels, in order.
    pub fn ids(&self) -> Vec<AgentId> {
        self.world.vessels.iter().map(|v| v.id).collect()
    }

    /// Feeds the rules and the closest approaches with the vessels in the scene now.
    fn observe(&mut self) {
        let sailing: Vec<(AgentId, VesselState)> = self
            .world
            .vessels
            .iter()
            .filter(|v| v.is_active())
            .map(|v| (v.id, v.state))
            .collect();
        self.rules.observe(&sailing);
        let vs = &self.world.vessels;
        for (i, a) in vs.iter().enumerate() {
            if !a.is_active() {
                continue;
            }
            for b in vs.iter().filter(|b| b.id != a.id && b.is_active()) {
                let gap = a.hull().gap(&b.hull());
                if gap < self.closest[i] {
                    self.closest[i] = gap;
                }
            }
        }
    }
}
