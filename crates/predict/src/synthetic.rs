//! Synthetic tracks in the dataset format, for tests, smoke runs and benchmarks: vessels on
//! smooth arcs (constant speed, constant turn rate, from seeded starts) in one map.

use gracht_world::log::TrajectoryRecord;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `experiments` experiments with `vessels` vessels each, `duration_s` long, sampled at
/// `rate_hz`, inside `[10, 50]²` of map `map` (headings, speeds 0.8–1.6 m/s and turn rates
/// ±0.05 rad/s from `seed`). Experiment e starts at time `e·10⁴` s; vessel ids are `10·e + i`.
pub fn arcs(
    map: &str,
    experiments: u64,
    vessels: u32,
    duration_s: f64,
    rate_hz: f64,
    seed: u64,
) -> Vec<TrajectoryRecord> {
    let mut out = Vec::new();
    let n = (duration_s * rate_hz).round() as usize + 1;
    for e in 0..experiments {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ (e + 1).wrapping_mul(0x9E37_79B9));
        for i in 0..vessels {
            let (x0, y0) = (rng.random_range(15.0..45.0), rng.random_range(15.0..45.0));
            let h0: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let speed: f64 = rng.random_range(0.8..1.6);
            let omega: f64 = rng.random_range(-0.05..0.05);
            for s in 0..n {
                let t = s as f64 / rate_hz;
                let h = h0 + omega * t;
                // Position of a constant-speed, constant-turn-rate arc.
                let (x, y) = if omega.abs() < 1e-9 {
                    (x0 + speed * t * h0.cos(), y0 + speed * t * h0.sin())
                } else {
                    (
                        x0 + speed / omega * (h.sin() - h0.sin()),
                        y0 - speed / omega * (h.cos() - h0.cos()),
                    )
                };
                out.push(TrajectoryRecord {
                    timestamp: e as f64 * 1e4 + t,
                    vessel_id: 10 * e as u32 + i,
                    x,
                    y,
                    vx: speed * h.cos(),
                    vy: speed * h.sin(),
                    map: map.to_string(),
                    experiment_id: e,
                    heading: h,
                    yaw_rate: omega,
                    goal_x: 0.0,
                    goal_y: 0.0,
                });
            }
        }
    }
    out
}
