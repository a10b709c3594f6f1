//! The predictor end to end on synthetic arcs in the open-crossing map: windows, shapes, loss,
//! overfitting, training determinism and resume, save/load, inference, evaluation, bad folders.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use burn::tensor::{Device, Tensor, TensorData};
use gracht_predict::config::{self, TrainingConfig};
use gracht_predict::data::{self, Tracks};
use gracht_predict::features::FeatureConfig;
use gracht_predict::model::{Init, Lbm, MapAutoencoder, ModelConfig};
use gracht_predict::model_folder;
use gracht_predict::training::{self, TrainingData};
use gracht_predict::{LbmPredictor, loss, metrics, synthetic};
use gracht_world::predict::{AgentHistory, PredictionScene, Predictor};
use gracht_world::{Map, VesselState, load_shipped};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

const MAP: &str = "open-crossing";

fn maps() -> BTreeMap<String, Arc<Map>> {
    let mut m = BTreeMap::new();
    m.insert(MAP.to_string(), Arc::new(load_shipped(MAP, None).unwrap()));
    m
}

fn smoke_cfg(steps: usize) -> TrainingConfig {
    TrainingConfig {
        max_steps: steps,
        eval_every: 10,
        checkpoint_every: 10,
        ..TrainingConfig::smoke()
    }
}

fn smoke_data(cfg: &TrainingConfig) -> TrainingData {
    let recs = synthetic::arcs(MAP, 8, 3, 30.0, 10.0, 3);
    TrainingData {
        train: data::tracks_from_records(&recs, &cfg.features, Some(&[0, 1, 2, 3, 4, 5])).unwrap(),
        validation: data::tracks_from_records(&recs, &cfg.features, Some(&[6, 7])).unwrap(),
        maps: maps(),
    }
}

fn prepared(cfg: &FeatureConfig, hz: f64) -> Tracks {
    let recs = synthetic::arcs(MAP, 2, 3, 30.0, hz, 11);
    let mut t = data::tracks_from_records(&recs, cfg, None).unwrap();
    let norm = t.normalisation(cfg).unwrap();
    t.compute_features(cfg, &norm);
    t
}

#[test]
fn windows_from_1hz_equal_windows_from_10hz() {
    let cfg = FeatureConfig::default();
    let (a, b) = (prepared(&cfg, 10.0), prepared(&cfg, 1.0));
    assert_eq!(a.tracks.len(), 6);
    assert_eq!(a.tracks.len(), b.tracks.len());
    let (wa, wb) = (a.windows(&cfg, 1), b.windows(&cfg, 1));
    assert!(!wa.is_empty());
    assert_eq!(wa, wb);
    for (ta, tb) in a.tracks.iter().zip(&b.tracks) {
        assert_eq!(ta.track.k0, tb.track.k0);
        assert_eq!(ta.track.len(), tb.track.len());
        for (pa, pb) in ta.track.positions.iter().zip(&tb.track.positions) {
            // Linear interpolation of a 1 Hz arc (radius ≥ 16 m) is within a few mm.
            assert!(pa.distance(*pb) < 0.02, "{pa:?} vs {pb:?}");
        }
        for (va, vb) in ta.vel.iter().zip(&tb.vel).skip(2) {
            assert!((va - vb).abs() < 0.05, "{va} vs {vb}");
        }
        for (ia, ib) in ta.inter.iter().zip(&tb.inter) {
            assert!((ia - ib).abs() < 0.05, "{ia} vs {ib}");
        }
    }
    // Targets of a window are its next T_H velocities.
    let batch = a.batch(&cfg, 0, &wa[..2]).unwrap();
    assert_eq!(batch.vel.len(), 2 * 14 * 2);
    assert_eq!(batch.target.len(), 2 * 14 * 24 * 2);
    assert_eq!(batch.inter.len(), 2 * 14 * 15);
    let t = &a.tracks[wa[0].track as usize];
    let e = wa[0].end as usize;
    assert_eq!(batch.vel[13 * 2], t.vel[2 * e]);
    assert_eq!(batch.target[(13 * 24) * 2], t.vel[2 * (e + 1)]);
}

