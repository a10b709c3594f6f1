//! Property tests over scenario files with replayed tracks: the shipped mixed-canal scenario
//! (autonomous, stubborn and replayed vessels on a map_server map) with its TOML or its track CSV
//! edited — bytes flipped, cut or spliced, numbers replaced by extreme ones — is a scenario or an
//! error naming the file, never a panic, and a scenario that loads simulates a few steps without
//! one. Longer runs: `PROPTEST_CASES=2000 cargo test --release --test scenario_files_never_panic`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_world::log::read_csv;
use gracht_world::traffic::Driver;
use gracht_world::{
    Map, RouteConfig, RoutePlanner, ScenarioFile, Thrust, VesselParams, VesselState,
};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/mixed-canal");

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(32),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// The canal, its vessel and route planner (built once).
fn fixture() -> &'static (Map, VesselParams, RoutePlanner) {
    static F: OnceLock<(Map, VesselParams, RoutePlanner)> = OnceLock::new();
    F.get_or_init(|| {
        let map = Map::load(&Path::new(DIR).join("canal.yaml")).unwrap();
        let p = VesselParams::preset("roboat-full").unwrap();
        let rp = RoutePlanner::new(&map, RouteConfig::for_beam(p.beam_m));
        (map, p, rp)
    })
}

#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Cut(usize, usize),
    Splice(usize, String),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 0usize..120).prop_map(|(i, n)| Edit::Cut(i, n)),
        (any::<usize>(), "\\PC{0,30}").prop_map(|(i, s)| Edit::Splice(i, s)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        let n = b.len().max(1);
        match e {
            Edit::Flip(i, x) => {
                if !b.is_empty() {
                    b[i % n] ^= x;
                }
            }
            Edit::Cut(i, len) => {
                let s = i % n;
                let t = (s + len).min(b.len());
                if s < t {
                    b.drain(s..t);
                }
            }
            Edit::Splice(i, s) => {
                let at = (i % n).min(b.len());
                b.splice(at..at, s.bytes());
            }
        }
    }
    b
}

fn extreme() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("-1.0".to_string()),
        Just("0.0".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
    ]
}

/// Loads the scenario `toml` beside the track `csv`; when it builds, simulates 20 steps of it.
fn sail(toml: &[u8], csv: &[u8]) -> bool {
    let (map, params, rp) = fixture();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mixed.toml");
    std::fs::write(&file, toml).unwrap();
    std::fs::write(dir.path().join("traffic.csv"), csv).unwrap();
    let Ok(sf) = ScenarioFile::read(&file) else {
        return false;
    };
    let origin = file.display().to_string();
    let mut read_track = |t: &str| read_csv(&dir.path().join(t));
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
    // The traffic steered as in an episode (the replayed vessels on their tracks), the
    // autonomous vessels without thrust.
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
    true
}

/// The fixture itself builds and sails (so that the edited cases test the whole path).
#[test]
fn the_unedited_scenario_sails() {
    assert!(sail(mixed().as_bytes(), traffic().as_bytes()));
}

fn mixed() -> String {
    // The shipped file names its map relative to itself: here, the canal by absolute path.
    std::fs::read_to_string(Path::new(DIR).join("mixed.toml"))
        .unwrap()
        .replace(
            "map = \"canal.yaml\"",
            &format!("map = \"{DIR}/canal.yaml\""),
        )
}

fn traffic() -> String {
    std::fs::read_to_string(Path::new(DIR).join("traffic.csv")).unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scenario_toml_with_edits(edits in proptest::collection::vec(edit(), 1..5)) {
        let _ = sail(&apply(&mixed(), &edits), traffic().as_bytes());
    }

    #[test]
    fn track_csv_with_edits(edits in proptest::collection::vec(edit(), 1..5)) {
        let _ = sail(mixed().as_bytes(), &apply(&traffic(), &edits));
    }

    #[test]
    fn extreme_numbers_in_the_scenario_and_its_track(
        a in extreme(), b in extreme(), c in extreme(), row in 1usize..40,
    ) {
        let toml = mixed()
            .replacen("start = [8.0, 6.0]", &format!("start = [{a}, 6.0]"), 1)
            .replacen("speed_mps = 0.5", &format!("speed_mps = {b}"), 1);
        let track: String = traffic()
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == row {
                    let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
                    if f.len() > 2 {
                        f[2] = c.clone();
                    }
                    f.join(",") + "\n"
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let _ = sail(toml.as_bytes(), track.as_bytes());
    }
}
