//! Timings: ms per training step (batch of synthetic windows at the configured widths) and ms
//! per forecast (an ego's 3 neighbours, one forward pass), for `gracht bench predictor` and the
//! `bench` example. Run them inside a one-thread rayon pool to measure one core.

use crate::config::TrainingConfig;
use crate::data::Normalisation;
use crate::error::{PredictError, write_json};
use crate::features::FeatureConfig;
use crate::inference::LbmPredictor;
use crate::model::{Init, Lbm, MapAutoencoder, SequentialIds};
use crate::model_folder::{self, CONFIG_FILE, ENCODER_FILE, MODEL_FILE, NORMALISATION_FILE};
use crate::training;
use crate::{loss, synthetic};
use burn::module::Module;
use burn::optim::{GradientsParams, RmsPropConfig};
use burn::tensor::{Device, Tensor, TensorData};
use gracht_world::predict::{AgentHistory, PredictionScene};
use gracht_world::{Map, VesselState};
use std::path::Path;
use std::time::Instant;

/// Deterministic model inputs of batch `b` with map embeddings of size `e` (velocity,
/// embedding and interaction tensors), for timings and tests.
pub fn inputs(b: usize, fc: &FeatureConfig, e: usize, d: &Device) -> [Tensor<3>; 3] {
    let t = fc.obs_steps;
    let mk = |n: usize, k: usize| -> Vec<f32> {
        (0..n)
            .map(|i| ((i * 37 + k) % 17) as f32 / 17.0 - 0.5)
            .collect()
    };
    [
        Tensor::from_data(TensorData::new(mk(b * t * 2, 1), [b, t, 2]), d),
        Tensor::from_data(TensorData::new(mk(b * t * e, 2), [b, t, e]), d),
        Tensor::from_data(
            TensorData::new(
                mk(b * t * fc.interaction_dim(), 3),
                [b, t, fc.interaction_dim()],
            ),
            d,
        ),
    ]
}

/// Mean ms per training step (forward, loss, backward, clipping, RMSProp) at `cfg`'s widths and
/// batch size, after `warmup` untimed steps.
pub fn train_step_ms(cfg: &TrainingConfig, warmup: usize, steps: usize) -> f64 {
    let d = training::training_device();
    let fc = &cfg.features;
    let e = cfg.model.autoencoder.embedding;
    let b = cfg.batch_size;
    let mut model = Lbm::new(&mut Init::new(1, &d), &cfg.model, fc);
    let [v, emb, i] = inputs(b, fc, e, &d);
    let tgt = Tensor::<4>::zeros([b, fc.obs_steps, fc.pred_steps, 2], &d);
    let eps = Tensor::<3>::zeros([b, fc.obs_steps, cfg.model.latent], &d);
    let mut optim = RmsPropConfig::new()
        .with_alpha(cfg.rmsprop.alpha as f32)
        .with_momentum(cfg.rmsprop.momentum as f32)
        .init();
    let mut start = Instant::now();
    for s in 0..warmup + steps {
        if s == warmup {
            start = Instant::now();
        }
        let out = model.forward(v.clone(), emb.clone(), i.clone(), Some(eps.clone()));
        let l = loss::loss(out, tgt.clone(), 0.5, cfg.l2, &model, false);
        let _ = l.total.clone().into_scalar::<f32>();
        let mut g = GradientsParams::from_grads(l.total.backward(), &model);
        training::clip_global_norm(&model, &mut g, cfg.grad_clip_norm);
        model = optim.step(1e-4, model, g);
    }
    start.elapsed().as_secs_f64() * 1e3 / steps.max(1) as f64
}