#[test]
fn nll_matches_a_hand_computation() {
    let d = Device::flex();
    let mean = Tensor::<4>::from_data(TensorData::new(vec![0.5f32, -1.0], [1, 1, 1, 2]), &d);
    let ls = Tensor::<4>::from_data(TensorData::new(vec![0.2f32, -0.3], [1, 1, 1, 2]), &d);
    let y = Tensor::<4>::from_data(TensorData::new(vec![1.0f32, 0.0], [1, 1, 1, 2]), &d);
    let got = loss::gaussian_nll(mean, ls, y).into_scalar::<f32>() as f64;
    let half_ln_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
    let term = |y: f64, m: f64, ls: f64| {
        let s: f64 = ls.exp();
        0.5 * ((y - m) / s).powi(2) + ls + half_ln_2pi
    };
    let want = term(1.0, 0.5, 0.2) + term(0.0, -1.0, -0.3);
    assert!((got - want).abs() < 1e-5, "{got} vs {want}");
}

use gracht_predict::bench::inputs as random_inputs;

#[test]
fn forward_shapes_and_bit_identical_save_load() {
    let d = Device::flex();
    let fc = FeatureConfig::default();
    let mc = ModelConfig::paper();
    let model = Lbm::new(&mut Init::new(5, &d), &mc, &fc);
    let [v, e, i] = random_inputs(3, &fc, 64, &d);
    let out = model.forward(v.clone(), e.clone(), i.clone(), None);
    assert_eq!(out.mean.dims(), [3, 14, 24, 2]);
    assert_eq!(out.log_sigma.dims(), [3, 14, 24, 2]);
    assert_eq!(out.kl.dims(), [3, 14]);

    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("m.safetensors");
    model_folder::save_module(&model, &p).unwrap();
    let loaded = model_folder::load_module(Lbm::new(&mut Init::new(99, &d), &mc, &fc), &p).unwrap();
    let out2 = loaded.forward(v, e, i, None);
    let a: Vec<f32> = out.mean.into_data().iter::<f32>().collect();
    let b: Vec<f32> = out2.mean.into_data().iter::<f32>().collect();
    assert_eq!(
        a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );

    // Weights of another width do not load, and the error names the file and the tensor.
    let other = ModelConfig {
        vrnn_hidden: 128,
        ..ModelConfig::paper()
    };
    let err = model_folder::load_module(Lbm::new(&mut Init::new(1, &d), &other, &fc), &p)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("m.safetensors") && err.contains("do not match"),
        "{err}"
    );
}

#[test]
fn overfits_one_tiny_batch() {
    use burn::optim::{GradientsParams, RmsPropConfig};
    let d = training::training_device();
    let fc = FeatureConfig::default();
    let mc = ModelConfig::tiny();
    let e = mc.autoencoder.embedding;
    let mut model = Lbm::new(&mut Init::new(2, &d), &mc, &fc);
    let [v, emb, i] = random_inputs(4, &fc, e, &d);
    let tgt: Vec<f32> = (0..4 * 14 * 24 * 2)
        .map(|k| ((k % 7) as f32 - 3.0) * 0.3)
        .collect();
    let tgt = Tensor::<4>::from_data(TensorData::new(tgt, [4, 14, 24, 2]), &d);
    let mut optim = RmsPropConfig::new()
        .with_alpha(0.9)
        .with_momentum(0.0)
        .init();
    let mut first = None;
    let mut last = 0.0;
    for _ in 0..150 {
        let out = model.forward(v.clone(), emb.clone(), i.clone(), None);
        let l = loss::loss(out, tgt.clone(), 0.0, 0.0, &model, true);
        last = l.nll.clone().into_scalar::<f32>() as f64;
        first.get_or_insert(last);
        let mut g = GradientsParams::from_grads(l.total.backward(), &model);
        training::clip_global_norm(&model, &mut g, 1.0);
        model = optim.step(1e-2, model, g);
    }
    let first = first.unwrap();
    assert!(last < first - 1.0, "NLL {first} → {last}");
}

