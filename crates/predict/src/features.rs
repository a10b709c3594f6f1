//! What the model sees, computed from tracks on the 0.4 s grid: resampling, backward-difference
//! velocities, the occupancy patch around a vessel and the interaction vector of its nearest
//! neighbours, in world axes or turned to the vessel's heading ([`Frame`]). Shared by training
//! windows ([`crate::data`]) and inference ([`crate::inference`]), so both see exactly the same
//! definitions.

use crate::error::PredictError;
use gracht_world::{Map, Vec2};
use serde::{Deserialize, Serialize};

/// Feature definitions (stored with the weights; a model only accepts the features it was
/// trained on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeatureConfig {
    /// Time step of the model's grid, s (ΔT).
    pub dt_s: f64,
    /// Observed steps T_O (velocities fed to the model, oldest first).
    pub obs_steps: usize,
    /// Predicted steps T_H.
    pub pred_steps: usize,
    /// Cells per side of the occupancy patch.
    pub patch_cells: usize,
    /// Side of the patch, m (centred on the vessel; world-aligned, or turned to the window's
    /// heading in the heading frame).
    pub patch_size_m: f64,
    /// Neighbours in the interaction vector, nearest first (N).
    pub neighbours: usize,
    /// Relative positions are divided by this, m.
    pub neighbour_position_scale_m: f64,
    /// Neighbours farther than this are left out, m.
    pub neighbour_max_range_m: f64,
    /// A gap between two samples of a track longer than this splits the track, s.
    pub max_gap_s: f64,
    /// The frame of a window (default `world`, the paper's; model folders without the key are
    /// world-frame models).
    #[serde(default)]
    pub frame: Frame,
    /// Heading frame: course angles are rounded to this many bins (the map patches of a bin are
    /// computed and embedded once).
    pub heading_bins: usize,
    /// Heading frame: a step slower than this has no heading of its own; a window takes the
    /// latest heading among its observed steps (none: world axes), m/s.
    pub heading_min_speed_mps: f64,
    /// Where the observed velocities come from (default `difference`, the paper's; model
    /// folders without the key are difference models). The targets are always differences of
    /// the future positions, so that integrating the forecast gives the positions.
    #[serde(default)]
    pub velocity: VelocitySource,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.4,
            obs_steps: 14,
            pred_steps: 24,
            patch_cells: 60,
            patch_size_m: 14.0,
            neighbours: 3,
            neighbour_position_scale_m: 10.0,
            neighbour_max_range_m: 50.0,
            max_gap_s: 2.0,
            frame: Frame::World,
            heading_bins: 32,
            heading_min_speed_mps: 0.2,
            velocity: VelocitySource::Difference,
        }
    }
}

/// Values per neighbour slot: Δx, Δy, Δvx, Δvy (scaled).
pub const NEIGHBOUR_FEATURES: usize = 4;

/// The frame the model sees a window in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// World axes (the paper's): velocities, neighbours and the map patch as they are.
    #[default]
    World,
    /// The vessel's own heading: every vector of a window (observed and future velocities, the
    /// neighbours' relative positions and velocities) and its map patches are rotated so that
    /// the vessel's current course points along +x. The model cannot learn a map's compass
    /// directions, only what lies ahead, to port and to starboard.
    Heading,
}

/// The observed velocities a model sees: of the ego vessel (its inputs, its heading, the base of
/// a residual head) and of its neighbours (the interaction vector).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocitySource {
    /// Backward differences of the grid positions (the paper's): the mean velocity of the last
    /// 0.4 s, which lags the vessel's own by about 0.2 s.
    #[default]
    Difference,
    /// The recorded velocity at each grid instant (the dataset's `vx`, `vy`, interpolated like
    /// the positions; at run time the planner's state), as the constant-velocity model uses it:
    /// with a residual head the zero output is then exactly the CVM forecast.
    Recorded,
}

/// A window's rotation: world → the window's frame. The identity for [`Frame::World`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation {
    /// Heading bin (0 for the identity); the angle is `bin · 2π / bins`.
    pub bin: u16,
    pub cos: f64,
    pub sin: f64,
}

