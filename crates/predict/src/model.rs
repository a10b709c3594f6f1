//! The model: a Social-VRNN adaptation (paper §III-A…C; the model card in `models/lbm/README.md`).
//!
//! Per observed step t of a window: velocity LSTM; map embedding (from the frozen, pre-trained
//! conv autoencoder, computed outside and cached) → LSTM; interaction vector → LSTM → linear;
//! the concatenation → a VRNN cell (prior and encoder MLPs on the previous hidden state, latent
//! z, φ_z, recurrent LSTM); decoder: ELU then one linear head that emits all T_H future steps'
//! diagonal Gaussians over (scaled) velocity at once. Deterministic forecasts use z = μ_q.
//!
//! Deviations from the original code, on purpose (see `reference/lbm-original-code.md`): the
//! prior and encoder see h_{t−1} (not the cell state); ε ~ N(0, I); log σ clamped to
//! [−6, 4] for f32 safety.

use crate::features::FeatureConfig;
use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::nn::conv::{Conv2d, Conv2dConfig, ConvTranspose2d, ConvTranspose2dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::activation::{elu, relu, sigmoid};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Widths of the model (stored with the weights).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// Velocity LSTM.
    pub velocity_hidden: usize,
    /// Map LSTM (over the autoencoder's code).
    pub map_hidden: usize,
    /// Interaction LSTM.
    pub interaction_hidden: usize,
    /// Linear layer after the interaction LSTM.
    pub interaction_out: usize,
    /// φ_x: the VRNN's input feature.
    pub phi_x: usize,
    /// Hidden layer of the prior and encoder MLPs.
    pub latent_mlp_hidden: usize,
    /// Latent size.
    pub latent: usize,
    /// φ_z.
    pub phi_z: usize,
    /// Recurrent LSTM of the VRNN.
    pub vrnn_hidden: usize,
    /// The map autoencoder.
    pub autoencoder: AutoencoderConfig,
    /// The head predicts each future velocity's difference from the velocity of the observed
    /// step (the constant-velocity forecast is the zero output), instead of the velocity itself
    /// (default: false, the paper's head; old model folders read as false).
    pub residual_velocity: bool,
}

impl Default for ModelConfig {
    /// [`ModelConfig::compact`]: the paper's widths forecast an ego's 3 neighbours in 2–3.5 ms
    /// on one core of this machine (the bar is 2 ms); see PREDICT_NOTES / the model card.
    fn default() -> Self {
        Self::compact()
    }
}

impl ModelConfig {
    /// The widths of the paper's code: LSTMs 32 / 128 / 128 (+128 dense), φ_x 256, latent 64,
    /// VRNN LSTM 256.
    pub fn paper() -> Self {
        Self {
            velocity_hidden: 32,
            map_hidden: 128,
            interaction_hidden: 128,
            interaction_out: 128,
            phi_x: 256,
            latent_mlp_hidden: 64,
            latent: 64,
            phi_z: 64,
            vrnn_hidden: 256,
            autoencoder: AutoencoderConfig::default(),
            residual_velocity: false,
        }
    }

    /// Half the recurrent widths of the paper's code and a 16-d latent (the CPU variant of
    /// `reference/social-vrnn-original-code.md` §6.5): about a quarter of the compute per step.
    pub fn compact() -> Self {
        Self {
            velocity_hidden: 32,
            map_hidden: 64,
            interaction_hidden: 64,
            interaction_out: 64,
            phi_x: 128,
            latent_mlp_hidden: 64,
            latent: 16,
            phi_z: 32,
            vrnn_hidden: 128,
            autoencoder: AutoencoderConfig::default(),
            residual_velocity: false,
        }
    }

    /// A small model for tests and smoke runs.
    pub fn tiny() -> Self {
        Self {
            velocity_hidden: 8,
            map_hidden: 16,
            interaction_hidden: 16,
            interaction_out: 16,
            phi_x: 32,
            latent_mlp_hidden: 16,
            latent: 4,
            phi_z: 8,
            vrnn_hidden: 32,
            autoencoder: AutoencoderConfig {
                filters: [8, 8, 8],
                embedding: 16,
            },
            residual_velocity: false,
        }
    }

