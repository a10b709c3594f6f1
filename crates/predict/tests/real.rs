//! The shipped model on real recorded Amsterdam canal traffic (`../shared/data/amsterdam-real-dev`,
//! read where it lies, never copied into the repository): its FDE ratio to the constant-velocity
//! forecast on the development split's last ten minutes (held back from its training) must not
//! get worse than RESULTS.md records.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_predict::data::{load_maps, read_records};
use gracht_predict::{metrics, shipped};
use std::path::Path;

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/amsterdam-real-dev"
);

/// The line of RESULTS.md that records the ratio this test checks.
const MARKER: &str = "CI check, shipped model on the real development split's 1 800–2 399 s, stride 8: LBM / CVM FDE =";

fn recorded_ratio() -> f64 {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../RESULTS.md");
    let text = std::fs::read_to_string(p).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains(MARKER))
        .unwrap_or_else(|| panic!("RESULTS.md has no line with `{MARKER}`"));
    let rest = &line[line.find(MARKER).unwrap() + MARKER.len()..];
    rest.trim()
        .trim_matches('*')
        .split_whitespace()
        .next()
        .and_then(|v| v.trim_matches('*').parse().ok())
        .unwrap_or_else(|| panic!("RESULTS.md: no number after `{MARKER}`: {line}"))
}

#[test]
fn the_shipped_model_on_real_traffic_is_no_worse_than_results_records() {
    let dir = Path::new(DATA);
    assert!(
        dir.is_dir(),
        "{DATA} is missing: the real development data lives in shared/data (see its README)"
    );
    let mut records = read_records(&dir.join("trajectories.parquet")).unwrap();
    records.retain(|r| (1800.0..=2399.0).contains(&r.timestamp));
    let map = dir.join("map.yaml");
    let maps = load_maps(&mut records, Some(map.to_str().unwrap())).unwrap();
    // The map is named after the data's `map` column, not the file.
    assert_eq!(maps.keys().collect::<Vec<_>>(), ["amsterdam-real"]);
    let predictor = shipped::load().unwrap();
    let windows = metrics::evaluate_windows(&predictor, &records, &maps, None, 8).unwrap();
    // Every window lies in the range: observed from 1 800 s, predicted until 2 399 s.
    assert!(
        windows
            .iter()
            .all(|w| w.t_s >= 1800.0 + 0.4 * 13.0 - 1e-6 && w.t_s + 0.4 * 24.0 <= 2399.0 + 1e-6)
    );
    let ev = metrics::summarise(&windows, 24);
    assert_eq!(ev.len(), 1);
    let ratio = ev[0].lbm.fde / ev[0].cvm.fde;
    let recorded = recorded_ratio();
    eprintln!(
        "{} windows: LBM FDE {:.3} m, CVM FDE {:.3} m, ratio {ratio:.4} (RESULTS.md: {recorded})",
        ev[0].windows, ev[0].lbm.fde, ev[0].cvm.fde
    );
    assert!(ev[0].windows > 500, "{} windows", ev[0].windows);
    // Two decimals are recorded: worse than that by more than rounding fails.
    assert!(
        ratio <= recorded + 0.005,
        "the shipped model's FDE ratio to CVM on real traffic got worse: {ratio:.4} against {recorded} in RESULTS.md"
    );
}

