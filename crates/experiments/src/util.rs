//! Small pieces shared by the dataset and the suites: atomic writes, seed mixing, and the
//! scenario of a seeded experiment.

use crate::error::ExperimentError;
use gracht_world::{
    Map, RegionTag, RouteConfig, RoutePlanner, Scenario, ScenarioRequest, VesselParams,
    sample_scenario,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Writes through a temporary file and a rename, so a reader never sees half a file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| ExperimentError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ExperimentError::io(path, e))
}

/// SplitMix64's finaliser: a well-mixed seed from any integer.
pub(crate) fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a of a string (stable across platforms and versions, unlike `DefaultHasher`).
pub(crate) fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// The map (from those loaded), the vessel parameters and the sampled scenario of a seeded
/// experiment.
pub(crate) fn experiment_scenario(
    maps: &BTreeMap<String, Arc<Map>>,
    map_name: &str,
    vessel: &str,
    n_vessels: usize,
    tag: RegionTag,
    seed: u64,
) -> Result<(Arc<Map>, VesselParams, Scenario), ExperimentError> {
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
    Ok((map.clone(), params, scenario))
}