impl Rotation {
    pub const IDENTITY: Rotation = Rotation {
        bin: 0,
        cos: 1.0,
        sin: 0.0,
    };

    /// The rotation by the heading bin nearest `angle` (rad).
    pub fn quantised(angle: f64, bins: usize) -> Rotation {
        let bins = bins.max(1);
        let step = std::f64::consts::TAU / bins as f64;
        Self::of_bin(
            ((angle / step).round() as i64).rem_euclid(bins as i64) as u16,
            bins,
        )
    }

    /// The rotation of heading bin `bin` of `bins`.
    pub fn of_bin(bin: u16, bins: usize) -> Rotation {
        let step = std::f64::consts::TAU / bins.max(1) as f64;
        if bin == 0 {
            return Rotation::IDENTITY;
        }
        let a = bin as f64 * step;
        Rotation {
            bin,
            cos: a.cos(),
            sin: a.sin(),
        }
    }

    pub fn is_identity(&self) -> bool {
        self.bin == 0
    }

    /// A world vector in the window's frame (rotated by −angle).
    pub fn to_local(&self, x: f64, y: f64) -> (f64, f64) {
        (self.cos * x + self.sin * y, -self.sin * x + self.cos * y)
    }

    /// A vector of the window's frame in world axes (rotated by +angle).
    pub fn to_world(&self, x: f64, y: f64) -> (f64, f64) {
        (self.cos * x - self.sin * y, self.sin * x + self.cos * y)
    }

    /// Rotates scaled `[x, y]` pairs in place into the window's frame.
    pub fn pairs_to_local(&self, v: &mut [f32]) {
        if self.is_identity() {
            return;
        }
        for p in v.chunks_exact_mut(2) {
            let (x, y) = self.to_local(p[0] as f64, p[1] as f64);
            p[0] = x as f32;
            p[1] = y as f32;
        }
    }
}

impl FeatureConfig {
    /// The rotation of a window from the headings of its observed steps (oldest first; `None`
    /// where the vessel moved slower than `heading_min_speed_mps`): the latest heading, quantised
    /// to `heading_bins`; the identity in the world frame or when the vessel did not move.
    pub fn rotation(&self, headings: impl DoubleEndedIterator<Item = Option<f64>>) -> Rotation {
        match self.frame {
            Frame::World => Rotation::IDENTITY,
            Frame::Heading => headings
                .rev()
                .flatten()
                .next()
                .map(|a| Rotation::quantised(a, self.heading_bins))
                .unwrap_or(Rotation::IDENTITY),
        }
    }

    /// The heading of a velocity (world frame, m/s), `None` below `heading_min_speed_mps`.
    pub fn heading_of(&self, v: Vec2) -> Option<f64> {
        (v.is_finite() && v.norm() >= self.heading_min_speed_mps && v.norm() > 0.0)
            .then(|| v.y.atan2(v.x))
    }

    /// Rotates an interaction vector (see [`interaction`]) into the window's frame: each slot's
    /// relative position and relative velocity; the masks stay.
    pub fn rotate_interaction(&self, rot: &Rotation, inter: &mut [f32]) {
        if rot.is_identity() {
            return;
        }
        let n = self.neighbours;
        rot.pairs_to_local(&mut inter[..n * NEIGHBOUR_FEATURES]);
    }
}

