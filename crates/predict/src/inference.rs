//! [`LbmPredictor`]: a trained model folder as a `gracht_world::Predictor`.
//!
//! For each forecast vessel, its history (and every other vessel's) is resampled onto a 0.4 s
//! grid ending at its current time (before the first sample: the first state's velocity held
//! backwards), giving T_O backward-difference velocities, T_O patch cells and T_O interaction
//! vectors, exactly as the training windows; the model's deterministic forecast (z = μ_q) of the
//! last observed step is integrated from the current position. A heading-frame model sees the
//! window rotated to the vessel's latest course (`features.frame`) and its forecast is rotated
//! back. Map embeddings are cached per (map, patch cell, heading bin), so a planner asking every
//! 0.1 s mostly hits the cache.

use crate::config::TrainingConfig;
use crate::data::Normalisation;
use crate::error::{PredictError, parse_json};
use crate::fast::{FastEncoder, FastLbm};
use crate::features::{self, Neighbour, Rotation, VelocitySource};
use crate::model::{Init, Lbm, MapAutoencoder, MapEncoder};
use crate::model_folder::{
    CONFIG_FILE, ENCODER_FILE, MODEL_FILE, ModelFiles, NORMALISATION_FILE, load_module_bytes,
};
use burn::tensor::Device;
use gracht_world::predict::{AgentHistory, Forecast, PredictionScene, Predictor};
use gracht_world::{Vec2, WorldError};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Cached map embeddings at most (then the cache starts over).
const CACHE_LIMIT: usize = 200_000;

/// The cached map embeddings: by map source, then by (patch cell, heading bin), each map's in one
/// flat buffer, so that caching one more allocates only when a buffer grows (amortised).
#[derive(Debug, Default)]
struct EmbeddingCache {
    maps: HashMap<String, MapEmbeddings>,
    /// Embeddings held, over every map.
    len: usize,
}

/// One map's cached embeddings: where each key's starts in `values` (`E` numbers each).
#[derive(Debug, Default)]
struct MapEmbeddings {
    index: HashMap<(i64, i64, u16), usize>,
    values: Vec<f32>,
}

impl MapEmbeddings {
    fn get(&self, key: &(i64, i64, u16), e: usize) -> Option<&[f32]> {
        let at = *self.index.get(key)?;
        self.values.get(at..at + e)
    }
}

impl EmbeddingCache {
    fn len(&self) -> usize {
        self.len
    }

    fn clear(&mut self) {
        self.maps.clear();
        self.len = 0;
    }

    fn get(&self, source: &str) -> Option<&MapEmbeddings> {
        self.maps.get(source)
    }

    fn insert(&mut self, source: &str, key: (i64, i64, u16), embedding: &[f32]) {
        let map = match self.maps.get_mut(source) {
            Some(m) => m,
            None => self.maps.entry(source.to_string()).or_default(),
        };
        if map.index.insert(key, map.values.len()).is_none() {
            self.len += 1;
        }
        map.values.extend_from_slice(embedding);
    }
}

/// A loaded model.
#[derive(Debug)]
pub struct LbmPredictor {
    pub config: TrainingConfig,
    pub normalisation: Normalisation,
    pub dir: PathBuf,
    encoder: MapEncoder,
    model: Lbm,
    fast: FastLbm,
    fast_encoder: FastEncoder,
    device: Device,
    cache: Mutex<EmbeddingCache>,
}

/// The model inputs of one vessel at its current time.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentInputs {
    /// `[T_O, 2]` scaled velocities, oldest first, in the window's frame.
    pub vel: Vec<f32>,
    /// The T_O patch cells.
    pub cells: Vec<(i64, i64)>,
    /// `[T_O, 5N]`, in the window's frame.
    pub inter: Vec<f32>,
    pub current: Vec2,
    /// World → the window's frame (the identity for world-frame models).
    pub rotation: Rotation,
}

/// A forecast with its uncertainty.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution {
    /// Positions after `dt, 2·dt, …, T_H·dt`, m.
    pub positions: Vec<Vec2>,
    /// Mean velocity of each step, m/s.
    pub velocity: Vec<Vec2>,
    /// σ of each step's velocity, m/s (x, y).
    pub velocity_sigma: Vec<Vec2>,
}

fn position_at(h: &AgentHistory, t: f64) -> Option<Vec2> {
    let (t0, s0) = h.states.first()?;
    if t < *t0 {
        return Some(s0.position() + s0.velocity() * (t - t0));
    }
    features::interpolate_by(
        h.states.len(),
        |i| h.states[i].0,
        |i| h.states[i].1.position(),
        t,
        f64::INFINITY,
    )
}

