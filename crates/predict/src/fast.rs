//! The deterministic forward pass (z = μ_q) in plain Rust for inference: the same arithmetic as
//! [`Lbm::forward`] without burn's per-operation dispatch, which dominates at batch 1–4 (a
//! forecast is ~1 000 small tensor operations). Weights are copied out of a loaded [`Lbm`] once.
//! Only what a forecast needs is computed: the prior (used only by the KL) is skipped, and the
//! head runs on the last observed step. Agrees with burn to ~1e-5 (tested).

use crate::model::{LOG_SIGMA_MAX, LOG_SIGMA_MIN, Lbm, LstmCell};
use burn::nn::Linear;

/// Output columns per panel of the packed weights.
const L: usize = 16;

/// `y = x·W + b`, `W` `[d_in, d_out]` packed in panels of 16 output columns, each panel
/// `[d_in, 16]` contiguous (zero-padded), so the kernel streams memory in order.
#[derive(Clone, Debug)]
struct Dense {
    packed: Vec<f32>,
    b: Vec<f32>,
    d_in: usize,
    d_out: usize,
}

/// `acc[r] = Σ_k x[r][k] · panel[k]` for `NR` rows, in registers.
#[inline(always)]
fn panel_rows<const NR: usize>(x: &[f32], di: usize, r0: usize, panel: &[f32]) -> [[f32; L]; NR] {
    let mut acc = [[0.0f32; L]; NR];
    for (k, wk) in panel.chunks_exact(L).enumerate().take(di) {
        for r in 0..NR {
            let xk = x[(r0 + r) * di + k];
            for l in 0..L {
                acc[r][l] = xk.mul_add(wk[l], acc[r][l]);
            }
        }
    }
    acc
}

impl Dense {
    /// From a row-major weight matrix `w` `[d_in, d_out]` and its bias.
    fn from_rows(w: &[f32], b: Vec<f32>, d_in: usize, d_out: usize) -> Self {
        let panels = d_out.div_ceil(L);
        let mut packed = vec![0.0f32; panels * d_in * L];
        for k in 0..d_in {
            for j in 0..d_out {
                packed[((j / L) * d_in + k) * L + j % L] = w[k * d_out + j];
            }
        }
        Self {
            packed,
            b,
            d_in,
            d_out,
        }
    }

    fn from(l: &Linear) -> Self {
        let w = l.weight.val();
        let [d_in, d_out] = w.dims();
        let b = match &l.bias {
            Some(b) => b.val().into_data().iter::<f32>().collect(),
            None => vec![0.0; d_out],
        };
        let w: Vec<f32> = w.into_data().iter::<f32>().collect();
        Self::from_rows(&w, b, d_in, d_out)
    }

    /// Whether every weight and bias is finite.
    fn is_finite(&self) -> bool {
        self.packed.iter().chain(&self.b).all(|v| v.is_finite())
    }

    /// `out[r] (+)= x[r]·W (+ b)` for `rows` rows; `add_bias` adds b, `accumulate` keeps `out`.
    fn apply(&self, x: &[f32], rows: usize, out: &mut [f32], accumulate: bool, add_bias: bool) {
        let (di, dout) = (self.d_in, self.d_out);
        let mut r0 = 0;
        while r0 < rows {
            let nr = (rows - r0).min(4);
            for p in 0..dout.div_ceil(L) {
                let panel = &self.packed[p * di * L..(p + 1) * di * L];
                let mut acc = [[0.0f32; L]; 4];
                match nr {
                    1 => acc[..1].copy_from_slice(&panel_rows::<1>(x, di, r0, panel)),
                    2 => acc[..2].copy_from_slice(&panel_rows::<2>(x, di, r0, panel)),
                    3 => acc[..3].copy_from_slice(&panel_rows::<3>(x, di, r0, panel)),
                    _ => acc = panel_rows::<4>(x, di, r0, panel),
                }
                let j0 = p * L;
                let nl = (dout - j0).min(L);
                for (r, a) in acc.iter().enumerate().take(nr) {
                    let o = &mut out[(r0 + r) * dout + j0..(r0 + r) * dout + j0 + nl];
                    for l in 0..nl {
                        let mut v = a[l];
                        if add_bias {
                            v += self.b[j0 + l];
                        }
                        o[l] = if accumulate { o[l] + v } else { v };
                    }
                }
            }
            r0 += 4;
        }
    }
}