#[test]
fn training_is_deterministic_resumable_and_loads_as_a_predictor() {
    let cfg = smoke_cfg(20);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let ra = training::train(&a, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    assert_eq!(ra.steps, 20);
    // The resolved config is written next to the weights.
    let written: TrainingConfig =
        serde_json::from_str(&std::fs::read_to_string(a.join("config.json")).unwrap()).unwrap();
    assert_eq!(written, cfg);

    // The same seed gives the same curve; a run stopped at step 10 and resumed with a higher
    // step limit continues it.
    let half = smoke_cfg(10);
    assert_eq!(
        training::train(&b, smoke_data(&half), &half, &mut |_| {})
            .unwrap()
            .steps,
        10
    );
    let rb = training::train(&b, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    assert_eq!(rb.resumed_from, Some(10));
    // Another configuration in the same folder is refused, naming the file.
    let other = TrainingConfig {
        seed: 2,
        ..cfg.clone()
    };
    let err = training::train(&b, smoke_data(&other), &other, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("config.json"), "{err}");
    let (ca, cb) = (
        training::read_curve(&a).unwrap(),
        training::read_curve(&b).unwrap(),
    );
    assert_eq!(ca.len(), 20);
    assert_eq!(ca, cb);
    let c = tmp.path().join("c");
    training::train(&c, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    assert_eq!(ca, training::read_curve(&c).unwrap());

    // Loaded twice: the same forecasts, bit for bit; through the Predictor trait.
    let p1 = LbmPredictor::load(&a).unwrap();
    let p2 = LbmPredictor::load(&a).unwrap();
    let map = load_shipped(MAP, None).unwrap();
    let hist = |id: u32, x0: f64, vy: f64| AgentHistory {
        id,
        states: (0..60)
            .map(|k| {
                let t = k as f64 * 0.1;
                (
                    t,
                    VesselState {
                        x: x0 + 1.2 * t,
                        y: 20.0 + vy * t,
                        heading: 0.0,
                        vx: 1.2,
                        vy,
                        yaw_rate: 0.0,
                    },
                )
            })
            .collect(),
    };
    let agents = [
        hist(1, 10.0, 0.0),
        hist(2, 30.0, 0.3),
        hist(3, 20.0, -0.2),
        hist(4, 25.0, 0.1),
    ];
    let scene = PredictionScene {
        map: &map,
        agents: &agents,
    };
    let f1 = p1.predict(&scene, 0, 9.6).unwrap();
    let f2 = p2.predict(&scene, 0, 9.6).unwrap();
    assert_eq!(f1.positions.len(), 24);
    assert_eq!(f1, f2);
    assert!(f1.positions.iter().all(|p| p.is_finite()));
    // Batched = one by one.
    let many = p1.predict_many(&scene, &[0, 1, 2, 3]).unwrap();
    for (i, d) in many.iter().enumerate() {
        let one = p1.predict_many(&scene, &[i]).unwrap();
        for (a, b) in d.positions.iter().zip(&one[0].positions) {
            assert!(a.distance(*b) < 1e-4);
        }
    }
    assert!(p1.predict(&scene, 9, 9.6).is_err());
    // Through the trait, a scene at once: the batched forecasts; a bad agent fails alone.
    let scene_fc = p1.predict_scene(&scene, &[0, 1, 9, 3], 9.6);
    assert_eq!(scene_fc.len(), 4);
    assert!(scene_fc[2].is_err());
    for i in [0usize, 1, 3] {
        let f = scene_fc[i].as_ref().unwrap();
        let one = p1.predict(&scene, i, 9.6).unwrap();
        assert_eq!(f.positions.len(), one.positions.len());
        for (a, b) in f.positions.iter().zip(&one.positions) {
            assert!(a.distance(*b) < 1e-4);
        }
    }

    // Evaluation: per-step errors for LBM and CVM on the same windows.
    let recs = synthetic::arcs(MAP, 8, 3, 30.0, 10.0, 3);
    let ev = metrics::evaluate(&p1, &recs, &maps(), Some(&[6, 7]), 4).unwrap();
    assert_eq!(ev.len(), 1);
    assert_eq!(ev[0].lbm.mean.len(), 24);
    assert!(ev[0].windows > 0);
    // The CVM on arcs with the true velocity: small but not zero error, growing with the step.
    assert!(ev[0].cvm.mean[23] > ev[0].cvm.mean[0]);
    assert!(metrics::table_md(&ev).contains(MAP));
}

#[test]
fn bad_model_folders_give_errors_naming_the_file() {
    let cfg = smoke_cfg(2);
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good");
    training::train(&good, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    assert!(LbmPredictor::load(&good).is_ok());

    let copy = |name: &str| {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        for f in [
            "config.json",
            "normalisation.json",
            "encoder.safetensors",
            "model.safetensors",
            "SHA256SUMS",
        ] {
            std::fs::copy(good.join(f), d.join(f)).unwrap();
        }
        d
    };
    let msg = |d: &Path| LbmPredictor::load(d).unwrap_err().to_string();
    // What the checksums stop: a file changed after the model was written, even by one bit.
    let d = copy("flipped-bit");
    let mut bytes = std::fs::read(d.join("model.safetensors")).unwrap();
    let last = bytes.len() - 3;
    bytes[last] ^= 0x40;
    std::fs::write(d.join("model.safetensors"), &bytes).unwrap();
    let m = msg(&d);
    assert!(
        m.contains("model.safetensors") && m.contains("changed or damaged"),
        "{m}"
    );
    let d = copy("no-checksums");
    std::fs::remove_file(d.join("SHA256SUMS")).unwrap();
    let m = msg(&d);
    assert!(
        m.contains("SHA256SUMS") && m.contains("predictor seal"),
        "{m}"
    );
    // Past the checksums (re-sealed, as a user who vouches for the files would), the contents
    // are checked too: a weight that is not finite, a normalisation no boat has, sizes that
    // would allocate gigabytes.
    let sealed = |name: &str, file: &str, bytes: &[u8]| {
        let d = copy(name);
        std::fs::write(d.join(file), bytes).unwrap();
        gracht_predict::checksums::seal(&d).unwrap();
        msg(&d)
    };
    let mut nan = std::fs::read(good.join("model.safetensors")).unwrap();
    let n = nan.len();
    nan[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
    let m = sealed("nan-weight", "model.safetensors", &nan);
    assert!(
        m.contains("model.safetensors") && m.contains("not finite"),
        "{m}"
    );
    let m = sealed(
        "absurd-normalisation",
        "normalisation.json",
        br#"{"velocity_scale_mps": 1e308}"#,
    );
    assert!(
        m.contains("normalisation.json") && m.contains("velocity_scale_mps must be between"),
        "{m}"
    );
    for (key, value) in [
        ("neighbours", 100_000_000u64),
        ("pred_steps", 1_000_000_000),
        ("patch_cells", 40_004),
    ] {
        let mut c: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(good.join("config.json")).unwrap())
                .unwrap();
        c["features"][key] = serde_json::json!(value);
        let m = sealed(
            &format!("huge-{key}"),
            "config.json",
            serde_json::to_string(&c).unwrap().as_bytes(),
        );
        assert!(
            m.contains("config.json") && m.contains(&format!("features.{key}")),
            "{m}"
        );
    }

    assert!(msg(&tmp.path().join("nowhere")).contains("nowhere"));
    for f in [
        "config.json",
        "normalisation.json",
        "encoder.safetensors",
        "model.safetensors",
    ] {
        let d = copy(&format!("missing-{f}"));
        std::fs::remove_file(d.join(f)).unwrap();
        let m = msg(&d);
        assert!(m.contains(f) && m.contains("missing"), "{m}");
    }
    let d = copy("garbage-weights");
    std::fs::write(d.join("model.safetensors"), b"not safetensors").unwrap();
    gracht_predict::checksums::seal(&d).unwrap();
    assert!(msg(&d).contains("model.safetensors"));
    let d = copy("bad-json");
    std::fs::write(d.join("config.json"), b"{ nope").unwrap();
    gracht_predict::checksums::seal(&d).unwrap();
    assert!(msg(&d).contains("config.json"));
    // A config that does not match the weights (another width).
    let d = copy("wrong-width");
    let mut other = cfg.clone();
    other.model.vrnn_hidden = 24;
    std::fs::write(
        d.join("config.json"),
        serde_json::to_string(&other).unwrap(),
    )
    .unwrap();
    gracht_predict::checksums::seal(&d).unwrap();
    let m = msg(&d);
    assert!(
        m.contains("model.safetensors") && m.contains("do not match"),
        "{m}"
    );
    // Encoder weights in the model's place.
    let d = copy("swapped");
    std::fs::copy(d.join("encoder.safetensors"), d.join("model.safetensors")).unwrap();
    gracht_predict::checksums::seal(&d).unwrap();
    assert!(msg(&d).contains("model.safetensors"));
}

#[test]
fn the_plain_rust_forward_matches_burn() {
    let d = Device::flex();
    let fc = FeatureConfig::default();
    for mc in [
        ModelConfig::default(),
        ModelConfig::compact(),
        ModelConfig::tiny(),
        ModelConfig {
            residual_velocity: true,
            ..ModelConfig::tiny()
        },
    ] {
        let model = Lbm::new(&mut Init::new(8, &d), &mc, &fc);
        let e = mc.autoencoder.embedding;
        let [v, emb, i] = random_inputs(3, &fc, e, &d);
        let flat = |t: &Tensor<3>| -> Vec<f32> { t.to_data().iter::<f32>().collect() };
        let fast = gracht_predict::fast::FastLbm::new(&model).forward(
            3,
            14,
            &flat(&v),
            &flat(&emb),
            &flat(&i),
        );
        let out = model.forward(v, emb, i, None);
        let mean: Vec<f32> = out
            .mean
            .narrow(1, 13, 1)
            .into_data()
            .iter::<f32>()
            .collect();
        let ls: Vec<f32> = out
            .log_sigma
            .narrow(1, 13, 1)
            .into_data()
            .iter::<f32>()
            .collect();
        assert_eq!(fast.len(), 3 * 24 * 4);
        for j in 0..3 * 24 {
            for q in 0..2 {
                assert!((fast[j * 4 + q] - mean[j * 2 + q]).abs() < 1e-4, "{mc:?}");
                assert!((fast[j * 4 + 2 + q] - ls[j * 2 + q]).abs() < 1e-4, "{mc:?}");
            }
        }
    }
}

/// A damaged weight is NaN in both forward passes (the plain-Rust ReLU and the encoder's
/// open-water shortcut used to turn it into numbers): the two paths never disagree on whether a
/// forecast is a number.
#[test]
fn a_poisoned_model_is_nan_in_both_forward_passes() {
    use burn::module::Param;
    let d = Device::flex();
    let fc = FeatureConfig::default();
    let mc = ModelConfig::tiny();
    let poison = |w: Tensor<2>| -> Tensor<2> {
        let dims = w.dims();
        let mut v: Vec<f32> = w.into_data().iter::<f32>().collect();
        v[0] = f32::NAN;
        Tensor::from_data(TensorData::new(v, dims), &d)
    };
    let mut model = Lbm::new(&mut Init::new(8, &d), &mc, &fc);
    model.phi_x.weight = Param::from_tensor(poison(model.phi_x.weight.val()));
    let [v, emb, i] = random_inputs(2, &fc, mc.autoencoder.embedding, &d);
    let flat = |t: &Tensor<3>| -> Vec<f32> { t.to_data().iter::<f32>().collect() };
    let fast = gracht_predict::fast::FastLbm::new(&model).forward(
        2,
        fc.obs_steps,
        &flat(&v),
        &flat(&emb),
        &flat(&i),
    );
    let slow: Vec<f32> = model
        .forward(v, emb, i, None)
        .mean
        .narrow(1, fc.obs_steps - 1, 1)
        .into_data()
        .iter::<f32>()
        .collect();
    assert!(slow.iter().all(|x| x.is_nan()), "burn: {:?}", &slow[..4]);
    for j in 0..slow.len() / 2 {
        for q in 0..2 {
            assert!(
                fast[j * 4 + q].is_nan(),
                "plain Rust, value {j}: {}",
                fast[j * 4 + q]
            );
        }
    }
    // The encoder on open water (all-zero patches), a convolution weight poisoned.
    let mut enc =
        MapAutoencoder::new(&mut Init::new(3, &d), &ModelConfig::tiny().autoencoder, 20).encoder;
    let w = enc.conv1.weight.val();
    let dims = w.dims();
    let mut vals: Vec<f32> = w.into_data().iter::<f32>().collect();
    vals[0] = f32::NAN;
    enc.conv1.weight = Param::from_tensor(Tensor::from_data(TensorData::new(vals, dims), &d));
    let water = vec![0.0f32; 2 * 400];
    let fast = gracht_predict::fast::FastEncoder::new(&enc).forward(&water, 20);
    let slow = data::embed_patches(&enc, &water, 20, &d);
    assert_eq!(fast.len(), slow.len());
    for (a, b) in fast.iter().zip(&slow) {
        assert_eq!(a.is_nan(), b.is_nan(), "{a} vs {b}");
    }
    assert!(slow.iter().any(|x| x.is_nan()));
}

#[test]
fn the_residual_head_is_the_observed_velocity_plus_the_plain_head() {
    // Same weights, with and without the residual: the difference of the mean forecasts is the
    // velocity of each observed step, for every future step.
    let d = Device::flex();
    let fc = FeatureConfig::default();
    let plain = ModelConfig::tiny();
    let residual = ModelConfig {
        residual_velocity: true,
        ..plain.clone()
    };
    let a = Lbm::new(&mut Init::new(8, &d), &plain, &fc);
    let b = Lbm::new(&mut Init::new(8, &d), &residual, &fc);
    let [v, emb, i] = random_inputs(2, &fc, plain.autoencoder.embedding, &d);
    let vel: Vec<f32> = v.to_data().iter::<f32>().collect();
    let flat = |t: Tensor<4>| -> Vec<f32> { t.into_data().iter::<f32>().collect() };
    let ma = flat(a.forward(v.clone(), emb.clone(), i.clone(), None).mean);
    let mb = flat(b.forward(v, emb, i, None).mean);
    let (t, th) = (fc.obs_steps, fc.pred_steps);
    for r in 0..2 {
        for s in 0..t {
            for k in 0..th {
                for q in 0..2 {
                    let at = ((r * t + s) * th + k) * 2 + q;
                    let want = vel[(r * t + s) * 2 + q];
                    assert!((mb[at] - ma[at] - want).abs() < 1e-5, "{r} {s} {k} {q}");
                }
            }
        }
    }
}

#[test]
fn the_shipped_model_loads_and_forecasts() {
    let p = gracht_predict::shipped::load().unwrap();
    assert_eq!(p.dir, Path::new(gracht_predict::shipped::DIR));
    let map = load_shipped("prinsengracht", None).unwrap();
    let agents = [AgentHistory {
        id: 1,
        states: (0..60)
            .map(|k| {
                let t = k as f64 * 0.1;
                let c = map.regions[0].bounds.center();
                let (x, y) = (c.x, c.y);
                (
                    t,
                    VesselState {
                        x: x + 1.0 * t,
                        y,
                        heading: 0.0,
                        vx: 1.0,
                        vy: 0.0,
                        yaw_rate: 0.0,
                    },
                )
            })
            .collect(),
    }];
    let scene = PredictionScene {
        map: &map,
        agents: &agents,
    };
    let f = p.predict(&scene, 0, 9.6).unwrap();
    assert_eq!(f.positions.len(), 24);
    assert!(f.positions.iter().all(|q| q.is_finite()));
}

/// The plain-Rust map encoder of inference agrees with burn's on real patches (the shipped
/// encoder on patches of every shipped map, world and heading frames) and on random ones.
#[test]
fn the_plain_rust_encoder_matches_burn() {
    use gracht_predict::features::{self, Rotation};
    let d = Device::flex();
    let p = gracht_predict::shipped::load().unwrap();
    let fc = &p.config.features;
    let mut patches = Vec::new();
    let mut buf = Vec::new();
    for name in gracht_world::shipped_names() {
        let map = load_shipped(name, None).unwrap();
        let b = map.bounds();
        for k in 0..6 {
            let f = k as f64 / 6.0;
            let at = gracht_world::Vec2::new(
                b.min.x + f * (b.max.x - b.min.x),
                b.min.y + (1.0 - f) * (b.max.y - b.min.y),
            );
            let rot = Rotation::quantised(k as f64, 32);
            features::patch(&map, at, &rot, fc.patch_cells, fc.patch_size_m, &mut buf);
            patches.extend_from_slice(&buf);
        }
    }
    let fast =
        gracht_predict::fast::FastEncoder::new(p.encoder()).forward(&patches, fc.patch_cells);
    let slow = data::embed_patches(p.encoder(), &patches, fc.patch_cells, &d);
    assert_eq!(fast.len(), slow.len());
    for (a, b) in fast.iter().zip(&slow) {
        assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "{a} vs {b}");
    }
    // Grey patches (no zero to skip) through a freshly initialised tiny encoder.
    let tiny =
        MapAutoencoder::new(&mut Init::new(3, &d), &ModelConfig::tiny().autoencoder, 20).encoder;
    let grey: Vec<f32> = (0..4 * 400)
        .map(|i| ((i * 7919) % 101) as f32 / 100.0)
        .collect();
    let fast = gracht_predict::fast::FastEncoder::new(&tiny).forward(&grey, 20);
    let slow = data::embed_patches(&tiny, &grey, 20, &d);
    for (a, b) in fast.iter().zip(&slow) {
        assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "{a} vs {b}");
    }
}

#[test]
fn fine_tuning_starts_from_the_model_it_names() {
    let cfg = smoke_cfg(10);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    training::train(&a, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    let init = model_folder::InitModel::load(&a).unwrap();
    let tuned = TrainingConfig {
        seed: 9,
        fine_tuned_from: Some(config::FineTunedFrom {
            weights_id: init.weights_id(),
        }),
        ..smoke_cfg(0)
    };
    // No step: the starting weights, encoder and normalisation, byte for byte.
    training::train_from(&b, smoke_data(&tuned), &tuned, Some(&init), &mut |_| {}).unwrap();
    assert!(
        std::fs::read(a.join("encoder.safetensors")).unwrap()
            == std::fs::read(b.join("encoder.safetensors")).unwrap(),
        "encoder.safetensors differs"
    );
    let norm = |d: &Path| -> data::Normalisation {
        serde_json::from_str(&std::fs::read_to_string(d.join("normalisation.json")).unwrap())
            .unwrap()
    };
    assert_eq!(norm(&a), norm(&b));
    // The same weights (the file's metadata may be ordered differently): the same forecasts,
    // bit for bit.
    let scene_agents = [AgentHistory {
        id: 1,
        states: (0..60)
            .map(|k| {
                let t = k as f64 * 0.1;
                (
                    t,
                    VesselState {
                        x: 10.0 + 1.2 * t,
                        y: 20.0 + 0.2 * t,
                        heading: 0.0,
                        vx: 1.2,
                        vy: 0.2,
                        yaw_rate: 0.0,
                    },
                )
            })
            .collect(),
    }];
    let map = load_shipped(MAP, None).unwrap();
    let scene = PredictionScene {
        map: &map,
        agents: &scene_agents,
    };
    let forecast = |d: &Path| {
        LbmPredictor::load(d)
            .unwrap()
            .predict(&scene, 0, 9.6)
            .unwrap()
    };
    assert_eq!(forecast(&a), forecast(&b));
    let written: TrainingConfig =
        serde_json::from_str(&std::fs::read_to_string(b.join("config.json")).unwrap()).unwrap();
    assert_eq!(written.fine_tuned_from, tuned.fine_tuned_from);
    // Ten steps on: other weights, the same encoder.
    let more = TrainingConfig {
        max_steps: 10,
        ..tuned.clone()
    };
    training::train_from(&c, smoke_data(&more), &more, Some(&init), &mut |_| {}).unwrap();
    assert_ne!(forecast(&a), forecast(&c));
    assert!(
        std::fs::read(a.join("encoder.safetensors")).unwrap()
            == std::fs::read(c.join("encoder.safetensors")).unwrap()
    );
    // Another model's id, other features or no id at all are refused.
    let d = tmp.path().join("d");
    let wrong_id = TrainingConfig {
        fine_tuned_from: Some(config::FineTunedFrom {
            weights_id: "0000".into(),
        }),
        ..tuned.clone()
    };
    let err = training::train_from(
        &d,
        smoke_data(&wrong_id),
        &wrong_id,
        Some(&init),
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("weights id"), "{err}");
    let mut other_features = tuned.clone();
    other_features.features.patch_size_m = 20.0;
    let err = training::train_from(
        &d,
        smoke_data(&other_features),
        &other_features,
        Some(&init),
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("features"), "{err}");
    let err = training::train(&d, smoke_data(&tuned), &tuned, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("fine_tuned_from"), "{err}");
}

#[test]
fn map_weights_name_training_maps_and_early_stopping_can_watch_the_fde_ratio() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = TrainingConfig {
        balance_maps: true,
        map_weights: [("herengracht".to_string(), 2.0)].into_iter().collect(),
        ..smoke_cfg(5)
    };
    let err = training::train(&tmp.path().join("a"), smoke_data(&bad), &bad, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("map_weights.herengracht"), "{err}");
    let negative = TrainingConfig {
        map_weights: [(MAP.to_string(), -1.0)].into_iter().collect(),
        ..bad.clone()
    };
    assert!(negative.validate().is_err());
    let good = TrainingConfig {
        map_weights: [(MAP.to_string(), 2.0)].into_iter().collect(),
        validation_metric: config::ValidationMetric::WorstFdeRatio,
        ..bad
    };
    let dir = tmp.path().join("b");
    let r = training::train(&dir, smoke_data(&good), &good, &mut |_| {}).unwrap();
    assert_eq!(r.steps, 5);
    // What early stopping kept is the ratio (positive, finite), recorded in the curve.
    assert!(r.best_val_nll.is_finite() && r.best_val_nll > 0.0);
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert!(
        curve
            .lines()
            .next()
            .unwrap()
            .ends_with("val_worst_fde_ratio")
    );
}

/// Two identical trainings write identical model folders, byte for byte (burn's safetensors
/// metadata comes out in any order; gracht writes the header canonically), checksums included.
#[test]
fn identical_trainings_write_identical_bytes() {
    let cfg = smoke_cfg(2);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    training::train(&a, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    training::train(&b, smoke_data(&cfg), &cfg, &mut |_| {}).unwrap();
    for f in ["model.safetensors", "encoder.safetensors", "SHA256SUMS"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(LbmPredictor::load(&a).is_ok());
}
