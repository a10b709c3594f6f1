//! Property tests over every parser of user files in the world crate — TOML maps, ROS map_server
//! maps, the CSV trajectory log, `summary.json` and `plans.json`: whatever the input (valid files
//! with bytes flipped, cut or spliced, numbers replaced by extreme ones, random text), the result
//! is `Ok` or an error — never a panic, a hang or an allocation past the caps. The case count is
//! bounded so that CI stays fast; longer runs: `PROPTEST_CASES=10000 cargo test --test
//! parsers_never_panic`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_world::log::read_csv;
use gracht_world::run_folder::{PlansFile, RunSummary};
use gracht_world::test_maps::STRAIGHT_WITH_PIER;
use gracht_world::{Map, shipped};
use proptest::prelude::*;

#[path = "common/edits.rs"]
mod edits;
use edits::{apply, edit, extreme};

fn config() -> ProptestConfig {
    edits::config(48)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn toml_maps_with_edits(edits in proptest::collection::vec(edit(), 1..6)) {
        let text = String::from_utf8_lossy(&apply(STRAIGHT_WITH_PIER.as_bytes(), &edits, None)).to_string();
        let _ = Map::from_toml_str(&text, "fuzz.toml", None);
    }

    #[test]
    fn toml_maps_with_extreme_numbers(w in extreme(), h in extreme(), x in extreme(), r in extreme()) {
        let text = STRAIGHT_WITH_PIER
            .replace("width_m = 100.0", &format!("width_m = {w}"))
            .replace("height_m = 40.0", &format!("height_m = {h}"))
            .replace("[49.0, 28.0]", &format!("[{x}, 28.0]"))
            + &format!("\nresolution_m = {r}\n");
        let _ = Map::from_toml_str(&text, "fuzz.toml", None);
    }

    #[test]
    fn shipped_maps_with_edits(which in 0usize..5, edits in proptest::collection::vec(edit(), 1..4)) {
        let m = &shipped::SHIPPED_MAPS[which % shipped::SHIPPED_MAPS.len()];
        let text = String::from_utf8_lossy(&apply(m.text.as_bytes(), &edits, None)).to_string();
        // Coarse, to keep each case fast; the caps are what is under test.
        let _ = Map::from_toml_str(&text, "fuzz.toml", Some(0.5));
    }

    #[test]
    fn map_server_yaml_and_images(
        res in extreme(),
        ox in extreme(),
        thresh in extreme(),
        negate in -2i64..3,
        edits in proptest::collection::vec(edit(), 0..3),
        w in 0u32..40,
        h in 0u32..40,
        pixels in proptest::collection::vec(any::<u8>(), 0..200),
    ) {
        let dir = tempfile::tempdir().unwrap();
        // A PGM with a header that may not match its pixel count.
        let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
        pgm.extend_from_slice(&pixels);
        std::fs::write(dir.path().join("m.pgm"), &pgm).unwrap();
        let yaml = format!(
            "image: m.pgm\nresolution: {res}\norigin: [{ox}, 0.0, 0.0]\nnegate: {negate}\noccupied_thresh: 0.65\nfree_thresh: {thresh}\n"
        );
        let p = dir.path().join("m.yaml");
        std::fs::write(&p, apply(yaml.as_bytes(), &edits, None)).unwrap();
        let _ = Map::load(&p);
    }

    #[test]
    fn csv_logs_with_edits(edits in proptest::collection::vec(edit(), 1..6)) {
        let good = "timestamp,vessel_id,x,y,vx,vy,map,experiment_id,heading,yaw_rate,goal_x,goal_y\n\
                    0.0,0,1.0,2.0,0.5,0.0,prinsengracht,0,0.0,0.0,10.0,2.0\n\
                    0.1,0,1.05,2.0,0.5,0.0,prinsengracht,0,0.0,0.0,10.0,2.0\n";
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trajectory.csv");
        std::fs::write(&p, apply(good.as_bytes(), &edits, None)).unwrap();
        let _ = read_csv(&p);
    }

    #[test]
    fn run_summaries_and_plans_with_edits(edits in proptest::collection::vec(edit(), 1..6)) {
        let summary = r#"{"format_version": 2, "map": "prinsengracht", "map_source": "prinsengracht", "dt_s": 0.1, "vessels": [], "outcome": {"kind": "success", "time_s": 1.0}}"#;
        let text = String::from_utf8_lossy(&apply(summary.as_bytes(), &edits, None)).to_string();
        let _ = RunSummary::from_json(&text, "summary.json");
        let plans = r#"{"frames": [{"time_s": 0.0, "vessels": [{"id": 0, "goal": [1.0, 2.0], "plan": [[0.0, 0.0]], "estimated": []}]}]}"#;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("plans.json");
        std::fs::write(&p, apply(plans.as_bytes(), &edits, None)).unwrap();
        let _ = PlansFile::read(&p);
    }

    #[test]
    fn random_text_is_no_map(text in "\\PC{0,400}") {
        let _ = Map::from_toml_str(&text, "fuzz.toml", None);
    }
}
