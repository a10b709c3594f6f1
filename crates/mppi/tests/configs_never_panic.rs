//! Property test over the configuration parser: `configs/default.toml` with bytes flipped, cut or
//! spliced, or its numbers replaced by extreme ones, parsed into the `[sim]`, `[planner]` and
//! `[cost]` sections and validated (as `gracht run --config` does), is a configuration or an
//! error — never a panic — and whatever validates builds a planner. Longer runs:
//! `PROPTEST_CASES=5000 cargo test -p gracht-mppi --test configs_never_panic`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_mppi::{CostConfig, Planner, PlannerConfig};
use gracht_world::test_maps::STRAIGHT_CANAL;
use gracht_world::{Map, SimConfig, VesselParams};
use proptest::prelude::*;
use serde::Deserialize;

const DEFAULT: &str = include_str!("../../../configs/default.toml");

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct Sections {
    #[serde(default)]
    vessel: String,
    #[serde(default)]
    sim: SimConfig,
    #[serde(default)]
    planner: PlannerConfig,
    #[serde(default)]
    cost: CostConfig,
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn check(text: &str) {
    let Ok(s) = toml::from_str::<Sections>(text) else {
        return;
    };
    if s.sim.validate("fuzz.toml").is_err()
        || s.planner.validate().is_err()
        || s.cost.validate().is_err()
    {
        return;
    }
    // A configuration that validates builds a planner (small K: the planner's buffers are sized
    // by it, and the ranges bound them).
    let map = Map::from_toml_str(STRAIGHT_CANAL, "straight.toml", Some(0.5)).unwrap();
    let p = VesselParams::preset("roboat-full").unwrap();
    let planner = PlannerConfig {
        n_samples: s.planner.n_samples.min(256),
        n_steps: s.planner.n_steps.min(50),
        noise_knot_interval: s.planner.noise_knot_interval.min(s.planner.n_steps.min(50)),
        n_threads: 1,
        ..s.planner
    };
    let _ = Planner::for_map(planner, s.cost, &p, &map);
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn edited_configs(
        edits in proptest::collection::vec((any::<usize>(), 0usize..3, "\\PC{0,12}"), 1..5)
    ) {
        let mut b = DEFAULT.as_bytes().to_vec();
        for (i, kind, s) in &edits {
            let n = b.len().max(1);
            let at = i % n;
            match kind {
                0 => b[at] ^= 0x5a,
                1 => {
                    let end = (at + s.len()).min(b.len());
                    b.drain(at..end);
                }
                _ => {
                    b.splice(at..at, s.bytes());
                }
            }
        }
        check(&String::from_utf8_lossy(&b));
    }

    #[test]
    fn extreme_numbers(
        which in 0usize..64,
        v in prop_oneof![
            Just("nan".to_string()), Just("inf".to_string()), Just("-inf".to_string()),
            Just("1e308".to_string()), Just("5e-324".to_string()), Just("-1".to_string()),
            Just("0".to_string()), Just("18446744073709551615".to_string()),
            any::<f64>().prop_map(|x| format!("{x:?}")),
            any::<i64>().prop_map(|x| x.to_string()),
        ]
    ) {
        // Replace the value of the which-th `key = number` line.
        let mut k = 0;
        let text: String = DEFAULT
            .lines()
            .map(|line| {
                let t = line.trim_start();
                let is_number_line = t.split_once('=').is_some_and(|(_, r)| {
                    r.trim_start().starts_with(|c: char| c.is_ascii_digit() || c == '-')
                });
                if is_number_line {
                    k += 1;
                    if k - 1 == which {
                        let key = t.split_once('=').map(|(a, _)| a).unwrap_or("");
                        return format!("{key}= {v}");
                    }
                }
                line.to_string()
            })
            .collect::<Vec<_>>()
            .join("\n");
        check(&text);
    }
}
