//! Our vessel model against next states computed by the public reference implementation
//! (`tests/data/roboat_quarter_dynamics.json`, copied from shared/reference; see its description).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_world::vessel::{VesselParams, VesselState, step};
use serde_json::Value;

fn data() -> Value {
    let text = include_str!("data/roboat_quarter_dynamics.json");
    serde_json::from_str(text).expect("reference data parses")
}

fn state(v: &Value) -> VesselState {
    let a: Vec<f64> = serde_json::from_value(v.clone()).expect("state array");
    VesselState::from_array([a[0], a[1], a[2], a[3], a[4], a[5]])
}

fn action(v: &Value) -> [f64; 4] {
    let a: Vec<f64> = serde_json::from_value(v.clone()).expect("action array");
    [a[0], a[1], a[2], a[3]]
}

fn max_diff(a: &VesselState, b: &VesselState) -> f64 {
    let (a, b) = (a.as_array(), b.as_array());
    (0..6).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn parameters_match_the_quarter_preset() {
    let d = data();
    let p = VesselParams::preset("roboat-quarter").unwrap();
    let r = &d["parameters"];
    for (k, v) in [
        ("m11", p.m11),
        ("m22", p.m22),
        ("m33", p.m33),
        ("d11", p.d11),
        ("d22", p.d22),
        ("d33", p.d33),
        ("aa", p.aa_m),
        ("bb", p.bb_m),
    ] {
        assert_eq!(r[k].as_f64().unwrap(), v, "{k}");
    }
    assert_eq!(d["dt"].as_f64().unwrap(), 0.1);
}

#[test]
fn every_single_step_matches_to_1e5() {
    let d = data();
    let p = VesselParams::preset("roboat-quarter").unwrap();
    let pairs = d["pairs"].as_array().unwrap();
    assert!(pairs.len() >= 50, "{} pairs", pairs.len());
    let mut worst: f64 = 0.0;
    for (i, pair) in pairs.iter().enumerate() {
        let q = state(&pair["state"]);
        let u = action(&pair["action"]);
        let ours = step(&p, &q, &u, 0.1);
        let diff = max_diff(&ours, &state(&pair["next_state_f64"]));
        assert!(diff < 1e-5, "pair {i}: max |diff| = {diff:e}");
        worst = worst.max(diff);
    }
    // In f64 we agree far tighter than required.
    assert!(worst < 1e-10, "worst {worst:e}");
}

#[test]
fn twenty_step_rollouts_match_to_1e4() {
    let d = data();
    let p = VesselParams::preset("roboat-quarter").unwrap();
    for key in ["rollouts_constant_action", "rollouts_random_actions"] {
        let rollouts = d[key].as_array().unwrap();
        assert!(!rollouts.is_empty());
        for (k, r) in rollouts.iter().enumerate() {
            let mut q = state(&r["initial_state"]);
            let actions = r["actions"].as_array().unwrap();
            let expected = r["states_f64"].as_array().unwrap();
            assert_eq!(actions.len(), 20);
            for (t, (a, e)) in actions.iter().zip(expected).enumerate() {
                q = step(&p, &q, &action(a), 0.1);
                let diff = max_diff(&q, &state(e));
                assert!(diff < 1e-4, "{key}[{k}] step {t}: {diff:e}");
            }
        }
    }
}