    pub fn validate(&self) -> Result<(), crate::PredictError> {
        let widths = [
            ("model.velocity_hidden", self.velocity_hidden),
            ("model.map_hidden", self.map_hidden),
            ("model.interaction_hidden", self.interaction_hidden),
            ("model.interaction_out", self.interaction_out),
            ("model.phi_x", self.phi_x),
            ("model.latent_mlp_hidden", self.latent_mlp_hidden),
            ("model.latent", self.latent),
            ("model.phi_z", self.phi_z),
            ("model.vrnn_hidden", self.vrnn_hidden),
            ("model.autoencoder.embedding", self.autoencoder.embedding),
        ];
        for (k, v) in widths {
            if v == 0 || v > 4096 {
                return Err(crate::PredictError::config(
                    k,
                    format!("must be in 1..=4096, got {v}"),
                ));
            }
        }
        if self.autoencoder.filters.iter().any(|&f| f == 0 || f > 512) {
            return Err(crate::PredictError::config(
                "model.autoencoder.filters",
                "must be in 1..=512",
            ));
        }
        Ok(())
    }
}

/// The map autoencoder: three stride-2 convolutions (5×5, 3×3, 3×3) and a linear code.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutoencoderConfig {
    pub filters: [usize; 3],
    /// Size of the code (the map embedding).
    pub embedding: usize,
}

impl Default for AutoencoderConfig {
    fn default() -> Self {
        Self {
            filters: [32, 16, 8],
            embedding: 64,
        }
    }
}

/// Deterministic initialisation from a seed (Glorot-uniform weights, zero biases), independent
/// of burn's own random number generator.
pub struct Init {
    rng: Xoshiro256PlusPlus,
    device: Device,
}

impl std::fmt::Debug for Init {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Init")
    }
}

impl Init {
    pub fn new(seed: u64, device: &Device) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            device: device.clone(),
        }
    }

    fn uniform(&mut self, n: usize, limit: f64) -> Vec<f32> {
        (0..n)
            .map(|_| ((self.rng.random::<f64>() * 2.0 - 1.0) * limit) as f32)
            .collect()
    }

    /// A linear layer `[d_in → d_out]`, Glorot-uniform weights, zero bias.
    pub fn linear(&mut self, d_in: usize, d_out: usize, bias: bool) -> Linear {
        let mut l = LinearConfig::new(d_in, d_out)
            .with_bias(bias)
            .init(&self.device);
        let limit = (6.0 / (d_in + d_out) as f64).sqrt();
        l.weight = Param::from_data(
            TensorData::new(self.uniform(d_in * d_out, limit), [d_in, d_out]),
            &self.device,
        );
        if bias {
            l.bias = Some(Param::from_data(
                TensorData::new(vec![0.0f32; d_out], [d_out]),
                &self.device,
            ));
        }
        l
    }

    fn bias_with(&self, values: Vec<f32>) -> Param<Tensor<1>> {
        let n = values.len();
        Param::from_data(TensorData::new(values, [n]), &self.device)
    }

    fn conv(&mut self, c_in: usize, c_out: usize, k: usize, padding: usize) -> Conv2d {
        let mut c = Conv2dConfig::new([c_in, c_out], [k, k])
            .with_stride([2, 2])
            .with_padding(PaddingConfig2d::Explicit(
                padding, padding, padding, padding,
            ))
            .init(&self.device);
        let limit = (6.0 / ((c_in + c_out) * k * k) as f64).sqrt();
        c.weight = Param::from_data(
            TensorData::new(
                self.uniform(c_out * c_in * k * k, limit),
                [c_out, c_in, k, k],
            ),
            &self.device,
        );
        c.bias = Some(self.bias_with(vec![0.0; c_out]));
        c
    }

    fn deconv(
        &mut self,
        c_in: usize,
        c_out: usize,
        k: usize,
        padding: usize,
        padding_out: usize,
    ) -> ConvTranspose2d {
        let mut c = ConvTranspose2dConfig::new([c_in, c_out], [k, k])
            .with_stride([2, 2])
            .with_padding([padding, padding])
            .with_padding_out([padding_out, padding_out])
            .init(&self.device);
        let limit = (6.0 / ((c_in + c_out) * k * k) as f64).sqrt();
        c.weight = Param::from_data(
            TensorData::new(
                self.uniform(c_in * c_out * k * k, limit),
                [c_in, c_out, k, k],
            ),
            &self.device,
        );
        c.bias = Some(self.bias_with(vec![0.0; c_out]));
        c
    }
}

