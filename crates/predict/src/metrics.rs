//! Prediction metrics (paper Fig. 4): displacement error at each of the T_H steps, LBM vs the
//! constant-velocity model on the same windows, both integrated from the current position; mean
//! and standard deviation per step; ADE / FDE per map.

use crate::PredictError;
use crate::data::{self, Tracks, WindowRef};
use crate::features;
use crate::inference::LbmPredictor;
use crate::training::batch_tensors;
use gracht_world::log::TrajectoryRecord;
use gracht_world::predict::{AgentHistory, ConstantVelocity, PredictionScene, Predictor};
use gracht_world::{Map, Vec2, VesselState};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Mean and standard deviation of the displacement error at each step, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepErrors {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    /// ADE: the mean over steps of the mean error; FDE: the mean error at the last step.
    pub ade: f64,
    pub fde: f64,
}

impl StepErrors {
    /// From `errors[window][step]`.
    pub fn from_errors(errors: &[Vec<f64>], steps: usize) -> Self {
        let n = errors.len().max(1) as f64;
        let mut mean = vec![0.0; steps];
        let mut sq = vec![0.0; steps];
        for e in errors {
            for k in 0..steps {
                mean[k] += e[k] / n;
                sq[k] += e[k] * e[k] / n;
            }
        }
        let std = (0..steps)
            .map(|k| (sq[k] - mean[k] * mean[k]).max(0.0).sqrt())
            .collect();
        let ade = mean.iter().sum::<f64>() / steps.max(1) as f64;
        let fde = mean.last().copied().unwrap_or(0.0);
        Self {
            mean,
            std,
            ade,
            fde,
        }
    }
}

/// The evaluation of one map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapEvaluation {
    pub map: String,
    pub windows: usize,
    pub lbm: StepErrors,
    pub cvm: StepErrors,
    /// The final displacement errors split by how far the vessel turned over the horizon
    /// ([`TURN_CLASSES`], in that order; every window in one class).
    #[serde(default)]
    pub by_turn: Vec<ClassErrors>,
    /// The same by recorded speed at the last observed instant ([`SPEED_CLASSES`]).
    #[serde(default)]
    pub by_speed: Vec<ClassErrors>,
    /// The same by distance to the nearest obstacle ([`CLEARANCE_CLASSES`]).
    #[serde(default)]
    pub by_clearance: Vec<ClassErrors>,
    /// The same by neighbours in the interaction vector ([`NEIGHBOUR_CLASSES`]).
    #[serde(default)]
    pub by_neighbours: Vec<ClassErrors>,
}

/// FDE of both models over the windows of one motion class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassErrors {
    pub class: String,
    pub windows: usize,
    pub lbm_fde: f64,
    pub cvm_fde: f64,
}

/// The motion classes of [`MapEvaluation::by_turn`]: by the angle between the vessel's recorded
/// velocity at the last observed instant and its true displacement over the horizon (the turn
/// CVM cannot foresee); `slow` when it moved slower than [`SLOW_MPS`] then (no course to measure).
pub const TURN_CLASSES: [&str; 5] = [
    "straight (< 5°)",
    "gentle (5–15°)",
    "turning (15–45°)",
    "sharp (≥ 45°)",
    "slow",
];

/// Below this speed at the last observed instant a window is in class `slow`, m/s.
pub const SLOW_MPS: f64 = 0.2;

/// The index in [`TURN_CLASSES`] of a window whose vessel had velocity `v` at the last observed
/// instant and was displaced by `d` over the horizon.
pub fn turn_class(v: Vec2, d: Vec2) -> usize {
    let speed = v.norm();
    if speed.is_nan() || speed < SLOW_MPS || d.norm() == 0.0 {
        return 4;
    }
    let angle = (v.x * d.y - v.y * d.x)
        .atan2(v.x * d.x + v.y * d.y)
        .abs()
        .to_degrees();
    match angle {
        a if a < 5.0 => 0,
        a if a < 15.0 => 1,
        a if a < 45.0 => 2,
        _ => 3,
    }
}

/// One evaluation window: where and how the vessel was at the last observed instant, and both
/// models' displacement errors at each of the T_H steps (one row of `windows.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowResult {
    pub map: String,
    pub experiment_id: u64,
    pub vessel_id: u32,
    /// The last observed instant, s.
    pub t_s: f64,
    /// Recorded speed at the last observed instant, m/s.
    pub speed_mps: f64,
    /// Distance from the current position to the nearest obstacle of the map, m.
    pub clearance_m: f64,
    /// Neighbours in the interaction vector at the last observed instant (within range, at most N).
    pub neighbours: usize,
    /// Index in [`TURN_CLASSES`].
    pub turn_class: usize,
    pub lbm: Vec<f64>,
    pub cvm: Vec<f64>,
}