/// What `predictor eval` feeds the model for a window of the real data is what the planner's
/// predictor computes at run time from the same boats replayed in a scenario (`kind = "replay"`:
/// the recorded states interpolated at the simulator's 0.1 s step): the same velocities (the
/// recorded, backward-difference ones), the same map patches and the same neighbours.
#[test]
fn eval_windows_are_what_the_planner_sees_of_replayed_real_boats() {
    use gracht_predict::data;
    use gracht_world::predict::{AgentHistory, PredictionScene};
    use gracht_world::traffic::ReplayTrack;
    use gracht_world::{Vec2, VesselState};
    use std::collections::BTreeMap;

    let dir = Path::new(DATA);
    let mut records = read_records(&dir.join("trajectories.parquet")).unwrap();
    records.retain(|r| (1800.0..=2100.0).contains(&r.timestamp));
    let map_path = dir.join("map.yaml");
    let maps = load_maps(&mut records, Some(map_path.to_str().unwrap())).unwrap();
    let map = maps["amsterdam-real"].clone();
    let predictor = shipped::load().unwrap();
    let fc = &predictor.config.features;
    let mut tracks = data::tracks_from_records(&records, fc, None).unwrap();
    tracks.compute_features(fc, &predictor.normalisation);
    let windows = tracks.windows(fc, 25);
    assert!(windows.len() > 20, "{} windows", windows.len());

    // Every boat as the simulator replays it: its recorded samples as a track.
    let mut by_vessel: BTreeMap<u32, Vec<(f64, VesselState)>> = BTreeMap::new();
    for r in &records {
        by_vessel.entry(r.vessel_id).or_default().push((
            r.timestamp,
            VesselState {
                x: r.x,
                y: r.y,
                heading: r.heading,
                vx: r.vx,
                vy: r.vy,
                yaw_rate: r.yaw_rate,
            },
        ));
    }
    let replays: BTreeMap<u32, (f64, f64, ReplayTrack)> = by_vessel
        .into_iter()
        .map(|(id, mut s)| {
            s.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (t0, t1) = (s[0].0, s[s.len() - 1].0);
            (id, (t0, t1, ReplayTrack::new(s, "test").unwrap()))
        })
        .collect();
    let obs_s = fc.obs_steps as f64 * fc.dt_s;
    let mut compared = 0;
    for w in &windows {
        let t = &tracks.tracks[w.track as usize];
        let k_now = t.track.k0 + w.end as i64;
        let now = k_now as f64 * fc.dt_s;
        // The boats tracked at `now`; compare the windows where each of them was tracked
        // without a gap over the whole observed window (a boat that appears within it has no
        // history at run time to extrapolate from, and the tracker's gaps are not replayed).
        let alive: Vec<u32> = replays
            .iter()
            .filter(|(_, (t0, t1, _))| *t0 <= now + 1e-6 && now <= *t1 + 1e-6)
            .map(|(id, _)| *id)
            .collect();
        let complete = alive.iter().all(|id| {
            let (t0, _, tr) = &replays[id];
            *t0 <= now - obs_s - 1.0 && tr.times.windows(2).all(|p| p[1] - p[0] <= fc.max_gap_s)
        });
        if !complete {
            continue;
        }
        // Histories at the simulator's 0.1 s step, from 10 s before `now` to `now`.
        let agents: Vec<AgentHistory> = alive
            .iter()
            .map(|id| {
                let (t0, _, tr) = &replays[id];
                AgentHistory {
                    id: *id,
                    states: (0..=100)
                        .map(|j| now - 10.0 + 0.1 * j as f64)
                        .filter(|&s| s >= *t0 - 1e-9)
                        .map(|s| (s, tr.state_at(s - t0)))
                        .collect(),
                }
            })
            .collect();
        let me = alive.iter().position(|id| *id == t.vessel_id).unwrap();
        let scene = PredictionScene {
            map: &map,
            agents: &agents,
        };
        let run_time = predictor.agent_inputs(&scene, me).unwrap();
        let eval = tracks.batch(fc, 0, std::slice::from_ref(w)).unwrap();
        assert_eq!(run_time.rotation, eval.rotations[0], "window {w:?}");
        for (a, b) in run_time.vel.iter().zip(&eval.vel) {
            assert!((a - b).abs() < 1e-4, "velocities of {w:?}: {a} vs {b}");
        }
        assert_eq!(run_time.inter.len(), eval.inter.len());
        for (a, b) in run_time.inter.iter().zip(&eval.inter) {
            assert!((a - b).abs() < 1e-4, "neighbours of {w:?}: {a} vs {b}");
        }
        let first = w.end as usize + 1 - fc.obs_steps;
        for (m, cell) in run_time.cells.iter().enumerate() {
            let p: Vec2 = t.track.positions[first + m];
            assert_eq!(*cell, gracht_predict::features::patch_cell(p, fc), "{w:?}");
        }
        compared += 1;
    }
    assert!(compared >= 10, "only {compared} windows compared");
}
