//! Any bytes as a scenario file with a replayed track: the first byte picks whether the bytes
//! are the scenario TOML (beside the shipped mixed-canal track) or the track CSV (beside the
//! shipped scenario); a scenario that builds is simulated for 20 steps with its traffic driven.
#![no_main]
use gracht_world::traffic::Driver;
use gracht_world::{
    Map, RouteConfig, RoutePlanner, ScenarioFile, Thrust, VesselParams, VesselState,
};
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/mixed-canal");

fn fixture() -> &'static (Map, VesselParams, RoutePlanner, String, String) {
    static F: OnceLock<(Map, VesselParams, RoutePlanner, String, String)> = OnceLock::new();
    F.get_or_init(|| {
        let map = Map::load(&Path::new(DIR).join("canal.yaml")).expect("the shipped canal");
        let p = VesselParams::preset("roboat-full").expect("a shipped preset");
        let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
        let toml = std::fs::read_to_string(Path::new(DIR).join("mixed.toml"))
            .expect("the shipped scenario")
            .replace(
                "map = \"canal.yaml\"",
                &format!("map = \"{DIR}/canal.yaml\""),
            );
        let csv = std::fs::read_to_string(Path::new(DIR).join("traffic.csv")).expect("its track");
        (map, p, rp, toml, csv)
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let (map, params, rp, toml, csv) = fixture();
    let dir = std::env::temp_dir().join(format!("gracht-fuzz-scenario-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let file = dir.join("mixed.toml");
    let (t, c): (&[u8], &[u8]) = if which % 2 == 0 {
        (rest, csv.as_bytes())
    } else {
        (toml.as_bytes(), rest)
    };
    if std::fs::write(&file, t).is_err() || std::fs::write(dir.join("traffic.csv"), c).is_err() {
        return;
    }
    let Ok(sf) = ScenarioFile::read(&file) else {
        return;
    };
    let mut read_track = |p: &str| gracht_world::log::read_csv(&dir.join(p));
    let Ok(scenario) = sf.scenario("fuzz.toml", map, rp, params, &mut read_track) else {
        return;
    };
    let Ok(mut world) = gracht_world::World::new(
        std::sync::Arc::new(map.clone()),
        gracht_world::SimConfig::default(),
        scenario.sim_vessels(params),
        scenario.routes.clone(),
    ) else {
        return;
    };
    let mut drivers: Vec<Option<Driver>> = scenario
        .vessels
        .iter()
        .zip(&scenario.routes)
        .map(|(v, r)| Driver::new(&v.behaviour, r, params))
        .collect();
    let thrusts = vec![Thrust::default(); world.vessels.len()];
    for _ in 0..20 {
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
});