/// Speed classes of [`MapEvaluation::by_speed`] (recorded speed at the last observed instant).
pub const SPEED_CLASSES: [(&str, f64); 5] = [
    ("< 0.2 m/s", 0.2),
    ("0.2–0.5 m/s", 0.5),
    ("0.5–1 m/s", 1.0),
    ("1–2 m/s", 2.0),
    ("≥ 2 m/s", f64::INFINITY),
];

/// Clearance classes of [`MapEvaluation::by_clearance`] (distance to the nearest quay or obstacle).
pub const CLEARANCE_CLASSES: [(&str, f64); 4] = [
    ("< 5 m", 5.0),
    ("5–10 m", 10.0),
    ("10–20 m", 20.0),
    ("≥ 20 m", f64::INFINITY),
];

/// The class of `x` among upper bounds (the last class takes the rest, NaN included).
fn bin_of(x: f64, classes: &[(&str, f64)]) -> usize {
    classes
        .iter()
        .position(|(_, hi)| x < *hi)
        .unwrap_or(classes.len() - 1)
}

/// Evaluates a model on `records` (only the given experiments, if any), window ends every
/// `stride` grid steps. The CVM holds each vessel's recorded velocity at the window's last
/// observed instant (interpolated like the positions); the LBM sees the window's features.
/// Both forecasts start at the same current position and are compared with the same future
/// grid positions.
pub fn evaluate(
    predictor: &LbmPredictor,
    records: &[TrajectoryRecord],
    maps: &BTreeMap<String, Arc<Map>>,
    experiments: Option<&[u64]>,
    stride: usize,
) -> Result<Vec<MapEvaluation>, PredictError> {
    let windows = evaluate_windows(predictor, records, maps, experiments, stride)?;
    Ok(summarise(&windows, predictor.config.features.pred_steps))
}

/// Per-map summaries of window results (see [`evaluate`]).
pub fn summarise(windows: &[WindowResult], steps: usize) -> Vec<MapEvaluation> {
    let mut by_map: BTreeMap<&str, Vec<&WindowResult>> = BTreeMap::new();
    for w in windows {
        by_map.entry(w.map.as_str()).or_default().push(w);
    }
    by_map
        .into_iter()
        .map(|(map, ws)| {
            let l: Vec<Vec<f64>> = ws.iter().map(|w| w.lbm.clone()).collect();
            let c: Vec<Vec<f64>> = ws.iter().map(|w| w.cvm.clone()).collect();
            let classes = |f: &dyn Fn(&WindowResult) -> usize, names: &[&str]| {
                let k: Vec<usize> = ws.iter().map(|w| f(w)).collect();
                class_errors(&l, &c, &k, names)
            };
            let speed_names: Vec<&str> = SPEED_CLASSES.iter().map(|(n, _)| *n).collect();
            let clear_names: Vec<&str> = CLEARANCE_CLASSES.iter().map(|(n, _)| *n).collect();
            MapEvaluation {
                map: map.to_string(),
                windows: ws.len(),
                lbm: StepErrors::from_errors(&l, steps),
                cvm: StepErrors::from_errors(&c, steps),
                by_turn: classes(&|w| w.turn_class, &TURN_CLASSES),
                by_speed: classes(&|w| bin_of(w.speed_mps, &SPEED_CLASSES), &speed_names),
                by_clearance: classes(&|w| bin_of(w.clearance_m, &CLEARANCE_CLASSES), &clear_names),
                by_neighbours: classes(&|w| w.neighbours.min(3), &NEIGHBOUR_CLASSES),
            }
        })
        .collect()
}

/// Neighbour-count classes of [`MapEvaluation::by_neighbours`].
pub const NEIGHBOUR_CLASSES: [&str; 4] = ["0", "1", "2", "3 or more"];

