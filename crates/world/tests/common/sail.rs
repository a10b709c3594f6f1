//! Sails a scenario file beside its replayed track for a few steps, the traffic driven as in an
//! episode and the autonomous vessels without thrust: what the property test and the fuzz target
//! over scenario files share (included by `#[path]`).

use gracht_world::traffic::Driver;
use gracht_world::{Map, RoutePlanner, ScenarioFile, Thrust, VesselParams, VesselState};
use std::path::Path;

/// Writes `toml` as `dir/mixed.toml` and `csv` as `dir/traffic.csv`, builds the scenario on
/// `map` and sails `steps` steps of it; `false` when the files are refused.
pub fn sail(
    dir: &Path,
    (toml, csv): (&[u8], &[u8]),
    (map, params, rp): (&Map, &VesselParams, &RoutePlanner),
    steps: usize,
) -> bool {
    let file = dir.join("mixed.toml");
    if std::fs::write(&file, toml).is_err() || std::fs::write(dir.join("traffic.csv"), csv).is_err()
    {
        return false;
    }
    let Ok(sf) = ScenarioFile::read(&file) else {
        return false;
    };
    let origin = file.display().to_string();
    let mut read_track = |t: &str| gracht_world::log::read_csv(&dir.join(t));
    let Ok(scenario) = sf.scenario(&origin, map, rp, params, &mut read_track) else {
        return false;
    };
    let Ok(mut world) = gracht_world::World::new(
        std::sync::Arc::new(map.clone()),
        gracht_world::SimConfig::default(),
        scenario.sim_vessels(params),
        scenario.routes.clone(),
    ) else {
        return false;
    };
    let mut drivers: Vec<Option<Driver>> = scenario
        .vessels
        .iter()
        .zip(&scenario.routes)
        .map(|(v, r)| Driver::new(&v.behaviour, r, params))
        .collect();
    let thrusts = vec![Thrust::default(); world.vessels.len()];
    for _ in 0..steps {
        let placed: Vec<Option<VesselState>> = drivers
            .iter_mut()
            .enumerate()
            .map(|(i, d)| {
                let v = &world.vessels[i];
                d.as_mut()
                    .filter(|_| v.is_active())
                    .map(|d| d.next(&world.map, &v.state, world.time_s, world.config.dt_s, &[]))
            })
            .collect();
        if world.step_mixed(&thrusts, &placed).is_err() || world.is_over() {
            break;
        }
    }
    true
}