/// Gives every parameter of a module the id of its position in visiting order, so a module
/// rebuilt from its config (and loaded from a checkpoint) matches the optimizer state saved
/// with an earlier instance.
#[derive(Debug, Default)]
pub struct SequentialIds {
    next: u64,
}

impl ModuleMapper for SequentialIds {
    fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.id = ParamId::from(self.next);
        self.next += 1;
        param
    }
}

/// An LSTM cell with fused gates (input, forget, candidate, output), forget bias 1: the input
/// projection (with bias) can be applied to a whole sequence at once, the recurrent one (no
/// bias) per step.
#[derive(Module, Debug)]
pub struct LstmCell {
    pub input: Linear,
    pub recurrent: Linear,
    pub hidden: usize,
}

impl LstmCell {
    pub fn new(init: &mut Init, d_in: usize, hidden: usize) -> Self {
        let mut input = init.linear(d_in, 4 * hidden, true);
        let mut b = vec![0.0f32; 4 * hidden];
        b[hidden..2 * hidden].fill(1.0);
        input.bias = Some(init.bias_with(b));
        Self {
            input,
            recurrent: init.linear(hidden, 4 * hidden, false),
            hidden,
        }
    }

    /// `[B, T, d_in] → [B, T, 4·hidden]`
    pub fn project(&self, x: Tensor<3>) -> Tensor<3> {
        self.input.forward(x)
    }

    /// One step: `xp [B, 4·hidden]` (projected input plus any extra input terms), state
    /// `(h, c)` each `[B, hidden]` → the new `(h, c)`.
    pub fn step(&self, xp: Tensor<2>, h: Tensor<2>, c: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let gates = xp + self.recurrent.forward(h);
        let mut g = gates.chunk(4, 1).into_iter();
        let (Some(i), Some(f), Some(cand), Some(o)) = (g.next(), g.next(), g.next(), g.next())
        else {
            unreachable!("chunk(4) of a tensor with 4·hidden columns gives 4 chunks")
        };
        let c = sigmoid(f) * c + sigmoid(i) * cand.tanh();
        let h = sigmoid(o) * c.clone().tanh();
        (h, c)
    }

    /// The hidden states over a sequence from a zero state: `[B, T, d_in] → [B, T, hidden]`.
    pub fn sequence(&self, x: Tensor<3>) -> Tensor<3> {
        let [b, t, _] = x.dims();
        let xp = self.project(x);
        let device = xp.device();
        let mut h = Tensor::zeros([b, self.hidden], &device);
        let mut c = Tensor::zeros([b, self.hidden], &device);
        let mut out = Vec::with_capacity(t);
        for s in 0..t {
            let xs = xp.clone().narrow(1, s, 1).reshape([b, 4 * self.hidden]);
            (h, c) = self.step(xs, h, c);
            out.push(h.clone());
        }
        Tensor::stack(out, 1)
    }
}

/// The map encoder: `[B, 1, P, P]` patch → `[B, E]` code.
#[derive(Module, Debug)]
pub struct MapEncoder {
    pub conv1: Conv2d,
    pub conv2: Conv2d,
    pub conv3: Conv2d,
    pub fc: Linear,
}

impl MapEncoder {
    /// `[B, 1, P, P] → [B, E]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let x = relu(self.conv1.forward(x));
        let x = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x));
        let [b, c, h, w] = x.dims();
        self.fc.forward(x.reshape([b, c * h * w]))
    }
}

/// The autoencoder used to pre-train the map encoder (the decoder is thrown away afterwards).
#[derive(Module, Debug)]
pub struct MapAutoencoder {
    pub encoder: MapEncoder,
    pub fc: Linear,
    pub deconv3: ConvTranspose2d,
    pub deconv2: ConvTranspose2d,
    pub deconv1: ConvTranspose2d,
    pub code_side: usize,
    pub code_channels: usize,
}

/// Padding of the encoder's three stride-2 convolutions (kernels 5, 3, 3).
pub const ENCODER_PADDING: [usize; 3] = [2, 1, 0];

/// Side of the last feature map for a `p × p` patch (p/4 odd): 60 → 7.
pub fn code_side(patch_cells: usize) -> usize {
    (patch_cells / 4 - 1) / 2
}