#[derive(Clone, Debug)]
struct Lstm {
    input: Dense,
    recurrent: Dense,
    hidden: usize,
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

impl Lstm {
    fn from(c: &LstmCell) -> Self {
        Self {
            input: Dense::from(&c.input),
            recurrent: Dense::from(&c.recurrent),
            hidden: c.hidden,
        }
    }

    /// Gates already hold the input terms; adds the recurrent term and updates `(h, c)`.
    fn finish(&self, gates: &mut [f32], rows: usize, h: &mut [f32], c: &mut [f32]) {
        let n = self.hidden;
        self.recurrent.apply(h, rows, gates, true, false);
        for r in 0..rows {
            let g = &gates[r * 4 * n..(r + 1) * 4 * n];
            for j in 0..n {
                let (i, f, cand, o) = (g[j], g[n + j], g[2 * n + j], g[3 * n + j]);
                let cc = sigmoid(f) * c[r * n + j] + sigmoid(i) * cand.tanh();
                c[r * n + j] = cc;
                h[r * n + j] = sigmoid(o) * cc.tanh();
            }
        }
    }

    fn step(&self, x: &[f32], rows: usize, gates: &mut Vec<f32>, h: &mut [f32], c: &mut [f32]) {
        gates.resize(rows * 4 * self.hidden, 0.0);
        self.input.apply(x, rows, gates, false, true);
        self.finish(gates, rows, h, c);
    }
}

/// The weights of an [`Lbm`] for the plain-Rust forward pass.
#[derive(Clone, Debug)]
pub struct FastLbm {
    velocity: Lstm,
    map: Lstm,
    interaction: Lstm,
    interaction_fc: Dense,
    phi_x: Dense,
    encoder_x: Dense,
    encoder_h: Dense,
    encoder_mean: Dense,
    phi_z: Dense,
    vrnn: Lstm,
    vrnn_z: Dense,
    head: Dense,
    pred_steps: usize,
    residual_velocity: bool,
}

/// ReLU as burn computes it: NaN stays NaN (`f32::max` would make it 0 and hide a damaged model).
fn relu(v: &mut [f32]) {
    for x in v {
        *x = relu1(*x);
    }
}

#[inline(always)]
fn relu1(x: f32) -> f32 {
    if x.is_nan() { x } else { x.max(0.0) }
}

impl FastLbm {
    pub fn new(m: &Lbm) -> Self {
        Self {
            velocity: Lstm::from(&m.velocity),
            map: Lstm::from(&m.map),
            interaction: Lstm::from(&m.interaction),
            interaction_fc: Dense::from(&m.interaction_fc),
            phi_x: Dense::from(&m.phi_x),
            encoder_x: Dense::from(&m.encoder_x),
            encoder_h: Dense::from(&m.encoder_h),
            encoder_mean: Dense::from(&m.encoder_mean),
            phi_z: Dense::from(&m.phi_z),
            vrnn: Lstm::from(&m.vrnn),
            vrnn_z: Dense::from(&m.vrnn_z),
            head: Dense::from(&m.head),
            pred_steps: m.pred_steps,
            residual_velocity: m.residual_velocity,
        }
    }

