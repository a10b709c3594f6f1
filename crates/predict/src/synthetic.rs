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

/// Moored and drifting boats as a 1 Hz tracker sees them, for training: `tracks` boats at rest
/// on free water of `map` (clearance between `clearance_m.0` and `.1`, i.e. alongside a quay or
/// waiting out in the water), each `duration_s` long, drifting as a random walk whose speed stays
/// below `max_drift_mps`, positions rounded to the tracker's `quantum_m`; velocities are
/// backward differences of the rounded positions (what a tracker knows; the first sample copies
/// the second), as in the real recordings. Each boat is experiment `first_experiment + i` (no
/// neighbours), vessel `first_vessel + i`, starting at `time_offset_s`.
#[allow(clippy::too_many_arguments)]
pub fn moored(
    map: &gracht_world::Map,
    map_name: &str,
    tracks: usize,
    duration_s: f64,
    max_drift_mps: f64,
    clearance_m: (f64, f64),
    quantum_m: f64,
    first_experiment: u64,
    first_vessel: u32,
    seed: u64,
) -> Vec<TrajectoryRecord> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x4D00_2ED0);
    let b = map.bounds();
    let n = duration_s.max(0.0).round() as usize + 1;
    let round = |v: f64| {
        if quantum_m > 0.0 {
            (v / quantum_m).round() * quantum_m
        } else {
            v
        }
    };
    let mut out = Vec::with_capacity(tracks * n);
    let mut placed = 0usize;
    let mut tries = 0usize;
    while placed < tracks && tries < tracks * 1000 {
        tries += 1;
        let p = gracht_world::Vec2::new(
            rng.random_range(b.min.x..b.max.x.max(b.min.x + 1e-9)),
            rng.random_range(b.min.y..b.max.y.max(b.min.y + 1e-9)),
        );
        let c = map.clearance(p);
        if !(c >= clearance_m.0 && c <= clearance_m.1) {
            continue;
        }
        let e = first_experiment + placed as u64;
        let id = first_vessel + placed as u32;
        let drift = rng.random_range(0.0..=max_drift_mps.max(0.0));
        let (mut x, mut y) = (p.x, p.y);
        let (mut vx, mut vy) = (0.0f64, 0.0f64);
        let mut pos = Vec::with_capacity(n);
        for _ in 0..n {
            pos.push((round(x), round(y)));
            // A random walk of the drift velocity, its speed kept below `drift`.
            vx += rng.random_range(-0.3..0.3) * drift;
            vy += rng.random_range(-0.3..0.3) * drift;
            let s = (vx * vx + vy * vy).sqrt();
            if s > drift && s > 0.0 {
                (vx, vy) = (vx * drift / s, vy * drift / s);
            }
            x += vx;
            y += vy;
        }
        let t0 = placed as f64 * (duration_s + 100.0);
        for s in 0..n {
            let (x, y) = pos[s];
            let (a, b) = if s == 0 {
                (pos[0], pos[1.min(n - 1)])
            } else {
                (pos[s - 1], pos[s])
            };
            let (dvx, dvy) = (b.0 - a.0, b.1 - a.1);
            out.push(TrajectoryRecord {
                timestamp: t0 + s as f64,
                vessel_id: id,
                x,
                y,
                vx: dvx,
                vy: dvy,
                map: map_name.to_string(),
                experiment_id: e,
                heading: if dvx == 0.0 && dvy == 0.0 {
                    0.0
                } else {
                    dvy.atan2(dvx)
                },
                yaw_rate: 0.0,
                goal_x: x,
                goal_y: y,
            });
        }
        placed += 1;
    }
    out
}