impl MapAutoencoder {
    pub fn new(init: &mut Init, cfg: &AutoencoderConfig, patch_cells: usize) -> Self {
        let [f1, f2, f3] = cfg.filters;
        let side = code_side(patch_cells);
        let flat = f3 * side * side;
        Self {
            encoder: MapEncoder {
                conv1: init.conv(1, f1, 5, ENCODER_PADDING[0]),
                conv2: init.conv(f1, f2, 3, ENCODER_PADDING[1]),
                conv3: init.conv(f2, f3, 3, ENCODER_PADDING[2]),
                fc: init.linear(flat, cfg.embedding, true),
            },
            fc: init.linear(cfg.embedding, flat, true),
            deconv3: init.deconv(f3, f2, 3, 0, 0),
            deconv2: init.deconv(f2, f1, 3, 1, 1),
            deconv1: init.deconv(f1, 1, 5, 2, 1),
            code_side: side,
            code_channels: f3,
        }
    }

    /// `[B, 1, P, P] → [B, 1, P, P]` reconstruction in (0, 1).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let code = self.encoder.forward(x);
        let [b, _] = code.dims();
        let y =
            self.fc
                .forward(code)
                .reshape([b, self.code_channels, self.code_side, self.code_side]);
        let y = relu(self.deconv3.forward(y));
        let y = relu(self.deconv2.forward(y));
        sigmoid(self.deconv1.forward(y))
    }
}

/// Log σ bounds (q, p and the output).
pub const LOG_SIGMA_MIN: f64 = -6.0;
pub const LOG_SIGMA_MAX: f64 = 4.0;

/// The predictor (without the frozen map encoder, whose codes come in as input).
#[derive(Module, Debug)]
pub struct Lbm {
    pub velocity: LstmCell,
    pub map: LstmCell,
    pub interaction: LstmCell,
    pub interaction_fc: Linear,
    pub phi_x: Linear,
    pub prior_hidden: Linear,
    pub prior_mean: Linear,
    pub prior_log_sigma: Linear,
    /// Encoder MLP, the φ_x part (with bias) and the h part (no bias) of its first layer.
    pub encoder_x: Linear,
    pub encoder_h: Linear,
    pub encoder_mean: Linear,
    pub encoder_log_sigma: Linear,
    pub phi_z: Linear,
    /// The VRNN LSTM: its input is [φ_x, φ_z]; `vrnn.input` takes φ_x, `vrnn_z` φ_z.
    pub vrnn: LstmCell,
    pub vrnn_z: Linear,
    pub head: Linear,
    pub pred_steps: usize,
    pub latent: usize,
    /// See [`ModelConfig::residual_velocity`].
    pub residual_velocity: bool,
}

/// What a forward pass gives.
#[derive(Debug)]
pub struct LbmOutput {
    /// `[B, T, T_H, 2]` mean (scaled) velocity of each future step, for each observed step.
    pub mean: Tensor<4>,
    /// `[B, T, T_H, 2]` log σ of the same.
    pub log_sigma: Tensor<4>,
    /// `[B, T]` KL(q‖p) summed over the latent dimensions.
    pub kl: Tensor<2>,
}

impl Lbm {
    pub fn new(init: &mut Init, cfg: &ModelConfig, features: &FeatureConfig) -> Self {
        let concat = cfg.velocity_hidden + cfg.map_hidden + cfg.interaction_out;
        let mut m = Self {
            velocity: LstmCell::new(init, 2, cfg.velocity_hidden),
            map: LstmCell::new(init, cfg.autoencoder.embedding, cfg.map_hidden),
            interaction: LstmCell::new(init, features.interaction_dim(), cfg.interaction_hidden),
            interaction_fc: init.linear(cfg.interaction_hidden, cfg.interaction_out, true),
            phi_x: init.linear(concat, cfg.phi_x, true),
            prior_hidden: init.linear(cfg.vrnn_hidden, cfg.latent_mlp_hidden, true),
            prior_mean: init.linear(cfg.latent_mlp_hidden, cfg.latent, true),
            prior_log_sigma: init.linear(cfg.latent_mlp_hidden, cfg.latent, true),
            encoder_x: init.linear(cfg.phi_x, cfg.latent_mlp_hidden, true),
            encoder_h: init.linear(cfg.vrnn_hidden, cfg.latent_mlp_hidden, false),
            encoder_mean: init.linear(cfg.latent_mlp_hidden, cfg.latent, true),
            encoder_log_sigma: init.linear(cfg.latent_mlp_hidden, cfg.latent, true),
            phi_z: init.linear(cfg.latent, cfg.phi_z, true),
            vrnn: LstmCell::new(init, cfg.phi_x, cfg.vrnn_hidden),
            vrnn_z: init.linear(cfg.phi_z, 4 * cfg.vrnn_hidden, false),
            head: init.linear(cfg.vrnn_hidden, features.pred_steps * 4, true),
            pred_steps: features.pred_steps,
            latent: cfg.latent,
            residual_velocity: cfg.residual_velocity,
        };
        m = m.map(&mut SequentialIds::default());
        m
    }