impl FeatureConfig {
    pub fn validate(&self) -> Result<(), PredictError> {
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(PredictError::config(k, format!("must be > 0, got {v}")))
            }
        };
        pos("features.dt_s", self.dt_s)?;
        pos("features.patch_size_m", self.patch_size_m)?;
        pos(
            "features.neighbour_position_scale_m",
            self.neighbour_position_scale_m,
        )?;
        pos("features.neighbour_max_range_m", self.neighbour_max_range_m)?;
        pos("features.max_gap_s", self.max_gap_s)?;
        if !(self.heading_min_speed_mps.is_finite() && self.heading_min_speed_mps >= 0.0) {
            return Err(PredictError::config(
                "features.heading_min_speed_mps",
                format!("must be ≥ 0, got {}", self.heading_min_speed_mps),
            ));
        }
        // Upper bounds far above any useful model, so that a damaged file is an error, not an
        // allocation of gigabytes.
        for (key, v, min, max) in [
            ("features.obs_steps", self.obs_steps, 1, 1000),
            ("features.pred_steps", self.pred_steps, 1, 1000),
            ("features.neighbours", self.neighbours, 0, 64),
            ("features.heading_bins", self.heading_bins, 1, 3600),
        ] {
            if v < min || v > max {
                return Err(PredictError::config(
                    key,
                    format!("must be in {min}..={max}, got {v}"),
                ));
            }
        }
        // The autoencoder's three stride-2 convolutions need W/4 odd (…, 20, 28, …, 60).
        if self.patch_cells < 12
            || self.patch_cells > 1000
            || !self.patch_cells.is_multiple_of(4)
            || (self.patch_cells / 4).is_multiple_of(2)
        {
            return Err(PredictError::config(
                "features.patch_cells",
                format!(
                    "must be a multiple of 4 whose quarter is odd (20, 28, …, 60; at most 1000), got {}",
                    self.patch_cells
                ),
            ));
        }
        Ok(())
    }

    /// Length of the interaction input per step: N slots of 4 features, then N mask values.
    pub fn interaction_dim(&self) -> usize {
        self.neighbours * (NEIGHBOUR_FEATURES + 1)
    }

    /// Cells of one patch.
    pub fn patch_len(&self) -> usize {
        self.patch_cells * self.patch_cells
    }
}

/// Grid index of a time: `t ≈ k·dt`, tolerant to the rounding of decimal timestamps.
pub fn grid_index_ceil(t: f64, dt: f64) -> i64 {
    (t / dt - 1e-6).ceil() as i64
}

/// Grid index at or before `t`.
pub fn grid_index_floor(t: f64, dt: f64) -> i64 {
    (t / dt + 1e-6).floor() as i64
}

/// Linear interpolation of a sampled track (`times` strictly increasing) at `t`; `None` outside
/// the samples or inside a gap longer than `max_gap`.
pub fn interpolate(times: &[f64], pos: &[Vec2], t: f64, max_gap: f64) -> Option<Vec2> {
    interpolate_by(
        times.len().min(pos.len()),
        |i| times[i],
        |i| pos[i],
        t,
        max_gap,
    )
}

