//! The vessel model of `gracht_world::vessel::step`, batched over lanes in f32: the same
//! semi-implicit Euler step (body velocity from the world velocity with the old heading, Fossen
//! update, rotate back with the old heading, then the pose) so that planned and simulated
//! trajectories agree.

use crate::fastmath::sin_cos;
use crate::system::{Lanes, ModelF32};

/// Inputs of one step for one block: `u[ch][a * lanes + l]` for thruster ch of agent a in lane l.
pub type InputLanes = [Vec<f32>; 4];

/// Advances every lane of every agent by one step of `dt` seconds with inputs `u` (already
/// clamped). Refreshes cos/sin of the new heading and the body velocities.
pub fn step_lanes(m: &ModelF32, st: &mut Lanes, u: &InputLanes, dt: f32) {
    step_first_lanes(m, st, u, dt, st.x.len());
}

crate::simd::simd_fn! {
    /// [`step_lanes`] for the first `n` lanes only (the first `n / lanes` agents): the agents after
    /// them are moved by someone else (the fixed, forecast vessels of decoupled planning).
    pub fn step_first_lanes(m: &ModelF32, st: &mut Lanes, u: &InputLanes, dt: f32, n: usize) {
        let n = n.min(st.x.len());
        let (inv11, inv22, inv33) = (1.0 / m.m11, 1.0 / m.m22, 1.0 / m.m33);
        let dm = m.m22 - m.m11;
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
        for k in 0..n {
            let (c, s) = (cs[k], sn[k]);
            // NED body frame: surge forward, sway to starboard, yaw rate clockwise. The previous step
            // (or `Lanes::reset`) left the body velocities in the current heading: surge = ĥ·v,
            // sway (port-positive) = ĥ⊥·v.
            let su = surge_out[k];
            let sw = -sway_out[k];
            let rr = -r[k];
            let tau_u = u1[k] + u2[k];
            let tau_v = u3[k] + u4[k];
            let tau_r = m.half_aa * (u1[k] - u2[k]) + m.half_bb * (u3[k] - u4[k]);
            let su_n = su + dt * (tau_u + m.m22 * sw * rr - m.d11 * su) * inv11;
            let sw_n = sw + dt * (tau_v - m.m11 * su * rr - m.d22 * sw) * inv22;
            let rr_n = rr + dt * (tau_r - dm * su * sw - m.d33 * rr) * inv33;
            let ve = su_n * c + sw_n * s;
            let vn = su_n * s - sw_n * c;
            x[k] += dt * ve;
            y[k] += dt * vn;
            vx[k] = ve;
            vy[k] = vn;
            r[k] = -rr_n;
            let p = psi[k] - dt * rr_n;
            psi[k] = p;
            let (s2, c2) = sin_cos(p);
            cs[k] = c2;
            sn[k] = s2;
            // Body velocities in the new heading, for the cost terms (port-positive sway).
            surge_out[k] = c2 * ve + s2 * vn;
            sway_out[k] = -s2 * ve + c2 * vn;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gracht_world::vessel::{VesselParams, VesselState, step};
    use gracht_world::{Vec2, wrap_angle};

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
