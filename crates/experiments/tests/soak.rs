//! The soak (issue 14): many episodes on random maps, regions, seeds, vessel counts and methods
//! at a small K, with zero panics, non-finite states, planner failures or errors allowed. Not a
//! CI step (it is `#[ignore]`d); run by hand:
//!
//! ```sh
//! SOAK_EPISODES=1000 cargo test -p gracht-experiments --test soak -- --ignored --nocapture
//! ```
//!
//! In CI the same loop runs over a handful of episodes (`soak_smoke`), so that it cannot rot.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_experiments::{EpisodeSetup, Method, run_method};
use gracht_mppi::{CostConfig, PlannerConfig};
use gracht_world::log::TrajectoryRecorder;
use gracht_world::shipped::SHIPPED_MAPS;
use gracht_world::{
    Map, OutcomeKind, RegionTag, RouteConfig, RoutePlanner, ScenarioRequest, SimConfig,
    VesselParams, load_shipped, sample_scenario,
};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

const METHODS: [&str; 6] = [
    "centralized",
    "ia-mppi-comm",
    "ia-mppi-cvm",
    "ia-mppi-lbm",
    "mppi-cvm",
    "mppi-lbm",
];

/// What went wrong in one episode, if anything.
fn episode(maps: &[Arc<Map>], i: u64) -> (String, Result<OutcomeKind, String>) {
    let map = &maps[(i as usize) % maps.len()];
    let method = METHODS[(i as usize / maps.len()) % METHODS.len()];
    let tags = [RegionTag::Low, RegionTag::High, RegionTag::Dataset];
    let tag = tags[(i as usize / 7) % 3];
    let tag = if map.region_count(tag) >= 2 {
        tag
    } else {
        RegionTag::Low
    };
    let n = 1 + (i as usize * 7 % 4);
    let label = format!("episode {i}: {} {tag:?} {n} vessels {method}", map.name);
    let run = || -> Result<OutcomeKind, String> {
        let params = VesselParams::preset(&map.vessel).map_err(|e| e.to_string())?;
        let rp = RoutePlanner::new(map, RouteConfig::for_beam(params.beam_m));
        let scenario = match sample_scenario(
            map,
            &rp,
            &params,
            &ScenarioRequest::new(n, tag, 1000 + i, &params),
        ) {
            Ok(s) => s,
            // Some maps cannot place four vessels in two small regions: not a fault.
            Err(_) => return Ok(OutcomeKind::Success),
        };
        let planner = PlannerConfig {
            n_samples: 64,
            n_steps: 30,
            n_threads: 1,
            seed: i,
            ..PlannerConfig::default()
        };
        let sim = SimConfig {
            min_timeout_s: 40.0,
            timeout_route_factor: 1.0,
            ..SimConfig::default()
        };
        let cost = CostConfig::default();
        let setup = EpisodeSetup {
            map: map.clone(),
            params: &params,
            sim: &sim,
            planner: &planner,
            cost: &cost,
            scenario: &scenario,
        };
        let m = Method::parse(method).map_err(|e| e.to_string())?;
        let (result, _) = run_method(&setup, &m, TrajectoryRecorder::default(), |_, _| {})
            .map_err(|e| e.to_string())?;
        if result.failures > 0 {
            return Err(format!("{} planner failures", result.failures));
        }
        if let Some(r) = result.records.iter().find(|r| !r.state().is_finite()) {
            return Err(format!("non-finite state at t = {}", r.timestamp));
        }
        Ok(result.outcome.kind())
    };
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run))
        .unwrap_or_else(|_| Err("panicked".into()));
    (label, out)
}

fn soak(n: u64) -> BTreeMap<String, usize> {
    let maps: Vec<Arc<Map>> = SHIPPED_MAPS
        .iter()
        .map(|m| Arc::new(load_shipped(m.name, None).unwrap()))
        .collect();
    let faults = Mutex::new(Vec::new());
    let counts = Mutex::new(BTreeMap::<String, usize>::new());
    let verbose = std::env::var_os("SOAK_VERBOSE").is_some();
    (0..n).into_par_iter().for_each(|i| {
        if verbose {
            eprintln!("start {i}");
        }
        let (label, r) = episode(&maps, i);
        if verbose {
            eprintln!("end {i}: {label}: {r:?}");
        }
        let key = match &r {
            Ok(k) => k.label().to_string(),
            Err(_) => "fault".into(),
        };
        *counts.lock().unwrap().entry(key).or_default() += 1;
        if let Err(e) = r {
            faults.lock().unwrap().push(format!("{label}: {e}"));
        }
    });
    let faults = faults.into_inner().unwrap();
    let counts = counts.into_inner().unwrap();
    println!("soak: {n} episodes: {counts:?}");
    assert!(
        faults.is_empty(),
        "{} faults:\n{}",
        faults.len(),
        faults.join("\n")
    );
    counts
}

#[test]
fn soak_smoke() {
    let counts = soak(12);
    assert_eq!(counts.values().sum::<usize>(), 12);
}

#[test]
#[ignore]
fn soak_many() {
    let n = std::env::var("SOAK_EPISODES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    soak(n);
}