/// [`interpolate`] over `n` samples read through `time` and `value` (ascending times), so that
/// a caller with its samples in another shape need not copy them.
pub fn interpolate_by(
    n: usize,
    time: impl Fn(usize) -> f64,
    value: impl Fn(usize) -> Vec2,
    t: f64,
    max_gap: f64,
) -> Option<Vec2> {
    const EPS: f64 = 1e-6;
    if n == 0 || t < time(0) - EPS || t > time(n - 1) + EPS {
        return None;
    }
    // First sample at or after t (a binary search, as `partition_point`).
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if time(mid) < t - EPS {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    let i = lo;
    if i < n && (time(i) - t).abs() <= EPS {
        return Some(value(i));
    }
    if i == 0 || i >= n {
        return if i == 0 {
            Some(value(0))
        } else {
            Some(value(n - 1))
        };
    }
    let (t0, t1) = (time(i - 1), time(i));
    if t1 - t0 > max_gap {
        return None;
    }
    let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    Some(value(i - 1).lerp(value(i), f))
}

/// A track resampled onto the grid: positions at `(k0 + j)·dt`, `j = 0..len`.
#[derive(Clone, Debug, PartialEq)]
pub struct GridTrack {
    pub k0: i64,
    pub positions: Vec<Vec2>,
}

impl GridTrack {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// Position at global grid index `k`.
    pub fn at(&self, k: i64) -> Option<Vec2> {
        let j = k - self.k0;
        (j >= 0).then(|| self.positions.get(j as usize).copied())?
    }
    /// Backward-difference velocity at global grid index `k` (needs `k` and `k − 1`).
    pub fn velocity(&self, k: i64, dt: f64) -> Option<Vec2> {
        Some((self.at(k)? - self.at(k - 1)?) * (1.0 / dt))
    }
}

/// Resamples one vessel's samples (sorted by time, any rate) onto the grid by linear
/// interpolation on its timestamps; a gap longer than `max_gap` splits it into several tracks.
pub fn resample(times: &[f64], pos: &[Vec2], dt: f64, max_gap: f64) -> Vec<GridTrack> {
    let n = times.len().min(pos.len());
    let mut out = Vec::new();
    if n == 0 {
        return out;
    }
    // Segments of samples without long gaps.
    let mut start = 0;
    for i in 1..=n {
        if i == n || times[i] - times[i - 1] > max_gap || times[i] <= times[i - 1] {
            let (ts, ps) = (&times[start..i], &pos[start..i]);
            let (ka, kb) = (
                grid_index_ceil(ts[0], dt),
                grid_index_floor(ts[ts.len() - 1], dt),
            );
            if kb >= ka {
                let positions: Vec<Vec2> = (ka..=kb)
                    .filter_map(|k| interpolate(ts, ps, k as f64 * dt, f64::INFINITY))
                    .collect();
                if positions.len() as i64 == kb - ka + 1 {
                    out.push(GridTrack { k0: ka, positions });
                }
            }
            start = i;
        }
    }
    out
}

/// The occupancy patch centred on `center` in the frame of `rot`: `cells × cells` values in
/// [0, 1] (1 = occupied, outside the map = occupied), row-major. In the world frame (the
/// identity) row 0 is the northern edge and column 0 the western edge (an image of the map);
/// in a heading frame row 0 is the port edge and column 0 the edge astern (the same image with
/// the course pointing right). Each cell is the mean of 2 × 2 samples of the map's occupancy
/// grid.
pub fn patch(
    map: &Map,
    center: Vec2,
    rot: &Rotation,
    cells: usize,
    size_m: f64,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.reserve(cells * cells);
    let cell = size_m / cells as f64;
    let half = size_m / 2.0;
    let g = &map.grid;
    let occ = |x: f64, y: f64| -> f32 {
        let fx = (x - g.origin.x) / g.resolution_m;
        let fy = (y - g.origin.y) / g.resolution_m;
        if !(fx >= 0.0 && fy >= 0.0) {
            return 1.0;
        }
        let (i, j) = (fx as usize, fy as usize);
        if i >= g.width || j >= g.height {
            return 1.0;
        }
        if g.occupied[j * g.width + i] {
            1.0
        } else {
            0.0
        }
    };
    const SUB: [(f64, f64); 4] = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)];
    if rot.is_identity() {
        for r in 0..cells {
            // Row 0 is north.
            let y_top = center.y + half - r as f64 * cell;
            for c in 0..cells {
                let x_left = center.x - half + c as f64 * cell;
                let mut s = 0.0;
                for (dx, dy) in SUB {
                    s += occ(x_left + dx * cell, y_top - dy * cell);
                }
                out.push(s * 0.25);
            }
        }
        return;
    }
    for r in 0..cells {
        for c in 0..cells {
            let mut s = 0.0;
            for (dx, dy) in SUB {
                // Along the course (u) and to port (w), then into world axes.
                let u = -half + (c as f64 + dx) * cell;
                let w = half - (r as f64 + dy) * cell;
                let (x, y) = rot.to_world(u, w);
                s += occ(center.x + x, center.y + y);
            }
            out.push(s * 0.25);
        }
    }
}

/// The patch centre of a position: snapped to the nearest multiple of the patch cell size in
/// world coordinates (the vessel stays within half a cell of the centre), so patches, and their
/// embeddings, can be cached per cell. Returns the cell indices.
pub fn patch_cell(p: Vec2, cfg: &FeatureConfig) -> (i64, i64) {
    let cell = cfg.patch_size_m / cfg.patch_cells as f64;
    ((p.x / cell).round() as i64, (p.y / cell).round() as i64)
}

/// The world position of a patch cell index pair (see [`patch_cell`]).
pub fn patch_centre(cell_index: (i64, i64), cfg: &FeatureConfig) -> Vec2 {
    let cell = cfg.patch_size_m / cfg.patch_cells as f64;
    Vec2::new(cell_index.0 as f64 * cell, cell_index.1 as f64 * cell)
}

/// One neighbour at one instant: position and velocity (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    pub id: u64,
    pub position: Vec2,
    pub velocity: Vec2,
}