/// The result of every window (see [`evaluate`]), in window order.
pub fn evaluate_windows(
    predictor: &LbmPredictor,
    records: &[TrajectoryRecord],
    maps: &BTreeMap<String, Arc<Map>>,
    experiments: Option<&[u64]>,
    stride: usize,
) -> Result<Vec<WindowResult>, PredictError> {
    let cfg = &predictor.config;
    let fc = &cfg.features;
    let emb_dim = cfg.model.autoencoder.embedding;
    let mut tracks = data::tracks_from_records(records, fc, experiments)?;
    tracks.check_maps(maps)?;
    tracks.compute_features(fc, &predictor.normalisation);
    let windows = tracks.windows(fc, stride);
    tracks.embed(
        predictor.encoder(),
        maps,
        fc,
        emb_dim,
        &windows,
        predictor.device(),
    )?;
    if windows.is_empty() {
        return Err(PredictError::Data(format!(
            "no evaluation windows: every track is shorter than {:.1} s",
            (fc.obs_steps + fc.pred_steps) as f64 * fc.dt_s
        )));
    }
    let velocities = recorded_velocities(records, fc, experiments);
    let th = fc.pred_steps;
    let v = predictor.normalisation.velocity_scale_mps;
    let n = fc.neighbours;
    let dim = fc.interaction_dim();
    let mut out = Vec::with_capacity(windows.len());
    let cvm = ConstantVelocity { dt_s: fc.dt_s };
    for chunk in windows.chunks(64) {
        let b = tracks.batch(fc, emb_dim, chunk)?;
        let (vel, emb, inter, _) = batch_tensors(&b, fc, emb_dim, predictor.device());
        let out_t = predictor.model().forward(vel, emb, inter, None);
        let mean: Vec<f32> = out_t
            .mean
            .narrow(1, fc.obs_steps - 1, 1)
            .into_data()
            .iter::<f32>()
            .collect();
        for (w, win) in chunk.iter().enumerate() {
            let t = &tracks.tracks[win.track as usize];
            let e = win.end as usize;
            let p0 = t.track.positions[e];
            let mut p = p0;
            let mut lbm_err = Vec::with_capacity(th);
            let rot = &b.rotations[w];
            for k in 0..th {
                let i = (w * th + k) * 2;
                let (vx, vy) = rot.to_world(mean[i] as f64 * v, mean[i + 1] as f64 * v);
                p = p + Vec2::new(vx, vy) * fc.dt_s;
                lbm_err.push(p.distance(t.track.positions[e + 1 + k]));
            }
            let k_now = t.track.k0 + e as i64;
            let vel_now = velocities
                .get(&(t.experiment_id, t.vessel_id))
                .and_then(|tracks| tracks.iter().find_map(|g| g.at(k_now)))
                .unwrap_or_else(|| {
                    t.track
                        .velocity(k_now, fc.dt_s)
                        .unwrap_or(Vec2::new(0.0, 0.0))
                });
            let map = &maps[&t.map];
            let agents = [AgentHistory {
                id: t.vessel_id,
                states: vec![(
                    k_now as f64 * fc.dt_s,
                    VesselState {
                        x: p0.x,
                        y: p0.y,
                        heading: vel_now.y.atan2(vel_now.x),
                        vx: vel_now.x,
                        vy: vel_now.y,
                        yaw_rate: 0.0,
                    },
                )],
            }];
            let f = cvm
                .predict(
                    &PredictionScene {
                        map,
                        agents: &agents,
                    },
                    0,
                    th as f64 * fc.dt_s,
                )
                .map_err(|e| PredictError::Data(format!("constant-velocity model: {e}")))?;
            let cvm_err = (0..th)
                .map(|k| f.positions[k].distance(t.track.positions[e + 1 + k]))
                .collect();
            let masks = &t.inter[e * dim + n * features::NEIGHBOUR_FEATURES..(e + 1) * dim];
            out.push(WindowResult {
                map: t.map.clone(),
                experiment_id: t.experiment_id,
                vessel_id: t.vessel_id,
                t_s: k_now as f64 * fc.dt_s,
                speed_mps: vel_now.norm(),
                clearance_m: map.clearance(p0),
                neighbours: masks.iter().filter(|&&m| m > 0.5).count(),
                turn_class: turn_class(vel_now, t.track.positions[e + th] - p0),
                lbm: lbm_err,
                cvm: cvm_err,
            });
        }
    }
    Ok(out)
}