/// The recorded velocity at `t` (interpolated between states; before the first, the first).
fn velocity_at(h: &AgentHistory, t: f64) -> Option<Vec2> {
    let (t0, s0) = h.states.first()?;
    if t < *t0 {
        return Some(s0.velocity());
    }
    features::interpolate_by(
        h.states.len(),
        |i| h.states[i].0,
        |i| h.states[i].1.velocity(),
        t,
        f64::INFINITY,
    )
}

/// What the forecasts of one thread reuse from call to call ([`LbmPredictor::predict_into`]).
#[derive(Debug, Default)]
struct Scratch {
    inputs: InputScratch,
    agent: Option<AgentInputs>,
    cells: Vec<((i64, i64), u16)>,
    embed: EmbedScratch,
    emb: Vec<f32>,
    forward: crate::fast::ForwardScratch,
    out: Vec<f32>,
}

/// The buffers of [`LbmPredictor::embeddings_into`].
#[derive(Debug, Default)]
struct EmbedScratch {
    missing: Vec<((i64, i64), u16)>,
    patches: Vec<f32>,
    patch: Vec<f32>,
    encoder: crate::fast::EncoderScratch,
    embedded: Vec<f32>,
}

/// The buffers of [`LbmPredictor::agent_inputs_into`].
#[derive(Debug, Default)]
pub struct InputScratch {
    times: Vec<f64>,
    ego: Vec<Vec2>,
    /// Per other vessel: its id, its index in the scene, its positions at `times`.
    others: Vec<(u64, usize, Vec<Option<Vec2>>)>,
    ev: Vec<Vec2>,
    buf: Vec<f32>,
    nb: Vec<Neighbour>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

impl LbmPredictor {
    /// Loads `config.json`, `normalisation.json`, `encoder.safetensors` and `model.safetensors`
    /// from a model folder, checked against its `SHA256SUMS`; any missing, changed or
    /// inconsistent file is an error naming it.
    pub fn load(dir: &Path) -> Result<Self, PredictError> {
        Self::from_files(ModelFiles::read(dir)?, dir)
    }

    /// A model from the contents of its folder's four files; `dir` names them in errors (and is
    /// the model's [`LbmPredictor::dir`]).
    pub fn from_files(files: ModelFiles, dir: &Path) -> Result<Self, PredictError> {
        let cp = dir.join(CONFIG_FILE);
        let config: TrainingConfig = parse_json(&files.config, &cp)?;
        config
            .validate()
            .map_err(|e| PredictError::file(&cp, e.to_string()))?;
        let np = dir.join(NORMALISATION_FILE);
        let normalisation: Normalisation = parse_json(&files.normalisation, &np)?;
        normalisation.validate(&np)?;
        let device = Device::flex();
        let fc = &config.features;
        let encoder = load_module_bytes(
            MapAutoencoder::new(
                &mut Init::new(0, &device),
                &config.model.autoencoder,
                fc.patch_cells,
            )
            .encoder,
            files.encoder,
            &dir.join(ENCODER_FILE),
        )?;
        let model = load_module_bytes(
            Lbm::new(&mut Init::new(0, &device), &config.model, fc),
            files.model,
            &dir.join(MODEL_FILE),
        )?;
        let fast = FastLbm::new(&model);
        let fast_encoder = FastEncoder::new(&encoder);
        Ok(Self {
            config,
            normalisation,
            dir: dir.to_path_buf(),
            encoder,
            model,
            fast,
            fast_encoder,
            device,
            cache: Mutex::new(EmbeddingCache::default()),
        })
    }

    /// The frozen map encoder.
    pub fn encoder(&self) -> &MapEncoder {
        &self.encoder
    }

    /// The predictor network.
    pub fn model(&self) -> &Lbm {
        &self.model
    }

    /// The device the model runs on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The model inputs of `scene.agents[agent]`.
    pub fn agent_inputs(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
    ) -> Result<AgentInputs, PredictError> {
        let mut out = AgentInputs {
            vel: Vec::new(),
            cells: Vec::new(),
            inter: Vec::new(),
            current: Vec2::new(0.0, 0.0),
            rotation: Rotation::IDENTITY,
        };
        self.agent_inputs_into(scene, agent, &mut out, &mut InputScratch::default())?;
        Ok(out)
    }