/// The interaction vector: the `N` nearest neighbours within range (ties by id), each
/// `[Δx/R, Δy/R, Δvx/V, Δvy/V]`, zero-padded, followed by `N` mask values (1 = present).
/// Written into `out` (cleared first), `N·5` values.
pub fn interaction(
    cfg: &FeatureConfig,
    velocity_scale: f64,
    ego_pos: Vec2,
    ego_vel: Vec2,
    others: &mut [Neighbour],
    out: &mut Vec<f32>,
) {
    out.clear();
    let n = cfg.neighbours;
    out.resize(cfg.interaction_dim(), 0.0);
    others.sort_by(|a, b| {
        a.position
            .distance(ego_pos)
            .total_cmp(&b.position.distance(ego_pos))
            .then(a.id.cmp(&b.id))
    });
    let (r, v) = (cfg.neighbour_position_scale_m, velocity_scale);
    let mut slot = 0;
    for o in others.iter() {
        if slot == n {
            break;
        }
        let d = o.position - ego_pos;
        let in_range = d.norm() <= cfg.neighbour_max_range_m;
        if !in_range || !o.velocity.is_finite() {
            continue;
        }
        let dv = o.velocity - ego_vel;
        out[slot * NEIGHBOUR_FEATURES..(slot + 1) * NEIGHBOUR_FEATURES].copy_from_slice(&[
            (d.x / r) as f32,
            (d.y / r) as f32,
            (dv.x / v) as f32,
            (dv.y / v) as f32,
        ]);
        out[n * NEIGHBOUR_FEATURES + slot] = 1.0;
        slot += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_grid_indices() {
        let t = [0.0, 0.1, 0.2, 0.3];
        let p: Vec<Vec2> = t.iter().map(|&s| Vec2::new(s * 2.0, 0.0)).collect();
        assert_eq!(interpolate(&t, &p, 0.15, 1.0), Some(Vec2::new(0.3, 0.0)));
        assert_eq!(interpolate(&t, &p, 0.4, 1.0), None);
        assert_eq!(grid_index_ceil(10000.4, 0.4), 25001);
        assert_eq!(grid_index_floor(10000.4, 0.4), 25001);
        assert_eq!(grid_index_ceil(10000.5, 0.4), 25002);
    }

    #[test]
    fn resampling_splits_at_gaps() {
        let t: Vec<f64> = (0..30)
            .map(|i| i as f64 * 0.1)
            .chain((0..30).map(|i| 10.0 + i as f64 * 0.1))
            .collect();
        let p: Vec<Vec2> = t.iter().map(|&s| Vec2::new(s, 1.0)).collect();
        let tracks = resample(&t, &p, 0.4, 2.0);
        assert_eq!(tracks.len(), 2);
        assert_eq!(tracks[0].k0, 0);
        assert_eq!(tracks[0].len(), 8); // 0.0 … 2.8
        assert_eq!(tracks[1].k0, 25);
        let v = tracks[1].velocity(26, 0.4).unwrap();
        assert!((v.x - 1.0).abs() < 1e-9 && v.y.abs() < 1e-9);
    }

    #[test]
    fn interaction_sorts_masks_and_scales() {
        let cfg = FeatureConfig {
            neighbours: 3,
            ..Default::default()
        };
        let mut others = vec![
            Neighbour {
                id: 7,
                position: Vec2::new(20.0, 0.0),
                velocity: Vec2::new(0.0, 1.0),
            },
            Neighbour {
                id: 3,
                position: Vec2::new(0.0, 10.0),
                velocity: Vec2::new(1.0, 0.0),
            },
            Neighbour {
                id: 9,
                position: Vec2::new(500.0, 0.0),
                velocity: Vec2::new(0.0, 0.0),
            },
        ];
        let mut out = Vec::new();
        interaction(
            &cfg,
            2.0,
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            &mut others,
            &mut out,
        );
        assert_eq!(out.len(), 15);
        assert_eq!(&out[0..4], &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(&out[4..8], &[2.0, 0.0, -0.5, 0.5]);
        assert_eq!(&out[8..12], &[0.0; 4]);
        assert_eq!(&out[12..15], &[1.0, 1.0, 0.0]);
    }
}
