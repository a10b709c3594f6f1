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

/// The route planner of `map` for hulls of `beam_m`, built once per map and beam and shared by
/// every experiment of a dataset or suite (building its lanes takes ≈ 0.35 s on the largest map,
/// `cargo bench -p gracht-world --bench world -- routes`; an experiment of the dataset ≈ 2.4 s).
/// The planner is a pure function of the map and the beam, so sharing it changes nothing.
fn route_planner(map: &Arc<Map>, beam_m: f64) -> Arc<RoutePlanner> {
    type Cache = Vec<(Arc<Map>, u64, Arc<RoutePlanner>)>;
    static CACHE: std::sync::Mutex<Cache> = std::sync::Mutex::new(Vec::new());
    let find = |c: &Cache| {
        c.iter()
            .find(|(m, b, _)| Arc::ptr_eq(m, map) && *b == beam_m.to_bits())
            .map(|(_, _, rp)| rp.clone())
    };
    if let Some(rp) = CACHE.lock().ok().as_deref().and_then(find) {
        return rp;
    }
    let rp = Arc::new(RoutePlanner::new(map, RouteConfig::for_beam(beam_m)));
    if let Ok(mut c) = CACHE.lock() {
        // The maps of a few suites or datasets at most; the entries keep their maps alive, so a
        // pointer is never reused for another map while it is a key.
        if c.len() >= 16 {
            c.remove(0);
        }
        c.push((map.clone(), beam_m.to_bits(), rp.clone()));
    }
    rp
}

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
        let rp = route_planner(map, params.beam_m);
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

/// The lock file of a folder that suites and datasets write (`.lock` inside it).
pub(crate) const LOCK_FILE: &str = ".lock";

/// Takes `dir/NAME` (created with `dir`) as `kind`, or fails saying that another gracht process
/// is writing the folder.
pub(crate) fn lock_folder(
    dir: &Path,
    name: &str,
    kind: gracht_world::files::LockKind,
) -> Result<gracht_world::files::FileLock, ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    let path = dir.join(name);
    gracht_world::files::FileLock::try_acquire(&path, kind)?.ok_or_else(|| {
        ExperimentError::dataset(
            dir,
            format!(
                "another gracht process is writing this folder (it holds {}); wait for it to finish or use another folder",
                path.display()
            ),
        )
    })
}

/// The short exclusive lock under which a folder's configuration is written or compared and a
/// dataset finalised (`.claim.lock`), so that two processes starting at once cannot both write
/// their configuration.
pub(crate) fn claim_lock(dir: &Path) -> Result<gracht_world::files::FileLock, ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    Ok(gracht_world::files::FileLock::wait_exclusive(
        &dir.join(".claim.lock"),
    )?)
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
    let _claim = claim_lock(dir)?;
    for sub in subdirs {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).map_err(|e| ExperimentError::io(&d, e))?;
    }
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    let path = dir.join(config_name);
    if path.exists() {
        let old = gracht_world::files::read_text(&path)?;
        if !compatible(&old)? {
            return Err(ExperimentError::dataset(&path, refusal));
        }
    }
    Ok(write_atomic(&path, text.as_bytes())?)
}
