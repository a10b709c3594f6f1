//! The heading frame (`features.frame = "heading"`): windows are rotated so that the vessel's
//! course points along +x, the patches show what lies ahead, training windows and inference
//! inputs agree in both frames, and a heading-frame model trains, loads and forecasts.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_predict::LbmPredictor;
use gracht_predict::config::TrainingConfig;
use gracht_predict::data::{self, Tracks};
use gracht_predict::features::{self, FeatureConfig, Frame, Rotation, VelocitySource};
use gracht_predict::synthetic;
use gracht_predict::training::{self, TrainingData};
use gracht_world::log::TrajectoryRecord;
use gracht_world::predict::{AgentHistory, PredictionScene};
use gracht_world::{Map, Vec2, VesselState, load_shipped};
use std::collections::BTreeMap;
use std::sync::Arc;

const MAP: &str = "open-crossing";

fn maps() -> BTreeMap<String, Arc<Map>> {
    let mut m = BTreeMap::new();
    m.insert(MAP.to_string(), Arc::new(load_shipped(MAP, None).unwrap()));
    m
}

fn heading() -> FeatureConfig {
    FeatureConfig {
        frame: Frame::Heading,
        ..Default::default()
    }
}

fn prepared(cfg: &FeatureConfig, recs: &[TrajectoryRecord]) -> Tracks {
    let mut t = data::tracks_from_records(recs, cfg, None).unwrap();
    let norm = t.normalisation(cfg).unwrap();
    t.compute_features(cfg, &norm);
    t
}

#[test]
fn rotations_quantise_and_invert() {
    let r = Rotation::quantised(std::f64::consts::FRAC_PI_2 + 0.04, 32);
    assert_eq!(r.bin, 8);
    let (x, y) = r.to_local(0.0, 2.0);
    assert!((x - 2.0).abs() < 1e-12 && y.abs() < 1e-12);
    let (bx, by) = r.to_world(x, y);
    assert!(bx.abs() < 1e-12 && (by - 2.0).abs() < 1e-12);
    assert_eq!(Rotation::quantised(-0.01, 32), Rotation::IDENTITY);
    assert_eq!(
        Rotation::quantised(-std::f64::consts::FRAC_PI_2, 32).bin,
        24
    );
    // A vessel that did not move keeps the world axes; otherwise the latest heading counts.
    let cfg = heading();
    assert_eq!(cfg.rotation([None, None].into_iter()), Rotation::IDENTITY);
    assert_eq!(
        cfg.rotation([Some(3.0), Some(1.6), None].into_iter()).bin,
        8
    );
    assert_eq!(
        FeatureConfig::default().rotation([Some(1.6)].into_iter()),
        Rotation::IDENTITY
    );
}

#[test]
fn heading_windows_are_the_world_windows_rotated() {
    let recs = synthetic::arcs(MAP, 2, 3, 30.0, 10.0, 5);
    let (w, h) = (FeatureConfig::default(), heading());
    let (tw, th) = (prepared(&w, &recs), prepared(&h, &recs));
    let windows = tw.windows(&w, 3);
    assert_eq!(windows, th.windows(&h, 3));
    let (bw, bh) = (
        tw.batch(&w, 0, &windows).unwrap(),
        th.batch(&h, 0, &windows).unwrap(),
    );
    let (to, tp) = (w.obs_steps, w.pred_steps);
    let id = w.interaction_dim();
    let close = |a: (f64, f64), b: (f32, f32)| {
        assert!(
            (a.0 - b.0 as f64).abs() < 1e-5 && (a.1 - b.1 as f64).abs() < 1e-5,
            "{a:?} vs {b:?}"
        )
    };
    let mut turned = 0;
    for (i, rot) in bh.rotations.iter().enumerate() {
        assert!(bw.rotations[i].is_identity());
        turned += usize::from(!rot.is_identity());
        // The last observed velocity points along +x, within half a heading bin.
        let last = (i * to + to - 1) * 2;
        let (vx, vy) = (bh.vel[last], bh.vel[last + 1]);
        assert!(vx > 0.0 && (vy / vx).atan().abs() <= std::f32::consts::PI / 32.0 + 1e-4);
        for s in 0..to {
            let v = (i * to + s) * 2;
            close(
                rot.to_world(bh.vel[v] as f64, bh.vel[v + 1] as f64),
                (bw.vel[v], bw.vel[v + 1]),
            );
            for k in 0..tp {
                let g = ((i * to + s) * tp + k) * 2;
                close(
                    rot.to_world(bh.target[g] as f64, bh.target[g + 1] as f64),
                    (bw.target[g], bw.target[g + 1]),
                );
            }
            let b = (i * to + s) * id;
            for p in 0..2 * w.neighbours {
                let j = b + 2 * p;
                close(
                    rot.to_world(bh.inter[j] as f64, bh.inter[j + 1] as f64),
                    (bw.inter[j], bw.inter[j + 1]),
                );
            }
            // Masks are not rotated.
            let m = b + 4 * w.neighbours;
            assert_eq!(bh.inter[m..b + id], bw.inter[m..b + id]);
        }
    }
    assert!(turned > windows.len() / 2, "{turned} of {}", windows.len());
}

