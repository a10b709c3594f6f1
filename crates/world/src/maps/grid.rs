//! Occupancy grid and signed Euclidean distance field of a map.
//!
//! Cell `(i, j)` (column i, row j) covers `[ox + i·res, ox + (i+1)·res] × [oy + j·res, …]`; row 0 is
//! the southern edge. The distance field holds, at every cell centre, the distance in metres to the
//! nearest obstacle: for a free cell, the distance to the nearest occupied cell's centre minus half
//! a cell (≈ the distance to the obstacle's boundary), capped by the distance to the map's edge
//! (outside the map counts as obstacle); for an occupied cell, minus the distance to the nearest
//! free cell (so the field is signed, negative inside obstacles). Queries interpolate bilinearly.

use crate::geometry::Vec2;

/// Boolean occupancy on a regular grid.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    /// World position of the grid's south-west corner, m.
    pub origin: Vec2,
    /// Cell size, m.
    pub resolution_m: f64,
    pub width: usize,
    pub height: usize,
    /// Row-major from the south row, `true` = obstacle.
    pub occupied: Vec<bool>,
}

impl OccupancyGrid {
    pub fn new(origin: Vec2, resolution_m: f64, width: usize, height: usize) -> Self {
        Self {
            origin,
            resolution_m,
            width,
            height,
            occupied: vec![true; width * height],
        }
    }
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.width + i
    }
    pub fn cell_center(&self, i: usize, j: usize) -> Vec2 {
        Vec2::new(
            self.origin.x + (i as f64 + 0.5) * self.resolution_m,
            self.origin.y + (j as f64 + 0.5) * self.resolution_m,
        )
    }
    /// The cell containing `p`, if inside the grid.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let fx = (p.x - self.origin.x) / self.resolution_m;
        let fy = (p.y - self.origin.y) / self.resolution_m;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (i, j) = (fx as usize, fy as usize);
        (i < self.width && j < self.height).then_some((i, j))
    }
    /// Whether `p` lies in an obstacle or outside the grid.
    pub fn is_occupied(&self, p: Vec2) -> bool {
        match self.cell_of(p) {
            Some((i, j)) => self.occupied[self.index(i, j)],
            None => true,
        }
    }
    pub fn extent(&self) -> Vec2 {
        Vec2::new(
            self.width as f64 * self.resolution_m,
            self.height as f64 * self.resolution_m,
        )
    }
    pub fn free_fraction(&self) -> f64 {
        let free = self.occupied.iter().filter(|o| !**o).count();
        free as f64 / self.occupied.len().max(1) as f64
    }
}

/// Signed distance to the nearest obstacle at every cell centre, m (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceField {
    pub origin: Vec2,
    pub resolution_m: f64,
    pub width: usize,
    pub height: usize,
    pub values: Vec<f32>,
}

impl DistanceField {
    /// Computes the exact field of `grid` (Felzenszwalb–Huttenlocher squared EDT, O(cells)). The
    /// grid's border counts as an obstacle.
    pub fn from_grid(grid: &OccupancyGrid) -> Self {
        Self::compute(grid, true)
    }

    /// Like [`Self::from_grid`], but the grid's border is not an obstacle: water that leaves the
    /// map (a canal cut by the map's edge) goes on beyond it.
    pub fn from_grid_open_edges(grid: &OccupancyGrid) -> Self {
        Self::compute(grid, false)
    }

    fn compute(grid: &OccupancyGrid, border_is_obstacle: bool) -> Self {
        let (w, h, res) = (grid.width, grid.height, grid.resolution_m);
        let to_obstacle = squared_edt(w, h, |k| grid.occupied[k]);
        let to_free = squared_edt(w, h, |k| !grid.occupied[k]);
        let ext = grid.extent();
        let mut values = vec![0f32; w * h];
        for j in 0..h {
            for i in 0..w {
                let k = j * w + i;
                let v = if grid.occupied[k] {
                    -((to_free[k].sqrt() - 0.5) * res)
                } else {
                    let c = Vec2::new((i as f64 + 0.5) * res, (j as f64 + 0.5) * res);
                    let edge = if border_is_obstacle {
                        c.x.min(ext.x - c.x).min(c.y).min(ext.y - c.y)
                    } else {
                        f64::INFINITY
                    };
                    ((to_obstacle[k].sqrt() - 0.5) * res).min(edge)
                };
                values[k] = v as f32;
            }
        }
        Self {
            origin: grid.origin,
            resolution_m: res,
            width: w,
            height: h,
            values,
        }
    }

    pub fn at_cell(&self, i: usize, j: usize) -> f32 {
        self.values[j * self.width + i]
    }