    /// Inputs `vel [B, T, 2]`, `emb [B, T, E]`, `inter [B, T, I]` (row-major) → the last
    /// observed step's `[B, T_H, 4]` = (μx, μy, log σx, log σy) per future step.
    pub fn forward(&self, b: usize, t: usize, vel: &[f32], emb: &[f32], inter: &[f32]) -> Vec<f32> {
        let (dv, de, di) = (
            self.velocity.input.d_in,
            self.map.input.d_in,
            self.interaction.input.d_in,
        );
        let (hv, hm, hi) = (
            self.velocity.hidden,
            self.map.hidden,
            self.interaction.hidden,
        );
        let io = self.interaction_fc.d_out;
        let hr = self.vrnn.hidden;
        let z = self.encoder_mean.d_out;
        let (mut h_v, mut c_v) = (vec![0.0; b * hv], vec![0.0; b * hv]);
        let (mut h_m, mut c_m) = (vec![0.0; b * hm], vec![0.0; b * hm]);
        let (mut h_i, mut c_i) = (vec![0.0; b * hi], vec![0.0; b * hi]);
        let (mut h_r, mut c_r) = (vec![0.0; b * hr], vec![0.0; b * hr]);
        let cat = hv + hm + io;
        let mut x_cat = vec![0.0; b * cat];
        let mut o = vec![0.0; b * io];
        let mut phx = vec![0.0; b * self.phi_x.d_out];
        let mut he = vec![0.0; b * self.encoder_x.d_out];
        let mut mu = vec![0.0; b * z];
        let mut phz = vec![0.0; b * self.phi_z.d_out];
        let mut gates = Vec::new();
        let mut xs = Vec::new();
        let gather = |src: &[f32], d: usize, s: usize, xs: &mut Vec<f32>| {
            xs.clear();
            for r in 0..b {
                xs.extend_from_slice(&src[(r * t + s) * d..(r * t + s + 1) * d]);
            }
        };
        for s in 0..t {
            gather(vel, dv, s, &mut xs);
            self.velocity.step(&xs, b, &mut gates, &mut h_v, &mut c_v);
            gather(emb, de, s, &mut xs);
            self.map.step(&xs, b, &mut gates, &mut h_m, &mut c_m);
            gather(inter, di, s, &mut xs);
            self.interaction
                .step(&xs, b, &mut gates, &mut h_i, &mut c_i);
            self.interaction_fc.apply(&h_i, b, &mut o, false, true);
            for r in 0..b {
                let dst = &mut x_cat[r * cat..(r + 1) * cat];
                dst[..hv].copy_from_slice(&h_v[r * hv..(r + 1) * hv]);
                dst[hv..hv + hm].copy_from_slice(&h_m[r * hm..(r + 1) * hm]);
                dst[hv + hm..].copy_from_slice(&o[r * io..(r + 1) * io]);
            }
            self.phi_x.apply(&x_cat, b, &mut phx, false, true);
            relu(&mut phx);
            self.encoder_x.apply(&phx, b, &mut he, false, true);
            self.encoder_h.apply(&h_r, b, &mut he, true, false);
            relu(&mut he);
            self.encoder_mean.apply(&he, b, &mut mu, false, true);
            self.phi_z.apply(&mu, b, &mut phz, false, true);
            relu(&mut phz);
            gates.resize(b * 4 * hr, 0.0);
            self.vrnn.input.apply(&phx, b, &mut gates, false, true);
            self.vrnn_z.apply(&phz, b, &mut gates, true, false);
            self.vrnn.finish(&mut gates, b, &mut h_r, &mut c_r);
        }
        // ELU(h) → head, on the last step only.
        for x in h_r.iter_mut() {
            if *x < 0.0 {
                *x = x.exp_m1();
            }
        }
        let mut out = vec![0.0; b * self.head.d_out];
        self.head.apply(&h_r, b, &mut out, false, true);
        for r in 0..b {
            let last = &vel[(r * t + t - 1) * dv..(r * t + t - 1) * dv + 2];
            for k in 0..self.pred_steps {
                let o = &mut out[r * self.head.d_out + k * 4..r * self.head.d_out + k * 4 + 4];
                if self.residual_velocity {
                    o[0] += last[0];
                    o[1] += last[1];
                }
                for v in &mut o[2..4] {
                    *v = v.clamp(LOG_SIGMA_MIN as f32, LOG_SIGMA_MAX as f32);
                }
            }
        }
        out
    }
}

/// A stride-2 convolution with ReLU as a matrix product: each output position's receptive field
/// (im2col, zero padding) times the kernel matrix `[(ky, kx, c_in), c_out]`, through the same
/// packed kernel as the dense layers. Activations are channel-last `[h, w, c]`.
#[derive(Clone, Debug)]
struct Conv {
    dense: Dense,
    c_in: usize,
    k: usize,
    pad: usize,
    /// Whether every weight is finite (then fields of open water give the bias alone).
    finite: bool,
}

impl Conv {
    fn from(c: &burn::nn::conv::Conv2d, pad: usize) -> Self {
        let w = c.weight.val();
        let [c_out, c_in, k, _] = w.dims();
        let src: Vec<f32> = w.into_data().iter::<f32>().collect();
        let mut rows = vec![0.0f32; src.len()];
        for co in 0..c_out {
            for ci in 0..c_in {
                for ky in 0..k {
                    for kx in 0..k {
                        rows[((ky * k + kx) * c_in + ci) * c_out + co] =
                            src[((co * c_in + ci) * k + ky) * k + kx];
                    }
                }
            }
        }
        let b = match &c.bias {
            Some(b) => b.val().into_data().iter::<f32>().collect(),
            None => vec![0.0; c_out],
        };
        let dense = Dense::from_rows(&rows, b, k * k * c_in, c_out);
        Self {
            finite: dense.is_finite(),
            dense,
            c_in,
            k,
            pad,
        }
    }