/// Mean ms per pre-training step of the map autoencoder (batch `cfg.autoencoder_training`).
pub fn autoencoder_step_ms(cfg: &TrainingConfig, steps: usize) -> f64 {
    let d = training::training_device();
    let fc = &cfg.features;
    let b = cfg.autoencoder_training.batch_size;
    let mut ae = MapAutoencoder::new(
        &mut Init::new(1, &d),
        &cfg.model.autoencoder,
        fc.patch_cells,
    )
    .map(&mut SequentialIds::default());
    let x: Vec<f32> = (0..b * fc.patch_len())
        .map(|i| ((i / 7) % 2) as f32)
        .collect();
    let x = Tensor::<4>::from_data(
        TensorData::new(x, [b, 1, fc.patch_cells, fc.patch_cells]),
        &d,
    );
    let mut optim = RmsPropConfig::new()
        .with_alpha(0.9)
        .with_momentum(0.0)
        .init();
    let start = Instant::now();
    for _ in 0..steps {
        let mse = (ae.forward(x.clone()) - x.clone()).square().mean();
        let g = GradientsParams::from_grads(mse.backward(), &ae);
        ae = optim.step(1e-3, ae, g);
    }
    start.elapsed().as_secs_f64() * 1e3 / steps.max(1) as f64
}

/// Mean ms of one deterministic forward pass of `b` windows (inference path, no autodiff).
pub fn forward_ms(cfg: &TrainingConfig, b: usize, calls: usize) -> f64 {
    let d = Device::flex();
    let fc = &cfg.features;
    let model = Lbm::new(&mut Init::new(1, &d), &cfg.model, fc);
    let [v, emb, i] = inputs(b, fc, cfg.model.autoencoder.embedding, &d);
    let _ = model.forward(v.clone(), emb.clone(), i.clone(), None);
    let start = Instant::now();
    for _ in 0..calls {
        let out = model.forward(v.clone(), emb.clone(), i.clone(), None);
        let _ = out.mean.into_data();
    }
    start.elapsed().as_secs_f64() * 1e3 / calls.max(1) as f64
}

/// Writes a model folder with untrained weights (for timing and tests of the loading path).
pub fn write_untrained(dir: &Path, cfg: &TrainingConfig) -> Result<(), PredictError> {
    std::fs::create_dir_all(dir).map_err(|e| PredictError::io(dir, e))?;
    let d = Device::flex();
    let fc = &cfg.features;
    write_json(&dir.join(CONFIG_FILE), cfg)?;
    write_json(
        &dir.join(NORMALISATION_FILE),
        &Normalisation {
            velocity_scale_mps: 1.0,
        },
    )?;
    let ae = MapAutoencoder::new(
        &mut Init::new(1, &d),
        &cfg.model.autoencoder,
        fc.patch_cells,
    )
    .map(&mut SequentialIds::default());
    model_folder::save_module(&ae.encoder, &dir.join(ENCODER_FILE))?;
    let model = Lbm::new(&mut Init::new(2, &d), &cfg.model, fc);
    model_folder::save_module(&model, &dir.join(MODEL_FILE))?;
    crate::checksums::seal(dir)
}

/// Forecast timings on a moving 4-vessel scene (6 s of 10 Hz history, advanced 0.1 s per call).
#[derive(Clone, Debug, PartialEq)]
pub struct ForecastTiming {
    /// The ego's 3 neighbours in one forward pass, ms per call.
    pub batched_3_ms: f64,
    /// One vessel per call, ms.
    pub single_ms: f64,
    /// Of the batched call: building the 3 vessels' inputs (resampling, interaction vectors), ms.
    pub inputs_ms: f64,
    /// Of the batched call: the network alone (plain-Rust forward of 3 windows), ms.
    pub network_ms: f64,
    /// One map patch cut from the occupancy grid (in the model's frame, turned for a heading
    /// model), ms.
    pub patch_ms: f64,
    /// One patch through the map encoder (alone, as a cache miss does), ms.
    pub encode_ms: f64,
}

