//! The vessel model of `gracht_world::vessel::step`, batched over lanes in f32: the same
//! semi-implicit Euler step (body velocity from the world velocity with the old heading, Fossen
//! update, rotate back with the old heading, then the pose) so that planned and simulated
//! trajectories agree.

use crate::fastmath::{at_least, at_most, sin_cos};
use crate::system::{Lanes, ModelF32};

/// Inputs of one step: `u[ch][a * lanes + l]` for thruster ch of agent a in lane l (the single-lane
/// rollout of U*; the sampled blocks compute theirs in the model's loop,
/// [`step_first_lanes_sampled`]).
pub type InputLanes = [Vec<f32>; 4];

/// Advances every lane of every agent by one step of `dt` seconds with inputs `u` (already
/// clamped). Refreshes cos/sin of the new heading and the body velocities.
pub fn step_lanes(m: &ModelF32, st: &mut Lanes, u: &InputLanes, dt: f32) {
    step_first_lanes(m, st, u, dt, st.x.len());
}

crate::simd::simd_fn! {
    /// [`step_lanes`] for the first `n_lanes` lanes only (the first `n_lanes / lanes` agents): the
    /// agents after them are moved by someone else (the fixed, forecast vessels of decoupled
    /// planning).
    pub fn step_first_lanes(m: &ModelF32, st: &mut Lanes, u: &InputLanes, dt: f32, n_lanes: usize) {
        let n = n_lanes.min(st.x.len());
        let (x, y, psi, cs, sn) = (
            &mut st.x[..n],
            &mut st.y[..n],
            &mut st.psi[..n],
            &mut st.cos[..n],
            &mut st.sin[..n],
        );
        let (vx, vy, r, surge_out, sway_out) = (
            &mut st.vx[..n],
            &mut st.vy[..n],
            &mut st.r[..n],
            &mut st.surge[..n],
            &mut st.sway[..n],
        );
        let (u1, u2, u3, u4) = (&u[0][..n], &u[1][..n], &u[2][..n], &u[3][..n]);
        let k_ = Coefficients::of(m);
        for k in 0..n {
            let o = model_motion(
                m,
                &k_,
                dt,
                (x[k], y[k], psi[k], cs[k], sn[k]),
                (surge_out[k], sway_out[k], r[k]),
                [u1[k], u2[k], u3[k], u4[k]],
            );
            (x[k], y[k], psi[k], vx[k], vy[k], r[k]) = (o.x, o.y, o.psi, o.vx, o.vy, o.r);
        }
        heading_pass(psi, vx, vy, cs, sn, surge_out, sway_out);
    }
}

/// One step's sampled inputs read straight from the knot noise: thruster `c` of agent `a` in lane
/// `l` is [`sampled_input`]`(prior[4a + c], n0, n1, alpha, max_u)` with `n0`, `n1` its noise at
/// knots `q` and `q + 1` — what the optimizer used to write into an [`InputLanes`] before each
/// step, computed in the model's loop instead (the same operations, so the same bits).
#[derive(Clone, Copy, Debug)]
pub struct KnotInputs<'a> {
    /// The block's knot noise, `noise[(knot · nc + channel) · lanes + lane]`.
    pub noise: &'a [f32],
    /// This step's prior inputs, one per channel (`nc` = 4 × agents).
    pub prior: &'a [f32],
    /// The knot before this step.
    pub q: usize,
    /// How far this step is from knot `q` to knot `q + 1`.
    pub alpha: f32,
    pub max_u: f32,
}

/// A sampled input: the prior plus the noise interpolated between two knots, clamped to ±max.
#[inline(always)]
pub fn sampled_input(prior: f32, n0: f32, n1: f32, alpha: f32, max: f32) -> f32 {
    // Bounds rather than clamp: clamp's argument check keeps the loop from vectorising; and
    // `at_least`/`at_most` are one instruction each where `f32::max`/`min` are three.
    at_most(at_least(prior + n0 + alpha * (n1 - n0), -max), max)
}