#[test]
fn a_heading_patch_shows_what_lies_ahead() {
    let map = load_shipped(MAP, None).unwrap();
    let b = map.bounds();
    // A vessel 3 m south of the northern edge, bound north: beyond the edge counts as occupied.
    let at = Vec2::new((b.min.x + b.max.x) / 2.0, b.max.y - 3.0);
    let (cells, size) = (60, 14.0);
    let (mut world, mut ahead) = (Vec::new(), Vec::new());
    features::patch(&map, at, &Rotation::IDENTITY, cells, size, &mut world);
    features::patch(
        &map,
        at,
        &Rotation::quantised(std::f64::consts::FRAC_PI_2, 32),
        cells,
        size,
        &mut ahead,
    );
    let occupied = |p: &[f32], r: usize, c: usize| p[r * cells + c] > 0.5;
    // World image: the top rows (north) are land; heading image: the right columns (ahead).
    assert!((0..cells).all(|c| occupied(&world, 0, c)));
    assert!((0..cells).all(|c| !occupied(&world, cells - 1, c)));
    assert!((0..cells).all(|r| occupied(&ahead, r, cells - 1)));
    assert!((0..cells).all(|r| !occupied(&ahead, r, 0)));
    // The heading image is the world image turned a quarter clockwise, up to cell edges: its
    // row r, column c is the world's row P − 1 − c, column r.
    let agree = (0..cells)
        .flat_map(|r| (0..cells).map(move |c| (r, c)))
        .filter(|&(r, c)| occupied(&ahead, r, c) == occupied(&world, cells - 1 - c, r))
        .count();
    assert!(agree * 100 >= cells * cells * 98, "{agree}");
}

