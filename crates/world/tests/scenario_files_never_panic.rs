//! Property tests over scenario files with replayed tracks: the shipped mixed-canal scenario
//! (autonomous, stubborn and replayed vessels on a map_server map) with its TOML or its track CSV
//! edited — bytes flipped, cut or spliced, numbers replaced by extreme ones — is a scenario or an
//! error naming the file, never a panic, and a scenario that loads simulates a few steps without
//! one. Longer runs: `PROPTEST_CASES=2000 cargo test --release --test scenario_files_never_panic`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_world::{Map, RouteConfig, RoutePlanner, VesselParams};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

#[path = "common/edits.rs"]
mod edits;
#[path = "common/sail.rs"]
mod sailing;
use edits::{apply, edit, extreme};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/mixed-canal");

fn config() -> ProptestConfig {
    edits::config(32)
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

/// Loads the scenario `toml` beside the track `csv`; when it builds, simulates 20 steps of it.
fn sail(toml: &[u8], csv: &[u8]) -> bool {
    let (map, params, rp) = fixture();
    let dir = tempfile::tempdir().unwrap();
    sailing::sail(dir.path(), (toml, csv), (map, params, rp), 20)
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
        let _ = sail(&apply(mixed().as_bytes(), &edits, None), traffic().as_bytes());
    }

    #[test]
    fn track_csv_with_edits(edits in proptest::collection::vec(edit(), 1..5)) {
        let _ = sail(mixed().as_bytes(), &apply(traffic().as_bytes(), &edits, None));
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