/// [`step_first_lanes`] with the inputs of [`KnotInputs`], for the first `n_free` *agents* (where
/// `step_first_lanes` counts lanes).
pub fn step_first_lanes_sampled(
    m: &ModelF32,
    st: &mut Lanes,
    inp: &KnotInputs<'_>,
    dt: f32,
    n_free: usize,
) {
    step_first_lanes_sampled_raw(
        m, st, inp.noise, inp.prior, inp.q, inp.alpha, inp.max_u, dt, n_free,
    );
}

crate::simd::simd_fn! {
    /// [`step_first_lanes_sampled`], its arguments spread out.
    ///
    /// The noise and the prior come as arguments of their own, not inside `KnotInputs`: a slice
    /// argument is known not to alias the state being written, one read through a struct is
    /// not, and the loop would not vectorise.
    #[allow(clippy::too_many_arguments)]
    pub fn step_first_lanes_sampled_raw(
        m: &ModelF32,
        st: &mut Lanes,
        noise: &[f32],
        prior: &[f32],
        q: usize,
        alpha: f32,
        max_u: f32,
        dt: f32,
        n_free: usize,
    ) {
        let b = st.lanes;
        let nc = prior.len();
        let k_ = Coefficients::of(m);
        for a in 0..n_free.min(nc / 4) {
            let r0 = a * b..(a + 1) * b;
            let (x, y, psi, cs, sn) = (
                &mut st.x[r0.clone()],
                &mut st.y[r0.clone()],
                &mut st.psi[r0.clone()],
                &mut st.cos[r0.clone()],
                &mut st.sin[r0.clone()],
            );
            let (vx, vy, r, surge_out, sway_out) = (
                &mut st.vx[r0.clone()],
                &mut st.vy[r0.clone()],
                &mut st.r[r0.clone()],
                &mut st.surge[r0.clone()],
                &mut st.sway[r0],
            );
            let knot = |q: usize, c: usize| {
                let at = (q * nc + 4 * a + c) * b;
                &noise[at..at + b]
            };
            let (a0, a1, a2, a3) = (knot(q, 0), knot(q, 1), knot(q, 2), knot(q, 3));
            let (b0, b1, b2, b3) = (
                knot(q + 1, 0),
                knot(q + 1, 1),
                knot(q + 1, 2),
                knot(q + 1, 3),
            );
            let p = &prior[4 * a..4 * a + 4];
            for l in 0..b {
                let u = [
                    sampled_input(p[0], a0[l], b0[l], alpha, max_u),
                    sampled_input(p[1], a1[l], b1[l], alpha, max_u),
                    sampled_input(p[2], a2[l], b2[l], alpha, max_u),
                    sampled_input(p[3], a3[l], b3[l], alpha, max_u),
                ];
                let o = model_motion(
                    m,
                    &k_,
                    dt,
                    (x[l], y[l], psi[l], cs[l], sn[l]),
                    (surge_out[l], sway_out[l], r[l]),
                    u,
                );
                (x[l], y[l], psi[l], vx[l], vy[l], r[l]) = (o.x, o.y, o.psi, o.vx, o.vy, o.r);
            }
            heading_pass(psi, vx, vy, cs, sn, surge_out, sway_out);
        }
    }
}

/// The model's constants the step divides by, inverted once.
struct Coefficients {
    inv11: f32,
    inv22: f32,
    inv33: f32,
    dm: f32,
}

impl Coefficients {
    #[inline(always)]
    fn of(m: &ModelF32) -> Self {
        Self {
            inv11: 1.0 / m.m11,
            inv22: 1.0 / m.m22,
            inv33: 1.0 / m.m33,
            dm: m.m22 - m.m11,
        }
    }
}

/// One lane's pose and world velocity after a step (the rest of its state: [`heading_pass`]).
struct Moved {
    x: f32,
    y: f32,
    psi: f32,
    vx: f32,
    vy: f32,
    r: f32,
}