/// The inputs the predictor builds from a live scene equal the training window ending at the
/// same instant, in both frames and with both velocity sources (the same velocities, neighbours,
/// patches and rotation).
#[test]
fn inference_inputs_equal_training_windows_in_both_frames() {
    let recs = synthetic::arcs(MAP, 1, 3, 30.0, 10.0, 9);
    for (frame, velocity) in [
        (Frame::World, VelocitySource::Difference),
        (Frame::Heading, VelocitySource::Difference),
        (Frame::Heading, VelocitySource::Recorded),
        (Frame::World, VelocitySource::Recorded),
    ] {
        let cfg = TrainingConfig {
            max_steps: 2,
            features: FeatureConfig {
                frame,
                velocity,
                ..Default::default()
            },
            ..TrainingConfig::smoke()
        };
        let tmp = tempfile::tempdir().unwrap();
        let data = TrainingData {
            train: data::tracks_from_records(&recs, &cfg.features, None).unwrap(),
            validation: data::tracks_from_records(&recs, &cfg.features, None).unwrap(),
            maps: maps(),
        };
        training::train(tmp.path(), data, &cfg, &mut |_| {}).unwrap();
        let p = LbmPredictor::load(tmp.path()).unwrap();
        let fc = &cfg.features;
        let mut tracks = data::tracks_from_records(&recs, fc, None).unwrap();
        tracks.compute_features(fc, &p.normalisation);
        let windows = tracks.windows(fc, 1);
        tracks
            .embed(
                p.encoder(),
                &maps(),
                fc,
                cfg.model.autoencoder.embedding,
                &windows,
                p.device(),
            )
            .unwrap();
        // The scene: every vessel's recorded states up to the end of window `w`.
        let w = windows[windows.len() / 2];
        let t_end = (tracks.tracks[w.track as usize].track.k0 + w.end as i64) as f64 * fc.dt_s;
        let agents: Vec<AgentHistory> = (0..3u32)
            .map(|id| AgentHistory {
                id,
                states: recs
                    .iter()
                    .filter(|r| r.vessel_id == id && r.timestamp <= t_end + 1e-9)
                    .map(|r| {
                        (
                            r.timestamp,
                            VesselState {
                                x: r.x,
                                y: r.y,
                                heading: r.heading,
                                vx: r.vx,
                                vy: r.vy,
                                yaw_rate: r.yaw_rate,
                            },
                        )
                    })
                    .collect(),
            })
            .collect();
        let map = load_shipped(MAP, None).unwrap();
        let scene = PredictionScene {
            map: &map,
            agents: &agents,
        };
        let agent = tracks.tracks[w.track as usize].vessel_id as usize;
        let inp = p.agent_inputs(&scene, agent).unwrap();
        let b = tracks.batch(fc, 0, &[w]).unwrap();
        assert_eq!(inp.rotation, b.rotations[0], "{frame:?}");
        if frame == Frame::Heading {
            assert!(!inp.rotation.is_identity());
        }
        for (a, e) in inp.vel.iter().zip(&b.vel) {
            assert!((a - e).abs() < 1e-4, "{frame:?}: {a} vs {e}");
        }
        for (a, e) in inp.inter.iter().zip(&b.inter) {
            assert!((a - e).abs() < 1e-4, "{frame:?}: {a} vs {e}");
        }
        // What the last observed velocity is: the recorded one at the window's end, or the
        // difference of the last two grid positions.
        let track = &tracks.tracks[w.track as usize];
        let now = agents[agent].states.last().unwrap().1.velocity();
        let e = w.end as usize;
        let diff = (track.track.positions[e] - track.track.positions[e - 1]) * (1.0 / fc.dt_s);
        let expect = match velocity {
            VelocitySource::Recorded => now,
            VelocitySource::Difference => diff,
        };
        let n = inp.vel.len();
        let scale = p.normalisation.velocity_scale_mps;
        let (x, y) = inp
            .rotation
            .to_world(inp.vel[n - 2] as f64 * scale, inp.vel[n - 1] as f64 * scale);
        assert!(
            (x - expect.x).abs() < 1e-4 && (y - expect.y).abs() < 1e-4,
            "{velocity:?}: ({x}, {y}) vs {expect:?}"
        );
        assert!(
            (now - diff).norm() > 1e-3,
            "the two sources differ on an arc"
        );
        let first = w.end as usize + 1 - fc.obs_steps;
        for (s, c) in inp.cells.iter().enumerate() {
            assert_eq!(
                *c,
                features::patch_cell(track.track.positions[first + s], fc)
            );
        }
        // The heading-frame forecast comes back in world axes, finite.
        let d = p.predict_many(&scene, &[agent]).unwrap();
        assert_eq!(d[0].positions.len(), fc.pred_steps);
        assert!(d[0].positions.iter().all(|q| q.is_finite()));
    }
}

#[test]
fn a_model_folder_names_its_frame_and_old_folders_are_world_frame() {
    let old: FeatureConfig = serde_json::from_str(r#"{"dt_s": 0.4}"#).unwrap();
    assert_eq!(old.frame, Frame::World);
    let h: FeatureConfig = serde_json::from_str(r#"{"frame": "heading"}"#).unwrap();
    assert_eq!(h.frame, Frame::Heading);
    assert!(serde_json::from_str::<FeatureConfig>(r#"{"frame": "compass"}"#).is_err());
    let bad = FeatureConfig {
        heading_bins: 0,
        ..heading()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("heading_bins")
    );
}
