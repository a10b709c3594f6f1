//! Any bytes as a scenario file with a replayed track: the first byte picks whether the bytes
//! are the scenario TOML (beside the shipped mixed-canal track) or the track CSV (beside the
//! shipped scenario); a scenario that builds is simulated for 20 steps with its traffic driven.
#![no_main]
use gracht_world::{Map, RouteConfig, RoutePlanner, VesselParams};
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;

#[path = "../../crates/world/tests/common/sail.rs"]
mod sailing;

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
    let files: (&[u8], &[u8]) = if which % 2 == 0 {
        (rest, csv.as_bytes())
    } else {
        (toml.as_bytes(), rest)
    };
    sailing::sail(&dir, files, (map, params, rp), 20);
});