    /// Inputs: `vel [B, T, 2]`, `emb [B, T, E]`, `inter [B, T, 5N]`; `noise [B, T, Z]` standard
    /// normal draws for the latent (training), or `None` for z = μ_q (deterministic forecasts).
    pub fn forward(
        &self,
        vel: Tensor<3>,
        emb: Tensor<3>,
        inter: Tensor<3>,
        noise: Option<Tensor<3>>,
    ) -> LbmOutput {
        let [b, t, _] = vel.dims();
        let base = self.residual_velocity.then(|| {
            vel.clone()
                .reshape([b, t, 1, 2])
                .repeat_dim(2, self.pred_steps)
        });
        let a = self.velocity.sequence(vel); // [B, T, Hv]
        let g = self.map.sequence(emb); // [B, T, Hm]
        let o = self
            .interaction_fc
            .forward(self.interaction.sequence(inter)); // [B, T, Io]
        let phx = relu(self.phi_x.forward(Tensor::cat(vec![a, g, o], 2))); // [B, T, Φx]
        let enc_x = self.encoder_x.forward(phx.clone()); // [B, T, Hz]
        let vrnn_x = self.vrnn.project(phx); // [B, T, 4·Hr]
        let hr = self.vrnn.hidden;
        let device = vrnn_x.device();
        let mut h: Tensor<2> = Tensor::zeros([b, hr], &device);
        let mut c: Tensor<2> = Tensor::zeros([b, hr], &device);
        let (mut hs, mut kls) = (Vec::with_capacity(t), Vec::with_capacity(t));
        let step = |x: &Tensor<3>, s: usize| {
            let [_, _, d] = x.dims();
            x.clone().narrow(1, s, 1).reshape([b, d])
        };
        for s in 0..t {
            // Prior from h_{t−1}: [B, Z] each.
            let hp = relu(self.prior_hidden.forward(h.clone()));
            let mu_p = self.prior_mean.forward(hp.clone());
            let ls_p = self
                .prior_log_sigma
                .forward(hp)
                .clamp(LOG_SIGMA_MIN, LOG_SIGMA_MAX);
            // Encoder from [φ_x, h_{t−1}]: [B, Z] each.
            let he = relu(step(&enc_x, s) + self.encoder_h.forward(h.clone()));
            let mu_q = self.encoder_mean.forward(he.clone());
            let ls_q = self
                .encoder_log_sigma
                .forward(he)
                .clamp(LOG_SIGMA_MIN, LOG_SIGMA_MAX);
            let z = match &noise {
                Some(eps) => mu_q.clone() + ls_q.clone().exp() * step(eps, s),
                None => mu_q.clone(),
            };
            // KL(q‖p) per dimension, summed: [B, 1].
            let kl = (ls_p.clone() - ls_q.clone()
                + ((ls_q * 2.0).exp() + (mu_q - mu_p).square()) / ((ls_p * 2.0).exp() * 2.0)
                - 0.5)
                .sum_dim(1);
            kls.push(kl);
            let phz = relu(self.phi_z.forward(z)); // [B, Φz]
            let xp = step(&vrnn_x, s) + self.vrnn_z.forward(phz); // [B, 4·Hr]
            (h, c) = self.vrnn.step(xp, h, c);
            hs.push(h.clone());
        }
        let hs: Tensor<3> = Tensor::stack(hs, 1); // [B, T, Hr]
        let out = self
            .head
            .forward(elu(hs, 1.0))
            .reshape([b, t, self.pred_steps, 4]); // [B, T, T_H, (μx, μy, log σx, log σy)]
        let mean = match base {
            Some(v) => out.clone().narrow(3, 0, 2) + v,
            None => out.clone().narrow(3, 0, 2),
        };
        let log_sigma = out.narrow(3, 2, 2).clamp(LOG_SIGMA_MIN, LOG_SIGMA_MAX);
        LbmOutput {
            mean,
            log_sigma,
            kl: Tensor::cat(kls, 1), // [B, T]
        }
    }
}