/// Times `predictor` on synthetic arcs in `map` (the embedding cache warm after `warmup` calls).
pub fn forecast_ms(
    predictor: &LbmPredictor,
    map: &Map,
    warmup: usize,
    calls: usize,
) -> Result<ForecastTiming, PredictError> {
    let recs = synthetic::arcs(
        &map.name,
        1,
        4,
        6.0 + (warmup + calls) as f64 * 0.2,
        10.0,
        5,
    );
    let mut by_vessel: std::collections::BTreeMap<u32, Vec<(f64, VesselState)>> =
        Default::default();
    for r in &recs {
        by_vessel
            .entry(r.vessel_id)
            .or_default()
            .push((r.timestamp, r.state()));
    }
    let tracks: Vec<(u32, Vec<(f64, VesselState)>)> = by_vessel.into_iter().collect();
    let scene_at = |c: usize| -> Vec<AgentHistory> {
        tracks
            .iter()
            .map(|(id, s)| AgentHistory {
                id: *id,
                states: s[c..c + 61].to_vec(),
            })
            .collect()
    };
    let time = |batched: bool, offset: usize| -> Result<f64, PredictError> {
        let mut total = 0.0;
        for c in 0..warmup + calls {
            let agents = scene_at(offset + c);
            let scene = PredictionScene {
                map,
                agents: &agents,
            };
            let t0 = Instant::now();
            if batched {
                predictor.predict_many(&scene, &[1, 2, 3])?;
            } else {
                predictor.predict_many(&scene, &[1])?;
            }
            if c >= warmup {
                total += t0.elapsed().as_secs_f64();
            }
        }
        Ok(total * 1e3 / calls.max(1) as f64)
    };
    let batched_3_ms = time(true, 0)?;
    let single_ms = time(false, calls)?;
    let agents = scene_at(0);
    let scene = PredictionScene {
        map,
        agents: &agents,
    };
    let t0 = Instant::now();
    for _ in 0..calls {
        for a in 1..4 {
            predictor.agent_inputs(&scene, a)?;
        }
    }
    let inputs_ms = t0.elapsed().as_secs_f64() * 1e3 / calls.max(1) as f64;
    let cfg = &predictor.config;
    let fc = &cfg.features;
    let fast = crate::fast::FastLbm::new(predictor.model());
    let (t, e) = (fc.obs_steps, cfg.model.autoencoder.embedding);
    let (v, emb, i) = (
        vec![0.1f32; 3 * t * 2],
        vec![0.1f32; 3 * t * e],
        vec![0.1f32; 3 * t * fc.interaction_dim()],
    );
    let t0 = Instant::now();
    for _ in 0..calls {
        std::hint::black_box(fast.forward(3, t, &v, &emb, &i));
    }
    let network_ms = t0.elapsed().as_secs_f64() * 1e3 / calls.max(1) as f64;
    let rot = match fc.frame {
        crate::features::Frame::World => crate::features::Rotation::IDENTITY,
        crate::features::Frame::Heading => {
            crate::features::Rotation::quantised(0.7, fc.heading_bins)
        }
    };
    let centre = map.bounds().center();
    let mut buf = Vec::new();
    let t0 = Instant::now();
    for _ in 0..calls {
        crate::features::patch(map, centre, &rot, fc.patch_cells, fc.patch_size_m, &mut buf);
        std::hint::black_box(&buf);
    }
    let patch_ms = t0.elapsed().as_secs_f64() * 1e3 / calls.max(1) as f64;
    let t0 = Instant::now();
    let fast_encoder = crate::fast::FastEncoder::new(predictor.encoder());
    for _ in 0..calls {
        std::hint::black_box(fast_encoder.forward(&buf, fc.patch_cells));
    }
    let encode_ms = t0.elapsed().as_secs_f64() * 1e3 / calls.max(1) as f64;
    Ok(ForecastTiming {
        batched_3_ms,
        single_ms,
        inputs_ms,
        network_ms,
        patch_ms,
        encode_ms,
    })
}