/// `windows.csv`: a row per window (map, experiment, vessel, time, speed, clearance,
/// neighbours, turn class, both models' error after 0.4 s and at the last step).
pub fn windows_csv(windows: &[WindowResult]) -> String {
    let mut s = String::from(
        "map,experiment_id,vessel_id,t_s,speed_mps,clearance_m,neighbours,turn_class,lbm_first_m,cvm_first_m,lbm_fde_m,cvm_fde_m\n",
    );
    for w in windows {
        let first = |e: &[f64]| e.first().copied().unwrap_or(f64::NAN);
        let last = |e: &[f64]| e.last().copied().unwrap_or(f64::NAN);
        s.push_str(&format!(
            "{},{},{},{:.2},{:.3},{:.2},{},{},{:.4},{:.4},{:.4},{:.4}\n",
            w.map,
            w.experiment_id,
            w.vessel_id,
            w.t_s,
            w.speed_mps,
            w.clearance_m,
            w.neighbours,
            TURN_CLASSES.get(w.turn_class).copied().unwrap_or("?"),
            first(&w.lbm),
            first(&w.cvm),
            last(&w.lbm),
            last(&w.cvm),
        ));
    }
    s
}

/// FDE per class (`names`, in order) from the per-window errors and classes.
fn class_errors(
    lbm: &[Vec<f64>],
    cvm: &[Vec<f64>],
    classes: &[usize],
    names: &[&str],
) -> Vec<ClassErrors> {
    names
        .iter()
        .enumerate()
        .map(|(ci, name)| {
            let (mut n, mut l, mut c) = (0usize, 0.0, 0.0);
            for ((el, ec), &k) in lbm.iter().zip(cvm).zip(classes) {
                if k == ci {
                    n += 1;
                    l += el.last().copied().unwrap_or(0.0);
                    c += ec.last().copied().unwrap_or(0.0);
                }
            }
            let d = n.max(1) as f64;
            ClassErrors {
                class: name.to_string(),
                windows: n,
                lbm_fde: l / d,
                cvm_fde: c / d,
            }
        })
        .collect()
}

/// The recorded velocities resampled onto the grid like the positions, per (experiment, vessel).
fn recorded_velocities(
    records: &[TrajectoryRecord],
    fc: &features::FeatureConfig,
    experiments: Option<&[u64]>,
) -> BTreeMap<(u64, u32), Vec<features::GridTrack>> {
    let mut groups: BTreeMap<(u64, u32), Vec<&TrajectoryRecord>> = BTreeMap::new();
    for r in records {
        if experiments.is_some_and(|ids| !ids.contains(&r.experiment_id)) {
            continue;
        }
        groups
            .entry((r.experiment_id, r.vessel_id))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|(k, mut rows)| {
            rows.sort_by(|a, b| a.timestamp.total_cmp(&b.timestamp));
            rows.dedup_by(|b, a| a.timestamp == b.timestamp);
            let t: Vec<f64> = rows.iter().map(|r| r.timestamp).collect();
            let v: Vec<Vec2> = rows.iter().map(|r| Vec2::new(r.vx, r.vy)).collect();
            (k, features::resample(&t, &v, fc.dt_s, fc.max_gap_s))
        })
        .collect()
}