/// The model step up to the new pose and world velocity. The rest — cos/sin of the new heading
/// and the body velocities in it — is [`heading_pass`], a loop of its own: in one loop the whole
/// step is one long chain of dependent operations per lane (inputs → forces → heading → its
/// polynomial sin/cos), longer than the CPU can overlap between lanes; in two it runs at the
/// arithmetic's pace. The same operations either way, so the same bits.
#[inline(always)]
fn model_motion(
    m: &ModelF32,
    k: &Coefficients,
    dt: f32,
    (x, y, psi, c, s): (f32, f32, f32, f32, f32),
    (surge, sway, r): (f32, f32, f32),
    u: [f32; 4],
) -> Moved {
    let (inv11, inv22, inv33, dm) = (k.inv11, k.inv22, k.inv33, k.dm);
    // NED body frame: surge forward, sway to starboard, yaw rate clockwise. The previous step
    // (or `Lanes::reset`) left the body velocities in the current heading: surge = ĥ·v,
    // sway (port-positive) = ĥ⊥·v.
    let su = surge;
    let sw = -sway;
    let rr = -r;
    let tau_u = u[0] + u[1];
    let tau_v = u[2] + u[3];
    let tau_r = m.half_aa * (u[0] - u[1]) + m.half_bb * (u[2] - u[3]);
    let su_n = su + dt * (tau_u + m.m22 * sw * rr - m.d11 * su) * inv11;
    let sw_n = sw + dt * (tau_v - m.m11 * su * rr - m.d22 * sw) * inv22;
    let rr_n = rr + dt * (tau_r - dm * su * sw - m.d33 * rr) * inv33;
    let ve = su_n * c + sw_n * s;
    let vn = su_n * s - sw_n * c;
    let p = psi - dt * rr_n;
    Moved {
        x: x + dt * ve,
        y: y + dt * vn,
        psi: p,
        vx: ve,
        vy: vn,
        r: -rr_n,
    }
}