    /// `x` `[h, w, c_in]` → `out` `[oh, ow, c_out]` (ReLU applied); returns `(oh, ow)`.
    fn forward(
        &self,
        x: &[f32],
        h: usize,
        w: usize,
        cols: &mut Vec<f32>,
        out: &mut Vec<f32>,
    ) -> (usize, usize) {
        let (k, p, ci_n) = (self.k, self.pad, self.c_in);
        let oh = (h + 2 * p - k) / 2 + 1;
        let ow = (w + 2 * p - k) / 2 + 1;
        let width = k * k * ci_n;
        cols.clear();
        cols.resize(oh * ow * width, 0.0);
        for oy in 0..oh {
            for ox in 0..ow {
                let row = &mut cols[(oy * ow + ox) * width..(oy * ow + ox + 1) * width];
                for ky in 0..k {
                    let iy = (2 * oy + ky) as isize - p as isize;
                    if iy < 0 || iy >= h as isize {
                        continue;
                    }
                    for kx in 0..k {
                        let ix = (2 * ox + kx) as isize - p as isize;
                        if ix < 0 || ix >= w as isize {
                            continue;
                        }
                        let src = (iy as usize * w + ix as usize) * ci_n;
                        let dst = (ky * k + kx) * ci_n;
                        row[dst..dst + ci_n].copy_from_slice(&x[src..src + ci_n]);
                    }
                }
            }
        }
        // Receptive fields of open water (all zero) give the bias: only the others are
        // multiplied (patches are mostly water), packed together, then scattered back.
        let co_n = self.dense.d_out;
        // (With a weight that is not finite, 0 · w is not 0: every field is multiplied, as burn
        // does, so that the damage shows.)
        let live: Vec<usize> = (0..oh * ow)
            .filter(|r| !self.finite || cols[r * width..(r + 1) * width].iter().any(|v| *v != 0.0))
            .collect();
        out.clear();
        for _ in 0..oh * ow {
            out.extend(self.dense.b.iter().map(|b| relu1(*b)));
        }
        if !live.is_empty() {
            if live.len() < oh * ow {
                for (j, r) in live.iter().enumerate() {
                    cols.copy_within(r * width..(r + 1) * width, j * width);
                }
            }
            let mut prod = vec![0.0f32; live.len() * co_n];
            self.dense.apply(
                &cols[..live.len() * width],
                live.len(),
                &mut prod,
                false,
                true,
            );
            relu(&mut prod);
            for (j, r) in live.iter().enumerate() {
                out[r * co_n..(r + 1) * co_n].copy_from_slice(&prod[j * co_n..(j + 1) * co_n]);
            }
        }
        (oh, ow)
    }
}

/// The map encoder ([`MapEncoder`](crate::model::MapEncoder)) in plain Rust: a cache miss of the
/// predictor embeds one patch at a time, where burn's per-operation dispatch costs more than the
/// arithmetic. Agrees with burn to ~1e-5 (tested).
#[derive(Clone, Debug)]
pub struct FastEncoder {
    convs: [Conv; 3],
    fc: Dense,
}

impl FastEncoder {
    pub fn new(e: &crate::model::MapEncoder) -> Self {
        let [p1, p2, p3] = crate::model::ENCODER_PADDING;
        Self {
            convs: [
                Conv::from(&e.conv1, p1),
                Conv::from(&e.conv2, p2),
                Conv::from(&e.conv3, p3),
            ],
            fc: Dense::from(&e.fc),
        }
    }

    /// `n` patches `[n, P·P]` → `[n, E]`.
    pub fn forward(&self, patches: &[f32], cells: usize) -> Vec<f32> {
        let per = cells * cells;
        let n = patches.len() / per.max(1);
        let e = self.fc.d_out;
        let mut out = vec![0.0f32; n * e];
        let (mut a, mut b, mut cols, mut flat) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, x) in patches.chunks_exact(per).enumerate() {
            let (mut h, mut w) = (cells, cells);
            a.clear();
            a.extend_from_slice(x);
            for c in &self.convs {
                (h, w) = c.forward(&a, h, w, &mut cols, &mut b);
                std::mem::swap(&mut a, &mut b);
            }
            // Channel-last → burn's `[c, h, w]` flattening.
            let c = self.convs[2].dense.d_out;
            flat.clear();
            flat.resize(c * h * w, 0.0);
            for y in 0..h {
                for xx in 0..w {
                    for ch in 0..c {
                        flat[(ch * h + y) * w + xx] = a[(y * w + xx) * c + ch];
                    }
                }
            }
            self.fc
                .apply(&flat, 1, &mut out[i * e..(i + 1) * e], false, true);
        }
        out
    }
}