/// A Markdown table of ADE / FDE per map, LBM vs CVM.
pub fn table_md(evals: &[MapEvaluation]) -> String {
    let mut s = String::from(
        "| map | windows | LBM ADE (m) | LBM FDE (m) | CVM ADE (m) | CVM FDE (m) |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for e in evals {
        s.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            e.map, e.windows, e.lbm.ade, e.lbm.fde, e.cvm.ade, e.cvm.fde
        ));
    }
    type Classes = fn(&MapEvaluation) -> &[ClassErrors];
    let groups: [(&str, Classes); 4] = [
        (
            "FDE by how far the vessel turned over the horizon (the angle between its velocity at the last observed instant and its true displacement; `slow`: slower than 0.2 m/s then)",
            |e| &e.by_turn,
        ),
        (
            "FDE by the vessel's recorded speed at the last observed instant",
            |e| &e.by_speed,
        ),
        (
            "FDE by the distance from the vessel's position to the nearest quay or obstacle",
            |e| &e.by_clearance,
        ),
        (
            "FDE by the neighbours the model saw at the last observed instant (within its range, at most its N)",
            |e| &e.by_neighbours,
        ),
    ];
    for (title, get) in groups {
        if evals.iter().all(|e| get(e).is_empty()) {
            continue;
        }
        s.push_str(&format!(
            "\n{title}:\n\n| map | class | windows | LBM FDE (m) | CVM FDE (m) | LBM / CVM |\n| --- | --- | ---: | ---: | ---: | ---: |\n"
        ));
        for e in evals {
            for c in get(e).iter().filter(|c| c.windows > 0) {
                s.push_str(&format!(
                    "| {} | {} | {} | {:.3} | {:.3} | {:.2} |\n",
                    e.map,
                    c.class,
                    c.windows,
                    c.lbm_fde,
                    c.cvm_fde,
                    c.lbm_fde / c.cvm_fde.max(1e-9)
                ));
            }
        }
    }
    if evals.iter().any(|e| e.lbm.mean.len() > 1) {
        s.push_str("\nDisplacement error at each prediction step, LBM / CVM (the first step, a quarter, half, three quarters and the last of the horizon):\n\n| map |");
        let steps = evals.iter().map(|e| e.lbm.mean.len()).max().unwrap_or(0);
        let picks: Vec<usize> = [0, steps / 4, steps / 2, 3 * steps / 4, steps - 1]
            .into_iter()
            .filter(|&k| k > 0 || steps > 0)
            .collect();
        for &k in &picks {
            s.push_str(&format!(" step {} |", k + 1));
        }
        s.push_str("\n| --- |");
        for _ in &picks {
            s.push_str(" ---: |");
        }
        s.push('\n');
        for e in evals {
            s.push_str(&format!("| {} |", e.map));
            for &k in &picks {
                match (e.lbm.mean.get(k), e.cvm.mean.get(k)) {
                    (Some(l), Some(c)) => s.push_str(&format!(" {:.2} |", l / c.max(1e-9))),
                    _ => s.push_str(" — |"),
                }
            }
            s.push('\n');
        }
    }
    s
}

/// Windows of tracks (re-exported for callers that evaluate their own predictors).
pub fn windows(tracks: &Tracks, fc: &features::FeatureConfig, stride: usize) -> Vec<WindowRef> {
    tracks.windows(fc, stride)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_classes_by_angle_either_side() {
        let v = Vec2::new(1.0, 0.0);
        let at = |deg: f64| {
            let a = deg.to_radians();
            turn_class(v, Vec2::new(10.0 * a.cos(), 10.0 * a.sin()))
        };
        assert_eq!(at(0.0), 0);
        assert_eq!(at(-4.9), 0);
        assert_eq!(at(5.1), 1);
        assert_eq!(at(-14.0), 1);
        assert_eq!(at(30.0), 2);
        assert_eq!(at(-44.0), 2);
        assert_eq!(at(46.0), 3);
        assert_eq!(at(-170.0), 3);
        // No course to measure: slow, at rest, or not displaced.
        assert_eq!(turn_class(Vec2::new(0.1, 0.1), Vec2::new(5.0, 0.0)), 4);
        assert_eq!(turn_class(Vec2::new(f64::NAN, 0.0), Vec2::new(5.0, 0.0)), 4);
        assert_eq!(turn_class(v, Vec2::new(0.0, 0.0)), 4);
    }

    #[test]
    fn class_errors_average_the_last_step_per_class() {
        let lbm = vec![vec![0.0, 1.0], vec![0.0, 3.0], vec![0.0, 5.0]];
        let cvm = vec![vec![0.0, 2.0], vec![0.0, 2.0], vec![0.0, 8.0]];
        let c = class_errors(&lbm, &cvm, &[0, 0, 3], &TURN_CLASSES);
        assert_eq!(c.len(), TURN_CLASSES.len());
        assert_eq!((c[0].windows, c[0].lbm_fde, c[0].cvm_fde), (2, 2.0, 2.0));
        assert_eq!((c[3].windows, c[3].lbm_fde, c[3].cvm_fde), (1, 5.0, 8.0));
        assert_eq!(c[1].windows, 0);
        let md = table_md(&[MapEvaluation {
            map: "m".into(),
            windows: 3,
            lbm: StepErrors::from_errors(&lbm, 2),
            cvm: StepErrors::from_errors(&cvm, 2),
            by_turn: c,
            by_speed: Vec::new(),
            by_clearance: Vec::new(),
            by_neighbours: Vec::new(),
        }]);
        assert!(
            md.contains("| m | straight (< 5°) | 2 | 2.000 | 2.000 | 1.00 |"),
            "{md}"
        );
        assert!(
            md.contains("| m | sharp (≥ 45°) | 1 | 5.000 | 8.000 | 0.62 |"),
            "{md}"
        );
        assert!(!md.contains("gentle"), "{md}");
    }
}