    /// [`LbmPredictor::agent_inputs`] into `out`, with `sc`'s buffers (both reused).
    pub fn agent_inputs_into(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        out: &mut AgentInputs,
        sc: &mut InputScratch,
    ) -> Result<(), PredictError> {
        let fc = &self.config.features;
        let a = scene
            .agents
            .get(agent)
            .ok_or_else(|| PredictError::Scene(format!("no agent {agent} in the scene")))?;
        let (t_now, now) = a
            .states
            .last()
            .ok_or_else(|| PredictError::Scene(format!("vessel {} has no history", a.id)))?;
        if !(t_now.is_finite() && now.is_finite()) {
            return Err(PredictError::Scene(format!(
                "vessel {}: non-finite time or state",
                a.id
            )));
        }
        let (to, dt) = (fc.obs_steps, fc.dt_s);
        let v = self.normalisation.velocity_scale_mps;
        let times = &mut sc.times;
        times.clear();
        times.extend((0..=to).map(|m| t_now - (to - m) as f64 * dt));
        let ego = &mut sc.ego;
        ego.clear();
        ego.extend(
            times
                .iter()
                .map(|&t| position_at(a, t).unwrap_or(now.position())),
        );
        let mut n_others = 0;
        for (i, o) in scene.agents.iter().enumerate() {
            if i == agent || o.id == a.id {
                continue;
            }
            let last = o
                .states
                .last()
                .map(|(t, _)| *t)
                .unwrap_or(f64::NEG_INFINITY);
            if sc.others.len() <= n_others {
                sc.others.push((0, 0, Vec::new()));
            }
            let (id, at, p) = &mut sc.others[n_others];
            (*id, *at) = (o.id as u64, i);
            p.clear();
            p.extend(times.iter().map(|&t| {
                if t > last + 1e-6 {
                    None
                } else {
                    position_at(o, t)
                }
            }));
            n_others += 1;
        }
        sc.others.truncate(n_others);
        let recorded = fc.velocity == VelocitySource::Recorded;
        sc.ev.clear();
        sc.ev.extend((1..=to).map(|m| {
            if recorded {
                velocity_at(a, times[m]).unwrap_or(now.velocity())
            } else {
                (ego[m] - ego[m - 1]) * (1.0 / dt)
            }
        }));
        let rotation = fc.rotation(sc.ev.iter().map(|v| fc.heading_of(*v)));
        out.vel.clear();
        out.cells.clear();
        out.inter.clear();
        out.current = now.position();
        out.rotation = rotation;
        let (buf, nb) = (&mut sc.buf, &mut sc.nb);
        for m in 1..=to {
            let ev = sc.ev[m - 1];
            out.vel.push((ev.x / v) as f32);
            out.vel.push((ev.y / v) as f32);
            out.cells.push(features::patch_cell(ego[m], fc));
            nb.clear();
            for (id, at, p) in &sc.others {
                let h = &scene.agents[*at];
                let velocity = match (p[m], p[m - 1]) {
                    (Some(_), _) if recorded => velocity_at(h, times[m]),
                    (Some(p1), Some(p0)) => Some((p1 - p0) * (1.0 / dt)),
                    _ => None,
                };
                if let (Some(p1), Some(velocity)) = (p[m], velocity) {
                    nb.push(Neighbour {
                        id: *id,
                        position: p1,
                        velocity,
                    });
                }
            }
            features::interaction(fc, v, ego[m], ev, nb, buf);
            fc.rotate_interaction(&rotation, buf);
            out.inter.extend_from_slice(buf);
        }
        rotation.pairs_to_local(&mut out.vel);
        Ok(())
    }

    /// The embeddings of `cells` (patch cell, heading bin) on `scene`'s map (`[len, E]`),
    /// computing the missing ones in one encoder pass.
    fn embeddings(
        &self,
        scene: &PredictionScene<'_>,
        cells: &[((i64, i64), u16)],
    ) -> Result<Vec<f32>, PredictError> {
        let mut out = Vec::new();
        self.embeddings_into(scene, cells, &mut EmbedScratch::default(), &mut out)?;
        Ok(out)
    }

