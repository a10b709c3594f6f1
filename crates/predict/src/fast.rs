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
        let mut out = Vec::new();
        self.forward_into(
            b,
            t,
            vel,
            emb,
            inter,
            &mut ForwardScratch::default(),
            &mut out,
        );
        out
    }

    /// [`FastLbm::forward`] into `out`, with `sc`'s buffers (both reused).
    #[allow(clippy::too_many_arguments)]
    pub fn forward_into(
        &self,
        b: usize,
        t: usize,
        vel: &[f32],
        emb: &[f32],
        inter: &[f32],
        sc: &mut ForwardScratch,
        out: &mut Vec<f32>,
    ) {
        let (dv, de, di) = (
            self.velocity.input.d_in,
            self.map.input.d_in,
            self.interaction.input.d_in,
        );
        let (hv, hm) = (self.velocity.hidden, self.map.hidden);
        let io = self.interaction_fc.d_out;
        let hr = self.vrnn.hidden;
        let cat = hv + hm + io;
        sc.prepare(self, b);
        let ForwardScratch {
            h_v,
            c_v,
            h_m,
            c_m,
            h_i,
            c_i,
            h_r,
            c_r,
            x_cat,
            o,
            phx,
            he,
            mu,
            phz,
            gates,
            xs,
        } = sc;
        let gather = |src: &[f32], d: usize, s: usize, xs: &mut Vec<f32>| {
            xs.clear();
            for r in 0..b {
                xs.extend_from_slice(&src[(r * t + s) * d..(r * t + s + 1) * d]);
            }
        };
        for s in 0..t {
            gather(vel, dv, s, xs);
            self.velocity.step(xs, b, gates, h_v, c_v);
            gather(emb, de, s, xs);
            self.map.step(xs, b, gates, h_m, c_m);
            gather(inter, di, s, xs);
            self.interaction.step(xs, b, gates, h_i, c_i);
            self.interaction_fc.apply(h_i, b, o, false, true);
            for r in 0..b {
                let dst = &mut x_cat[r * cat..(r + 1) * cat];
                dst[..hv].copy_from_slice(&h_v[r * hv..(r + 1) * hv]);
                dst[hv..hv + hm].copy_from_slice(&h_m[r * hm..(r + 1) * hm]);
                dst[hv + hm..].copy_from_slice(&o[r * io..(r + 1) * io]);
            }
            self.phi_x.apply(x_cat, b, phx, false, true);
            relu(phx);
            self.encoder_x.apply(phx, b, he, false, true);
            self.encoder_h.apply(h_r, b, he, true, false);
            relu(he);
            self.encoder_mean.apply(he, b, mu, false, true);
            self.phi_z.apply(mu, b, phz, false, true);
            relu(phz);
            gates.resize(b * 4 * hr, 0.0);
            self.vrnn.input.apply(phx, b, gates, false, true);
            self.vrnn_z.apply(phz, b, gates, true, false);
            self.vrnn.finish(gates, b, h_r, c_r);
        }
        // ELU(h) → head, on the last step only.
        for x in h_r.iter_mut() {
            if *x < 0.0 {
                *x = x.exp_m1();
            }
        }
        out.clear();
        out.resize(b * self.head.d_out, 0.0);
        self.head.apply(h_r, b, out, false, true);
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
    }
}

/// The activations [`FastLbm::forward_into`] reuses from call to call.
#[derive(Debug, Default)]
pub struct ForwardScratch {
    h_v: Vec<f32>,
    c_v: Vec<f32>,
    h_m: Vec<f32>,
    c_m: Vec<f32>,
    h_i: Vec<f32>,
    c_i: Vec<f32>,
    h_r: Vec<f32>,
    c_r: Vec<f32>,
    x_cat: Vec<f32>,
    o: Vec<f32>,
    phx: Vec<f32>,
    he: Vec<f32>,
    mu: Vec<f32>,
    phz: Vec<f32>,
    gates: Vec<f32>,
    xs: Vec<f32>,
}

impl ForwardScratch {
    /// Every state and activation of a batch of `b` zeroed, sized for `net`.
    fn prepare(&mut self, net: &FastLbm, b: usize) {
        let (hv, hm, hi, hr) = (
            net.velocity.hidden,
            net.map.hidden,
            net.interaction.hidden,
            net.vrnn.hidden,
        );
        let (io, z) = (net.interaction_fc.d_out, net.encoder_mean.d_out);
        for (v, n) in [
            (&mut self.h_v, b * hv),
            (&mut self.c_v, b * hv),
            (&mut self.h_m, b * hm),
            (&mut self.c_m, b * hm),
            (&mut self.h_i, b * hi),
            (&mut self.c_i, b * hi),
            (&mut self.h_r, b * hr),
            (&mut self.c_r, b * hr),
            (&mut self.x_cat, b * (hv + hm + io)),
            (&mut self.o, b * io),
            (&mut self.phx, b * net.phi_x.d_out),
            (&mut self.he, b * net.encoder_x.d_out),
            (&mut self.mu, b * z),
            (&mut self.phz, b * net.phi_z.d_out),
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.gates.clear();
        self.xs.clear();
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
        sc: &mut ConvScratch,
        out: &mut Vec<f32>,
    ) -> (usize, usize) {
        let ConvScratch { cols, live, prod } = sc;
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
        live.clear();
        live.extend((0..oh * ow).filter(|r| {
            !self.finite || cols[r * width..(r + 1) * width].iter().any(|v| *v != 0.0)
        }));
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
            prod.clear();
            prod.resize(live.len() * co_n, 0.0);
            self.dense
                .apply(&cols[..live.len() * width], live.len(), prod, false, true);
            relu(prod);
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
        let mut out = Vec::new();
        self.forward_into(patches, cells, &mut EncoderScratch::default(), &mut out);
        out
    }

    /// [`FastEncoder::forward`] into `out`, with `sc`'s buffers (both reused).
    pub fn forward_into(
        &self,
        patches: &[f32],
        cells: usize,
        sc: &mut EncoderScratch,
        out: &mut Vec<f32>,
    ) {
        let per = cells * cells;
        let n = patches.len() / per.max(1);
        let e = self.fc.d_out;
        out.clear();
        out.resize(n * e, 0.0);
        let EncoderScratch { a, b, flat, conv } = sc;
        for (i, x) in patches.chunks_exact(per).enumerate() {
            let (mut h, mut w) = (cells, cells);
            a.clear();
            a.extend_from_slice(x);
            for c in &self.convs {
                (h, w) = c.forward(a, h, w, conv, b);
                std::mem::swap(a, b);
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
                .apply(flat, 1, &mut out[i * e..(i + 1) * e], false, true);
        }
    }
}

/// The buffers [`FastEncoder::forward_into`] reuses from call to call.
#[derive(Debug, Default)]
pub struct EncoderScratch {
    a: Vec<f32>,
    b: Vec<f32>,
    flat: Vec<f32>,
    conv: ConvScratch,
}

/// A convolution's buffers: the receptive fields, the live ones' rows, their product.
#[derive(Debug, Default)]
struct ConvScratch {
    cols: Vec<f32>,
    live: Vec<usize>,
    prod: Vec<f32>,
}