/// cos/sin of the new headings `psi` and the body velocities in them (port-positive sway), for
/// the cost terms and the next step.
#[inline(always)]
fn heading_pass(
    psi: &[f32],
    vx: &[f32],
    vy: &[f32],
    cs: &mut [f32],
    sn: &mut [f32],
    surge: &mut [f32],
    sway: &mut [f32],
) {
    let n = psi.len();
    let (vx, vy, cs, sn, surge, sway) = (
        &vx[..n],
        &vy[..n],
        &mut cs[..n],
        &mut sn[..n],
        &mut surge[..n],
        &mut sway[..n],
    );
    for l in 0..n {
        let (s2, c2) = sin_cos(psi[l]);
        let (ve, vn) = (vx[l], vy[l]);
        cs[l] = c2;
        sn[l] = s2;
        surge[l] = c2 * ve + s2 * vn;
        sway[l] = -s2 * ve + c2 * vn;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gracht_world::vessel::{VesselParams, VesselState, step};
    use gracht_world::{Vec2, wrap_angle};

    /// The inputs computed in the model's loop from the knot noise give the same bits as the
    /// same inputs written into an `InputLanes` first, over 30 steps of three agents, two free.
    #[test]
    fn sampled_step_is_the_step_of_the_sampled_inputs() {
        let p = VesselParams::preset("roboat-full").unwrap();
        let m = ModelF32::new(&p);
        let (agents, lanes, interval, knots) = (3, 19, 10, 4);
        let nc = 4 * agents;
        let starts = [
            VesselState::at_rest(Vec2::new(1.0, 2.0), 0.3),
            VesselState::at_rest(Vec2::new(-4.0, 5.0), -1.2),
            VesselState::at_rest(Vec2::new(6.0, -1.0), 2.9),
        ];
        // Knot noise large enough that some inputs clamp at ±max.
        let noise: Vec<f32> = (0..knots * nc * lanes)
            .map(|i| 900.0 * ((i as f32) * 0.731).sin())
            .collect();
        let prior: Vec<f32> = (0..30 * nc)
            .map(|i| 60.0 * ((i as f32) * 0.37).cos())
            .collect();
        let max_u = p.max_thrust_n as f32;
        let (mut a, mut b) = (Lanes::new(agents, lanes), Lanes::new(agents, lanes));
        a.reset(&starts);
        b.reset(&starts);
        let mut u: InputLanes = std::array::from_fn(|_| vec![0.0; agents * lanes]);
        for t in 0..30 {
            let (q, alpha) = (t / interval, (t % interval) as f32 / interval as f32);
            for ch in 0..nc {
                for l in 0..lanes {
                    u[ch % 4][(ch / 4) * lanes + l] = sampled_input(
                        prior[t * nc + ch],
                        noise[(q * nc + ch) * lanes + l],
                        noise[((q + 1) * nc + ch) * lanes + l],
                        alpha,
                        max_u,
                    );
                }
            }
            step_first_lanes(&m, &mut a, &u, 0.1, 2 * lanes);
            let inputs = KnotInputs {
                noise: &noise,
                prior: &prior[t * nc..(t + 1) * nc],
                q,
                alpha,
                max_u,
            };
            step_first_lanes_sampled(&m, &mut b, &inputs, 0.1, 2);
        }
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (va, vb) in [
            (&a.x, &b.x),
            (&a.y, &b.y),
            (&a.psi, &b.psi),
            (&a.cos, &b.cos),
            (&a.sin, &b.sin),
            (&a.vx, &b.vx),
            (&a.vy, &b.vy),
            (&a.r, &b.r),
            (&a.surge, &b.surge),
            (&a.sway, &b.sway),
        ] {
            assert_eq!(bits(va), bits(vb));
        }
        // The third agent was not moved by either.
        assert_eq!(a.x[2 * lanes], 6.0);
    }

    /// The planner's f32 rollout and the simulator's f64 model agree over a 100-step horizon.
    #[test]
    fn batched_rollout_matches_simulator_model() {
        let p = VesselParams::preset("roboat-full").unwrap();
        let m = ModelF32::new(&p);
        let starts = [
            VesselState {
                x: 10.0,
                y: 20.0,
                heading: 0.4,
                vx: 1.0,
                vy: 0.3,
                yaw_rate: 0.05,
            },
            VesselState::at_rest(Vec2::new(-3.0, 7.0), -2.5),
        ];
        let lanes = 3;
        let mut st = Lanes::new(2, lanes);
        st.reset(&starts);
        let mut q = starts;
        let mut u: InputLanes = std::array::from_fn(|_| vec![0.0; 2 * lanes]);
        let mut worst: f64 = 0.0;
        for t in 0..100 {
            for (a, qa) in q.iter_mut().enumerate() {
                let ua = [
                    200.0 * ((t as f64) * 0.05 + a as f64).sin(),
                    150.0,
                    -80.0 * (t as f64 * 0.1).cos(),
                    60.0,
                ];
                for (ch, v) in ua.iter().enumerate() {
                    for l in 0..lanes {
                        u[ch][a * lanes + l] = *v as f32;
                    }
                }
                *qa = step(&p, qa, &ua, 0.1);
            }
            step_lanes(&m, &mut st, &u, 0.1);
            for (a, qa) in q.iter().enumerate() {
                for l in 0..lanes {
                    let k = a * lanes + l;
                    let e = [
                        (st.x[k] as f64 - qa.x).abs(),
                        (st.y[k] as f64 - qa.y).abs(),
                        wrap_angle(st.psi[k] as f64 - qa.heading).abs(),
                        (st.vx[k] as f64 - qa.vx).abs(),
                        (st.vy[k] as f64 - qa.vy).abs(),
                        (st.r[k] as f64 - qa.yaw_rate).abs(),
                    ];
                    worst = e.iter().copied().fold(worst, f64::max);
                }
            }
        }
        // 100 steps in f32 with a 2e-7 polynomial sin/cos: millimetres.
        assert!(worst < 5e-3, "worst deviation {worst}");
    }
}