    /// [`LbmPredictor::embeddings`] into `out`, `missing` its buffer (both reused): a step whose
    /// cells are all cached allocates nothing.
    fn embeddings_into(
        &self,
        scene: &PredictionScene<'_>,
        cells: &[((i64, i64), u16)],
        sc: &mut EmbedScratch,
        out: &mut Vec<f32>,
    ) -> Result<(), PredictError> {
        let EmbedScratch {
            missing,
            patches,
            patch,
            encoder,
            embedded,
        } = sc;
        let fc = &self.config.features;
        let e = self.config.model.autoencoder.embedding;
        let key = |c: &((i64, i64), u16)| (c.0.0, c.0.1, c.1);
        let mut cache = self.cache.lock().map_err(|_| {
            PredictError::Scene("the embedding cache was poisoned by a panic".into())
        })?;
        let source = scene.map.source.as_str();
        missing.clear();
        missing.extend(
            cells
                .iter()
                .filter(|c| {
                    !cache
                        .get(source)
                        .is_some_and(|m| m.index.contains_key(&key(c)))
                })
                .copied(),
        );
        missing.sort_unstable();
        missing.dedup();
        if !missing.is_empty() {
            if cache.len() + missing.len() > CACHE_LIMIT {
                cache.clear();
            }
            patches.clear();
            for (c, bin) in missing.iter() {
                features::patch(
                    scene.map,
                    features::patch_centre(*c, fc),
                    &Rotation::of_bin(*bin, fc.heading_bins),
                    fc.patch_cells,
                    fc.patch_size_m,
                    patch,
                );
                patches.extend_from_slice(patch);
            }
            self.fast_encoder
                .forward_into(patches, fc.patch_cells, encoder, embedded);
            for (i, c) in missing.iter().enumerate() {
                cache.insert(source, key(c), &embedded[i * e..(i + 1) * e]);
            }
        }
        out.clear();
        let map = cache.get(source);
        for c in cells {
            match map.and_then(|m| m.get(&key(c), e)) {
                Some(v) => out.extend_from_slice(v),
                None => {
                    return Err(PredictError::Scene(
                        "a map embedding went missing from the cache".into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Forecasts of several vessels of a scene in one forward pass (mean velocities, σ, and
    /// positions integrated from each vessel's current position over T_H steps).
    pub fn predict_many(
        &self,
        scene: &PredictionScene<'_>,
        agents: &[usize],
    ) -> Result<Vec<Distribution>, PredictError> {
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let fc = &self.config.features;
        let (to, th) = (fc.obs_steps, fc.pred_steps);
        let inputs: Vec<AgentInputs> = agents
            .iter()
            .map(|&i| self.agent_inputs(scene, i))
            .collect::<Result<_, _>>()?;
        let cells: Vec<((i64, i64), u16)> = inputs
            .iter()
            .flat_map(|a| a.cells.iter().map(|c| (*c, a.rotation.bin)))
            .collect();
        let emb = self.embeddings(scene, &cells)?;
        let b = inputs.len();
        let vel: Vec<f32> = inputs.iter().flat_map(|a| a.vel.iter().copied()).collect();
        let inter: Vec<f32> = inputs
            .iter()
            .flat_map(|a| a.inter.iter().copied())
            .collect();
        let out = self.fast.forward(b, to, &vel, &emb, &inter);
        let v = self.normalisation.velocity_scale_mps;
        Ok(inputs
            .iter()
            .enumerate()
            .map(|(a, inp)| {
                let mut p = inp.current;
                let mut d = Distribution {
                    positions: Vec::with_capacity(th),
                    velocity: Vec::with_capacity(th),
                    velocity_sigma: Vec::with_capacity(th),
                };
                let rot = &inp.rotation;
                for k in 0..th {
                    let i = (a * th + k) * 4;
                    let (vx, vy) = rot.to_world(out[i] as f64 * v, out[i + 1] as f64 * v);
                    let vel = Vec2::new(vx, vy);
                    p = p + vel * fc.dt_s;
                    d.positions.push(p);
                    d.velocity.push(vel);
                    // The marginal σ of each world axis of the rotated diagonal Gaussian.
                    let (sx, sy) = ((out[i + 2] as f64).exp() * v, (out[i + 3] as f64).exp() * v);
                    d.velocity_sigma.push(if rot.is_identity() {
                        Vec2::new(sx, sy)
                    } else {
                        let (c2, s2) = (rot.cos * rot.cos, rot.sin * rot.sin);
                        Vec2::new(
                            (c2 * sx * sx + s2 * sy * sy).sqrt(),
                            (s2 * sx * sx + c2 * sy * sy).sqrt(),
                        )
                    });
                }
                d
            })
            .collect())
    }

    /// [`LbmPredictor::predict_many`] of one vessel, then [`LbmPredictor::forecast`], into
    /// `out` with `sc`'s buffers: the same arithmetic in the same order.
    fn forecast_into(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
        sc: &mut Scratch,
        out: &mut Forecast,
    ) -> Result<(), PredictError> {
        let fc = &self.config.features;
        let (to, th) = (fc.obs_steps, fc.pred_steps);
        let inp = sc.agent.get_or_insert_with(|| AgentInputs {
            vel: Vec::new(),
            cells: Vec::new(),
            inter: Vec::new(),
            current: Vec2::new(0.0, 0.0),
            rotation: Rotation::IDENTITY,
        });
        self.agent_inputs_into(scene, agent, inp, &mut sc.inputs)?;
        sc.cells.clear();
        sc.cells
            .extend(inp.cells.iter().map(|c| (*c, inp.rotation.bin)));
        self.embeddings_into(scene, &sc.cells, &mut sc.embed, &mut sc.emb)?;
        self.fast.forward_into(
            1,
            to,
            &inp.vel,
            &sc.emb,
            &inp.inter,
            &mut sc.forward,
            &mut sc.out,
        );
        let v = self.normalisation.velocity_scale_mps;
        let dt = fc.dt_s;
        let n = (horizon_s / dt).round().max(0.0) as usize;
        out.dt_s = dt;
        out.positions.clear();
        let (mut p, rot) = (inp.current, &inp.rotation);
        let mut last_v = None;
        for k in 0..th {
            let i = k * 4;
            let (vx, vy) = rot.to_world(sc.out[i] as f64 * v, sc.out[i + 1] as f64 * v);
            let vel = Vec2::new(vx, vy);
            p = p + vel * fc.dt_s;
            if out.positions.len() < n {
                out.positions.push(p);
            }
            last_v = Some(vel);
        }
        if let (Some(last_v), true) = (last_v, th > 0) {
            while out.positions.len() < n {
                p = p + last_v * dt;
                out.positions.push(p);
            }
        }
        Ok(())
    }

    /// Positions of a [`Distribution`] over `horizon_s`: truncated, or beyond T_H extended with
    /// the last predicted velocity.
    pub fn forecast(&self, d: &Distribution, horizon_s: f64) -> Forecast {
        let dt = self.config.features.dt_s;
        let n = (horizon_s / dt).round().max(0.0) as usize;
        let mut positions: Vec<Vec2> = d.positions.iter().take(n).copied().collect();
        if let (Some(&last_v), Some(&last_p)) = (d.velocity.last(), d.positions.last()) {
            let mut p = last_p;
            while positions.len() < n {
                p = p + last_v * dt;
                positions.push(p);
            }
        }
        Forecast {
            dt_s: dt,
            positions,
        }
    }
}

impl Predictor for LbmPredictor {
    fn name(&self) -> &str {
        "lbm"
    }

    fn predict(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
    ) -> Result<Forecast, WorldError> {
        if !(horizon_s.is_finite() && horizon_s >= 0.0) {
            return Err(WorldError::Simulation {
                message: format!("lbm: bad horizon {horizon_s} s"),
            });
        }
        let d = self
            .predict_many(scene, &[agent])
            .map_err(|e| WorldError::Simulation {
                message: format!("lbm ({}): {e}", self.dir.display()),
            })?;
        match d.first() {
            Some(d) => Ok(self.forecast(d, horizon_s)),
            None => Err(WorldError::Simulation {
                message: "lbm: no forecast".into(),
            }),
        }
    }

    /// One vessel's forecast with this thread's buffers: once they have grown, a forecast whose
    /// map cells are all in the embedding cache allocates nothing. The same numbers as
    /// [`Predictor::predict`].
    fn predict_into(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
        out: &mut Forecast,
    ) -> Result<(), WorldError> {
        if !(horizon_s.is_finite() && horizon_s >= 0.0) {
            return Err(WorldError::Simulation {
                message: format!("lbm: bad horizon {horizon_s} s"),
            });
        }
        let made = SCRATCH.with(|sc| match sc.try_borrow_mut() {
            Ok(mut sc) => self.forecast_into(scene, agent, horizon_s, &mut sc, out),
            // Called again from within a forecast (it never is): fresh buffers.
            Err(_) => self.forecast_into(scene, agent, horizon_s, &mut Scratch::default(), out),
        });
        made.map_err(|e| WorldError::Simulation {
            message: format!("lbm ({}): {e}", self.dir.display()),
        })
    }

    /// All of them in one forward pass; if that fails, one by one, so that the error names the
    /// vessel it belongs to.
    fn predict_scene(
        &self,
        scene: &PredictionScene<'_>,
        agents: &[usize],
        horizon_s: f64,
    ) -> Vec<Result<Forecast, WorldError>> {
        if horizon_s.is_finite()
            && horizon_s >= 0.0
            && let Ok(ds) = self.predict_many(scene, agents)
        {
            return ds.iter().map(|d| Ok(self.forecast(d, horizon_s))).collect();
        }
        agents
            .iter()
            .map(|&a| self.predict(scene, a, horizon_s))
            .collect()
    }
}