    /// Bilinearly interpolated signed distance at `p`, m. Outside the grid the value keeps falling
    /// with the distance to the grid, so the outside is an obstacle.
    pub fn distance(&self, p: Vec2) -> f64 {
        let res = self.resolution_m;
        let fx = (p.x - self.origin.x) / res - 0.5;
        let fy = (p.y - self.origin.y) / res - 0.5;
        let max_x = (self.width - 1) as f64;
        let max_y = (self.height - 1) as f64;
        let cx = fx.clamp(0.0, max_x);
        let cy = fy.clamp(0.0, max_y);
        let outside = ((fx - cx).hypot(fy - cy)) * res;
        let i0 = cx.floor() as usize;
        let j0 = cy.floor() as usize;
        let i1 = (i0 + 1).min(self.width - 1);
        let j1 = (j0 + 1).min(self.height - 1);
        let tx = cx - i0 as f64;
        let ty = cy - j0 as f64;
        let v00 = self.at_cell(i0, j0) as f64;
        let v10 = self.at_cell(i1, j0) as f64;
        let v01 = self.at_cell(i0, j1) as f64;
        let v11 = self.at_cell(i1, j1) as f64;
        let v = (v00 * (1.0 - tx) + v10 * tx) * (1.0 - ty) + (v01 * (1.0 - tx) + v11 * tx) * ty;
        if outside > 0.0 {
            v.min(0.0) - outside
        } else {
            v
        }
    }
}

/// Squared Euclidean distance (in cells) from every cell to the nearest cell where `is_site` holds;
/// `f64::INFINITY`-like large values where there is no site at all.
fn squared_edt(w: usize, h: usize, is_site: impl Fn(usize) -> bool) -> Vec<f64> {
    const INF: f64 = 1e20;
    let mut grid: Vec<f64> = (0..w * h)
        .map(|k| if is_site(k) { 0.0 } else { INF })
        .collect();
    let n = w.max(h);
    let mut f = vec![0.0; n];
    let mut d = vec![0.0; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0; n + 1];
    // Columns.
    for i in 0..w {
        for j in 0..h {
            f[j] = grid[j * w + i];
        }
        edt_1d(&f[..h], &mut d[..h], &mut v, &mut z);
        for j in 0..h {
            grid[j * w + i] = d[j];
        }
    }
    // Rows.
    for j in 0..h {
        f[..w].copy_from_slice(&grid[j * w..(j + 1) * w]);
        edt_1d(&f[..w], &mut d[..w], &mut v, &mut z);
        grid[j * w..(j + 1) * w].copy_from_slice(&d[..w]);
    }
    grid
}

/// 1-D squared distance transform of sampled function `f` (lower envelope of parabolas).
fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s =
                ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
            } else if s <= z[k] {
                // k == 0 and the new parabola dominates everywhere.
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f64 - p as f64;
        *dq = dx * dx + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn brute_force(grid: &OccupancyGrid) -> Vec<f32> {
        let res = grid.resolution_m;
        let ext = grid.extent();
        let mut out = vec![0f32; grid.width * grid.height];
        for j in 0..grid.height {
            for i in 0..grid.width {
                let k = grid.index(i, j);
                let c = grid.cell_center(i, j) - grid.origin;
                let mut best = f64::INFINITY;
                for jj in 0..grid.height {
                    for ii in 0..grid.width {
                        if grid.occupied[grid.index(ii, jj)] != grid.occupied[k] {
                            best = best.min(c.distance(grid.cell_center(ii, jj) - grid.origin));
                        }
                    }
                }
                let v = if grid.occupied[k] {
                    -(best - 0.5 * res)
                } else {
                    (best - 0.5 * res).min(c.x.min(ext.x - c.x).min(c.y).min(ext.y - c.y))
                };
                out[k] = v as f32;
            }
        }
        out
    }

    #[test]
    fn distance_field_matches_brute_force() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        // Non-square on purpose: a known pitfall of some EDT crates.
        let mut grid = OccupancyGrid::new(Vec2::new(-1.0, 2.0), 0.25, 37, 23);
        for (k, o) in grid.occupied.iter_mut().enumerate() {
            let (i, j) = (k % 37, k / 37);
            let blob = (i as i64 - 20).pow(2) + (j as i64 - 8).pow(2) < 20;
            *o = blob || rng.random_range(0.0..1.0) < 0.03;
        }
        let field = DistanceField::from_grid(&grid);
        let brute = brute_force(&grid);
        for (k, (a, b)) in field.values.iter().zip(&brute).enumerate() {
            assert!((a - b).abs() < 1e-5, "cell {k}: edt {a} brute {b}");
        }
    }

    #[test]
    fn interpolation_and_outside() {
        let mut grid = OccupancyGrid::new(Vec2::ZERO, 1.0, 10, 10);
        grid.occupied.iter_mut().for_each(|o| *o = false);
        let field = DistanceField::from_grid(&grid);
        // Centre of a 10 m open square: 5 m from the edge... at cell centres 4.5 m.
        assert!((field.distance(Vec2::new(4.5, 4.5)) - 4.5).abs() < 1e-9);
        assert!((field.distance(Vec2::new(2.0, 5.0)) - 2.0).abs() < 1e-9);
        assert!(field.distance(Vec2::new(-3.0, 5.0)) < -3.0);
        assert!(grid.is_occupied(Vec2::new(-0.1, 1.0)));
        assert!(!grid.is_occupied(Vec2::new(0.1, 1.0)));
    }
}
