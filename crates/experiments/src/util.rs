//! Pieces shared by the dataset and the suites: a seeded experiment ready to sail, and claiming
//! an output folder (or checking that a resumed one was started with the same configuration).

use crate::episode::EpisodeSetup;
use crate::error::ExperimentError;
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::files::write_atomic;
use gracht_world::{
    Map, RegionTag, RouteConfig, RoutePlanner, Scenario, ScenarioRequest, SimConfig, VesselParams,
    sample_scenario,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// A seeded experiment: its map (from those loaded), vessel parameters, sampled scenario and the
/// planner configuration seeded with the experiment's seed.
#[derive(Clone, Debug)]
pub(crate) struct SeededExperiment {
    pub map: Arc<Map>,
    pub params: VesselParams,
    pub scenario: Scenario,
    pub planner: PlannerConfig,
}

impl SeededExperiment {
    pub fn new(
        maps: &BTreeMap<String, Arc<Map>>,
        map_name: &str,
        vessel: &str,
        n_vessels: usize,
        tag: RegionTag,
        seed: u64,
        planner: &PlannerConfig,
    ) -> Result<Self, ExperimentError> {
        let map = maps
            .get(map_name)
            .ok_or_else(|| ExperimentError::Invalid(format!("map {map_name} not loaded")))?;
        let params = VesselParams::preset(vessel)?;
        let rp = RoutePlanner::new(map, RouteConfig::for_beam(params.beam_m));
        let scenario = sample_scenario(
            map,
            &rp,
            &params,
            &ScenarioRequest::new(n_vessels, tag, seed, &params),
        )?;
        Ok(Self {
            map: map.clone(),
            params,
            scenario,
            planner: PlannerConfig {
                seed,
                ..planner.clone()
            },
        })
    }

    /// The episode set-up with the simulator and cost configuration.
    pub fn setup<'a>(&'a self, sim: &'a SimConfig, cost: &'a CostConfig) -> EpisodeSetup<'a> {
        EpisodeSetup {
            map: self.map.clone(),
            params: &self.params,
            sim,
            planner: &self.planner,
            cost,
            scenario: &self.scenario,
        }
    }
}

/// Creates `dir` with its `subdirs` and writes its configuration file `config_name` (`text`).
/// When the file exists the folder is being resumed: `compatible(old text)` must say it was
/// started with a configuration that defines the same episodes, or the call fails with
/// `refusal`, naming the file.
pub(crate) fn claim_folder(
    dir: &Path,
    subdirs: &[&str],
    config_name: &str,
    text: &str,
    compatible: impl FnOnce(&str) -> Result<bool, ExperimentError>,
    refusal: &str,
) -> Result<(), ExperimentError> {
    for sub in subdirs {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).map_err(|e| ExperimentError::io(&d, e))?;
    }
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    let path = dir.join(config_name);
    if path.exists() {
        let old = std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
        if !compatible(&old)? {
            return Err(ExperimentError::dataset(&path, refusal));
        }
    }
    Ok(write_atomic(&path, text.as_bytes())?)
}
