//! The route search: A* with clearance and keep-to-starboard lanes over a coarse copy of the
//! map's distance field, shortened by line of sight.

use super::Route;
use crate::error::WorldError;
use crate::geometry::Vec2;
use crate::grid::{DistanceField, OccupancyGrid};
use crate::map::Map;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Settings of the route search.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteConfig {
    /// Cell size of the search grid, m (default: 0.5).
    pub cell_m: f64,
    /// Hard minimum clearance from obstacles for the route, m (default: hull half-beam + 0.5).
    pub min_clearance_m: f64,
    /// Clearance below which the route pays extra, pulling it towards the middle of a canal, m
    /// (default: min_clearance_m + 4).
    pub preferred_clearance_m: f64,
    /// Keep to starboard: extra cost per metre sailed less than `lane_offset_m` to the starboard
    /// of a canal's centre line, as a fraction of the metre: 0 at the offset, 1 on the centre
    /// line, up to 2 on the port side (default: 1.0; 0 = routes down the middle, as before). See
    /// [`RoutePlanner`].
    pub keep_starboard: f64,
    /// How far to starboard of the centre line the lane runs, m (default: beam + 2).
    pub lane_offset_m: f64,
    /// Water farther than this from every quay is open water, where no side is kept, m
    /// (default: 15).
    pub lane_max_clearance_m: f64,
    /// Obstacles smaller than this (bridge piers, dolphins) are islands inside a fairway, not
    /// its quays: the lanes are laid out as if they were not there, m² (default: 40).
    pub lane_island_max_m2: f64,
}

impl RouteConfig {
    /// Defaults for a vessel of beam `beam_m`.
    pub fn for_beam(beam_m: f64) -> Self {
        let min = 0.5 * beam_m + 0.5;
        Self {
            cell_m: 0.5,
            min_clearance_m: min,
            preferred_clearance_m: min + 4.0,
            keep_starboard: 1.0,
            lane_offset_m: beam_m + 2.0,
            lane_max_clearance_m: 15.0,
            lane_island_max_m2: 40.0,
        }
    }
}

const DIRS: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// A* search grid for one map and clearance.
///
/// **Keeping to starboard.** A route down the middle of a canal sends two vessels meeting head-on
/// along the same line and through the same arch of a bridge, where only one fits (arches of 7 m,
/// hulls of 2 m with 1.5 m margins): the planners must then negotiate who backs off, a joint move
/// that sampling rarely finds, and the pair stalls face to face (the HG dataset experiments
/// 4 and 13). Boatmen keep to the starboard side of a fairway instead (COLREG rule 9), and so do
/// these routes. The lanes are laid out on the distance to the *quays* — every obstacle but the
/// islands smaller than `lane_island_max_m2` (piers), so that the arches of a bridge do not make
/// centre lines of their own: its ridge is the canal's centre line, the gradient of that distance
/// says on which side of it a step lies (the nearest quay on the left of the direction of travel:
/// the port side), and a Dijkstra from the ridge gives the distance `m` to it. A step whose signed
/// offset `o` (+m to starboard, −m to port) is less than `lane_offset_m` costs
/// `keep_starboard × (lane_offset_m − o) / lane_offset_m` (at most twice `keep_starboard`) extra
/// per metre, where the quays are nearer than `lane_max_clearance_m` (in open water no side is
/// kept). Opposite directions get lanes about two beams apart and, at a bridge of several arches,
/// different arches; head-on encounters start port to port.
#[derive(Clone, Debug)]
pub struct RoutePlanner {
    config: RouteConfig,
    origin: Vec2,
    width: usize,
    height: usize,
    /// Clearance at each coarse cell centre, m.
    clearance: Vec<f32>,
    /// Per cell: the gradient of the distance to the quays (length ≤ 1), the distance to the
    /// quays and the distance to the centre line (`f32::INFINITY` on land), m.
    lanes: Vec<Lane>,
}

/// One cell of the lanes' geometry: the gradient of the distance to the quays (length ≤ 1; it
/// points away from the nearest quay), the distance to the quays and the distance to the canal's
/// centre line (`f32::INFINITY` on land), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lane {
    pub gradient: [f32; 2],
    pub quay_m: f32,
    pub centre_m: f32,
}

/// The lanes of a map on a grid (see [`RoutePlanner`]): what the routes keep to starboard on, for
/// anyone else who wants to know which side of a canal a point is on (the planner's
/// keep-to-starboard cost).
#[derive(Clone, Debug, PartialEq)]
pub struct LaneField {
    /// World position of cell (0, 0)'s south-west corner, m.
    pub origin: Vec2,
    pub cell_m: f64,
    pub width: usize,
    pub height: usize,
    /// Row-major, row 0 = south.
    pub lanes: Vec<Lane>,
    /// Water farther than this from every quay is open water, with no lanes, m.
    pub max_clearance_m: f64,
}

impl LaneField {
    /// The lanes of `map` as `config` lays them out (its `cell_m`, `lane_island_max_m2` and
    /// `lane_max_clearance_m`).
    pub fn new(map: &Map, config: &RouteConfig) -> Self {
        let b = map.bounds();
        let width = ((b.width() / config.cell_m).floor() as usize).max(1);
        let height = ((b.height() / config.cell_m).floor() as usize).max(1);
        Self {
            origin: b.min,
            cell_m: config.cell_m,
            width,
            height,
            lanes: RoutePlanner::lanes(map, config, b.min, width, height),
            max_clearance_m: config.lane_max_clearance_m,
        }
    }

    /// How far to starboard of the centre line `p` is for a vessel sailing in the unit direction
    /// `d`, m (negative: on the port side); `None` on land, in open water or off the grid.
    pub fn starboard_offset(&self, p: Vec2, d: Vec2) -> Option<f64> {
        let i = ((p.x - self.origin.x) / self.cell_m).floor();
        let j = ((p.y - self.origin.y) / self.cell_m).floor();
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < self.width && (j as usize) < self.height) {
            return None;
        }
        let lane = self.lanes[j as usize * self.width + i as usize];
        if lane.quay_m as f64 >= self.max_clearance_m || !lane.centre_m.is_finite() {
            return None;
        }
        let [gx, gy] = lane.gradient;
        let port = gx as f64 * d.y - gy as f64 * d.x > 0.0;
        let m = lane.centre_m as f64;
        Some(if port { -m } else { m })
    }
}

/// The occupancy of `grid` without its islands: obstacle components (4-connected) smaller than
/// `max_area_m2` that do not touch the grid's border.
fn without_islands(grid: &OccupancyGrid, max_area_m2: f64) -> OccupancyGrid {
    let (w, h) = (grid.width, grid.height);
    let cell_area = grid.resolution_m * grid.resolution_m;
    let mut out = grid.clone();
    let mut seen = vec![false; w * h];
    let mut stack = Vec::new();
    let mut component = Vec::new();
    for start in 0..w * h {
        if !grid.occupied[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        component.clear();
        let mut border = false;
        while let Some(k) = stack.pop() {
            component.push(k);
            let (i, j) = (k % w, k / w);
            border |= i == 0 || j == 0 || i + 1 == w || j + 1 == h;
            let mut visit = |n: usize| {
                if grid.occupied[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if i > 0 {
                visit(k - 1);
            }
            if i + 1 < w {
                visit(k + 1);
            }
            if j > 0 {
                visit(k - w);
            }
            if j + 1 < h {
                visit(k + w);
            }
        }
        if !border && component.len() as f64 * cell_area < max_area_m2 {
            for &k in &component {
                out.occupied[k] = false;
            }
        }
    }
    out
}

#[derive(Copy, Clone, PartialEq)]
struct Node {
    f: f64,
    k: usize,
}
impl Eq for Node {}
impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then_with(|| o.k.cmp(&self.k))
    }
}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl RoutePlanner {
    pub fn new(map: &Map, config: RouteConfig) -> Self {
        let b = map.bounds();
        let width = ((b.width() / config.cell_m).floor() as usize).max(1);
        let height = ((b.height() / config.cell_m).floor() as usize).max(1);
        let mut clearance = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let c = b.min
                    + Vec2::new(
                        (i as f64 + 0.5) * config.cell_m,
                        (j as f64 + 0.5) * config.cell_m,
                    );
                clearance.push(map.clearance(c) as f32);
            }
        }
        let lanes = Self::lanes(map, &config, b.min, width, height);
        Self {
            config,
            origin: b.min,
            width,
            height,
            clearance,
            lanes,
        }
    }

    /// The lanes' geometry on the search grid (see [`RoutePlanner`]).
    fn lanes(
        map: &Map,
        config: &RouteConfig,
        origin: Vec2,
        width: usize,
        height: usize,
    ) -> Vec<Lane> {
        let quays = DistanceField::from_grid_open_edges(&without_islands(
            &map.grid,
            config.lane_island_max_m2,
        ));
        let cell = config.cell_m;
        let quay: Vec<f32> = (0..width * height)
            .map(|k| {
                let c = origin
                    + Vec2::new(
                        ((k % width) as f64 + 0.5) * cell,
                        ((k / width) as f64 + 0.5) * cell,
                    );
                quays.distance(c) as f32
            })
            .collect();
        let mut lanes: Vec<Lane> = quay
            .iter()
            .map(|&q| Lane {
                gradient: [0.0; 2],
                quay_m: q,
                centre_m: f32::INFINITY,
            })
            .collect();
        let mut heap = BinaryHeap::new();
        let h = (2.0 * cell) as f32;
        for j in 1..height.saturating_sub(1) {
            for i in 1..width.saturating_sub(1) {
                let k = j * width + i;
                if quay[k] <= 0.0 {
                    continue;
                }
                let gx = (quay[k + 1] - quay[k - 1]) / h;
                let gy = (quay[k + width] - quay[k - width]) / h;
                let n = gx.hypot(gy);
                let s = if n > 1.0 { 1.0 / n } else { 1.0 };
                lanes[k].gradient = [gx * s, gy * s];
                // The ridge of the distance field: its central differences nearly cancel.
                if n < 0.75 {
                    lanes[k].centre_m = 0.0;
                    heap.push(Node { f: 0.0, k });
                }
            }
        }
        // Distance to the centre line through the water (8-neighbour Dijkstra).
        while let Some(Node { f, k }) = heap.pop() {
            if f > lanes[k].centre_m as f64 {
                continue;
            }
            let (i, j) = ((k % width) as i64, (k / width) as i64);
            for (di, dj) in DIRS {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= width as i64 || nj >= height as i64 {
                    continue;
                }
                let nk = nj as usize * width + ni as usize;
                if quay[nk] <= 0.0 {
                    continue;
                }
                let len = if di != 0 && dj != 0 {
                    cell * std::f64::consts::SQRT_2
                } else {
                    cell
                };
                let nf = f + len;
                if nf < lanes[nk].centre_m as f64 {
                    lanes[nk].centre_m = nf as f32;
                    heap.push(Node { f: nf, k: nk });
                }
            }
        }
        lanes
    }

    /// Extra cost per metre of sailing through cell `k` in the unit direction `d`, for keeping
    /// to starboard (see [`RoutePlanner`]).
    fn port_side(&self, k: usize, d: Vec2) -> f64 {
        let lane = self.lanes[k];
        let target = self.config.lane_offset_m;
        if self.config.keep_starboard <= 0.0
            || target <= 0.0
            || lane.quay_m as f64 >= self.config.lane_max_clearance_m
            || !lane.centre_m.is_finite()
        {
            return 0.0;
        }
        let [gx, gy] = lane.gradient;
        // Right normal of d: (d.y, −d.x). The distance to the quays growing to the right means
        // the nearest quay is on the left: the port side.
        let port = gx as f64 * d.y - gy as f64 * d.x > 0.0;
        let m = lane.centre_m as f64;
        let offset = if port { -m } else { m };
        self.config.keep_starboard * ((target - offset) / target).clamp(0.0, 2.0)
    }

    pub fn config(&self) -> &RouteConfig {
        &self.config
    }

    fn center(&self, k: usize) -> Vec2 {
        let (i, j) = (k % self.width, k / self.width);
        self.origin
            + Vec2::new(
                (i as f64 + 0.5) * self.config.cell_m,
                (j as f64 + 0.5) * self.config.cell_m,
            )
    }

    fn cell(&self, p: Vec2) -> Option<usize> {
        let fx = ((p.x - self.origin.x) / self.config.cell_m).floor();
        let fy = ((p.y - self.origin.y) / self.config.cell_m).floor();
        if fx < 0.0 || fy < 0.0 || fx >= self.width as f64 || fy >= self.height as f64 {
            return None;
        }
        Some(fy as usize * self.width + fx as usize)
    }

    fn passable(&self, k: usize) -> bool {
        self.clearance[k] as f64 >= self.config.min_clearance_m
    }

    /// The passable cell nearest to `p` within 3 m (start/goal may sit closer to a quay than the
    /// route's clearance).
    fn entry_cell(&self, p: Vec2) -> Option<usize> {
        let k0 = self.cell(p)?;
        if self.passable(k0) {
            return Some(k0);
        }
        let reach = (3.0 / self.config.cell_m).ceil() as i64;
        let (i0, j0) = ((k0 % self.width) as i64, (k0 / self.width) as i64);
        let mut best: Option<(f64, usize)> = None;
        for dj in -reach..=reach {
            for di in -reach..=reach {
                let (i, j) = (i0 + di, j0 + dj);
                if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
                    continue;
                }
                let k = j as usize * self.width + i as usize;
                if self.passable(k) {
                    let d = self.center(k).distance(p);
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, k));
                    }
                }
            }
        }
        best.map(|(_, k)| k)
    }

    /// The route from `start` to `goal`, or an error saying why there is none.
    pub fn plan(&self, start: Vec2, goal: Vec2) -> Result<Route, WorldError> {
        let no_route = |why: String| WorldError::Simulation {
            message: format!(
                "no route from ({:.1}, {:.1}) to ({:.1}, {:.1}): {why}",
                start.x, start.y, goal.x, goal.y
            ),
        };
        let s = self
            .entry_cell(start)
            .ok_or_else(|| no_route("the start is not in open water".into()))?;
        let g = self
            .entry_cell(goal)
            .ok_or_else(|| no_route("the goal is not in open water".into()))?;
        let n = self.width * self.height;
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut heap = BinaryHeap::new();
        let goal_c = self.center(g);
        cost[s] = 0.0;
        heap.push(Node {
            f: self.center(s).distance(goal_c),
            k: s,
        });
        let cell = self.config.cell_m;
        let pref = self.config.preferred_clearance_m;
        let span = (pref - self.config.min_clearance_m).max(1e-6);
        while let Some(Node { k, .. }) = heap.pop() {
            if k == g {
                break;
            }
            let (i, j) = ((k % self.width) as i64, (k / self.width) as i64);
            for (di, dj) in DIRS {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= self.width as i64 || nj >= self.height as i64 {
                    continue;
                }
                let nk = nj as usize * self.width + ni as usize;
                if !self.passable(nk) {
                    continue;
                }
                let len = if di != 0 && dj != 0 {
                    cell * std::f64::consts::SQRT_2
                } else {
                    cell
                };
                let c = self.clearance[nk] as f64;
                let dir = Vec2::new(di as f64, dj as f64) * (cell / len);
                let penalty = 2.0 * ((pref - c) / span).clamp(0.0, 1.0) + self.port_side(nk, dir);
                let nc = cost[k] + len * (1.0 + penalty);
                if nc < cost[nk] {
                    cost[nk] = nc;
                    parent[nk] = k;
                    heap.push(Node {
                        f: nc + self.center(nk).distance(goal_c),
                        k: nk,
                    });
                }
            }
        }
        if !cost[g].is_finite() {
            return Err(no_route(format!(
                "start and goal are not connected by water at least {:.1} m from obstacles",
                self.config.min_clearance_m
            )));
        }
        let mut cells = vec![g];
        while let Some(&k) = cells.last() {
            if k == s {
                break;
            }
            cells.push(parent[k]);
        }
        cells.reverse();
        let mut raw: Vec<Vec2> = Vec::with_capacity(cells.len() + 2);
        raw.push(start);
        raw.extend(cells.iter().map(|&k| self.center(k)));
        raw.push(goal);
        Ok(Route::from_points(self.shorten(&raw)))
    }

    /// Greedy line-of-sight shortening that never cuts closer to a quay than the raw path did
    /// (or than the preferred clearance, whichever is smaller), nor farther onto the port side.
    fn shorten(&self, raw: &[Vec2]) -> Vec<Vec2> {
        let clearance_at = |p: Vec2| -> f64 {
            self.cell(p)
                .map(|k| self.clearance[k] as f64)
                .unwrap_or(f64::NEG_INFINITY)
        };
        let side_at = |p: Vec2, d: Vec2| -> f64 {
            let n = d.norm();
            match self.cell(p) {
                Some(k) if n > 1e-9 => self.port_side(k, d * (1.0 / n)),
                _ => 0.0,
            }
        };
        // The raw path's keep-to-starboard cost from its start to each point (what A* paid).
        let mut raw_side = vec![0.0f64; raw.len()];
        for m in 1..raw.len() {
            let d = raw[m] - raw[m - 1];
            raw_side[m] = raw_side[m - 1] + d.norm() * side_at(raw[m], d);
        }
        let mut out = vec![raw[0]];
        let mut i = 0;
        while i < raw.len() - 1 {
            let mut best = i + 1;
            let mut min_raw = f64::INFINITY;
            for j in (i + 1)..raw.len() {
                min_raw = min_raw.min(clearance_at(raw[j]));
                let need = min_raw.min(self.config.preferred_clearance_m);
                let (a, b) = (raw[i], raw[j]);
                let steps = ((a.distance(b) / (0.5 * self.config.cell_m)).ceil() as usize).max(1);
                let step_len = a.distance(b) / steps as f64;
                // A shortcut keeps the raw path's clearance and pays no more for sailing off its
                // lane than the raw path did (keeping to starboard, see `RoutePlanner`).
                let mut side = 0.0;
                let ok = (1..=steps).all(|t| {
                    let p = a.lerp(b, t as f64 / steps as f64);
                    side += step_len * side_at(p, b - a);
                    t == steps || clearance_at(p) >= need - 1e-6
                }) && side <= raw_side[j] - raw_side[i] + 0.25;
                if ok {
                    best = j;
                } else if j > i + 40 {
                    break;
                }
            }
            out.push(raw[best]);
            i = best;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::tests::straight;
    use crate::route::RouteFollower;

    #[test]
    fn straight_canal_route_is_straight_and_clear() {
        let m = straight();
        // Down the middle (no lanes): the route is the straight line.
        let rp = RoutePlanner::new(
            &m,
            RouteConfig {
                keep_starboard: 0.0,
                ..RouteConfig::for_beam(2.0)
            },
        );
        let r = rp
            .plan(Vec2::new(8.0, 20.0), Vec2::new(92.0, 20.0))
            .unwrap();
        assert!((r.length() - 84.0).abs() < 1.0, "{}", r.length());
        for w in r.points.windows(2) {
            assert!(m.segment_clearance(w[0], w[1]) >= 1.5);
        }
        let mut f = RouteFollower::new(r);
        let g = f.local_goal(Vec2::new(20.0, 21.0), 15.0);
        assert!(
            (g.x - 35.0).abs() < 0.6 && (g.y - 20.0).abs() < 0.6,
            "{g:?}"
        );
        let g = f.local_goal(Vec2::new(85.0, 20.0), 15.0);
        assert_eq!(g, Vec2::new(92.0, 20.0));
    }

    /// The route's y where it crosses `x` (its first crossing).
    fn y_at(r: &Route, x: f64) -> f64 {
        for w in r.points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a.x - x) * (b.x - x) <= 0.0 && a.x != b.x {
                return a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x);
            }
        }
        f64::NAN
    }

    #[test]
    fn routes_keep_to_starboard() {
        let m = straight();
        let rp = RoutePlanner::new(&m, RouteConfig::for_beam(2.0));
        let (west, east) = (Vec2::new(8.0, 20.0), Vec2::new(92.0, 20.0));
        let eastbound = rp.plan(west, east).unwrap();
        let westbound = rp.plan(east, west).unwrap();
        // The canal's centre line is y = 20 (quays at 8 and 32); the lanes run at least
        // lane_offset_m = 4 m to starboard of it (south for eastbound, north for westbound) and
        // keep the preferred clearance of 5.5 m from the quays.
        for x in [25.0, 40.0] {
            let (ye, yw) = (y_at(&eastbound, x), y_at(&westbound, x));
            assert!(
                (13.4..=16.1).contains(&ye),
                "eastbound at x = {x}: y = {ye}"
            );
            assert!(
                (23.9..=26.6).contains(&yw),
                "westbound at x = {x}: y = {yw}"
            );
        }
        // Still clear of the quays and not much longer than the straight line (westbound swings
        // round the pier on the north quay: 90.7 m).
        for r in [&eastbound, &westbound] {
            assert!(r.length() < 84.0 + 8.0, "{}", r.length());
            for w in r.points.windows(2) {
                assert!(m.segment_clearance(w[0], w[1]) >= 1.5 - 1e-6);
            }
        }
    }

    #[test]
    fn opposite_directions_take_different_arches_of_a_bridge() {
        // Herengracht's bridge west of the junction: three arches of 7 m between piers at
        // y ≈ 17.5–19 and 26–27.5 (x ≈ 64–70). Down the middle, both directions took the middle
        // arch, where only one vessel fits, and met in it face to face.
        let m = crate::shipped::load_shipped("herengracht", None).unwrap();
        let rp = RoutePlanner::new(&m, RouteConfig::for_beam(2.0));
        let (a, b) = (Vec2::new(40.0, 22.0), Vec2::new(110.0, 21.0));
        let arch = |y: f64| -> usize {
            if y < 17.5 {
                0
            } else if y < 26.5 {
                1
            } else {
                2
            }
        };
        let eastbound = arch(y_at(&rp.plan(a, b).unwrap(), 67.0));
        let westbound = arch(y_at(&rp.plan(b, a).unwrap(), 67.0));
        assert_ne!(eastbound, westbound);
        assert!(
            eastbound < westbound,
            "eastbound keeps south, westbound north"
        );
        let mid = RoutePlanner::new(
            &m,
            RouteConfig {
                keep_starboard: 0.0,
                ..RouteConfig::for_beam(2.0)
            },
        );
        assert_eq!(arch(y_at(&mid.plan(a, b).unwrap(), 67.0)), 1);
        assert_eq!(arch(y_at(&mid.plan(b, a).unwrap(), 67.0)), 1);
    }

    /// An L-shaped canal, 10 m wide: east along y ∈ [0, 10] to x = 40, then north along
    /// x ∈ [30, 40]. The inner quay corner is at (30, 10).
    const L_BEND: &str = r#"
code = "LB"
name = "l-bend"
description = "A 90° bend (test fixture)"
width_m = 50.0
height_m = 50.0
[[water]]
name = "canal"
points = [[0.0, 0.0], [40.0, 0.0], [40.0, 45.0], [30.0, 45.0], [30.0, 10.0], [0.0, 10.0], [0.0, 0.0]]
"#;

    #[test]
    fn local_goal_in_sight_never_lies_behind_a_corner() {
        let m = Map::from_toml_str(L_BEND, "l-bend.toml", Some(0.1)).unwrap();
        // A route hugging the inner corner (clearance 1.5 m there, as shortening allows).
        let route = Route::from_points(vec![
            Vec2::new(5.0, 5.0),
            Vec2::new(28.94, 8.94),
            Vec2::new(31.06, 11.06),
            Vec2::new(35.0, 40.0),
        ]);
        let mut f = RouteFollower::new(route);
        // The vessel is wide of the corner, 3 m short of it along the route.
        let p = Vec2::new(26.0, 6.0);
        f.update(p);
        // The point 15 m ahead along the route is behind the quay corner: the chord crosses land.
        let ahead = f.goal_ahead(15.0);
        assert!(m.segment_clearance(p, ahead) < 0.0, "{ahead:?}");
        // The goal in sight is within 15 m, and the straight line to it stays 2 m from the quays
        // (or as close as its ends are).
        let g = f.goal_in_sight(&m, p, 15.0, 2.0, 0.5, true);
        assert!(g.distance(p) <= 15.0 + 1e-9, "{g:?}");
        let need = 2.0f64.min(m.clearance(p)).min(m.clearance(g));
        assert!(m.segment_clearance(p, g) >= need - 0.05, "{g:?}");
        // …and it still leads along the route (not back to the start).
        assert!(
            f.route.project(g, 0.0, f.route.length()) > f.progress_m,
            "{g:?}"
        );
        // In a straight reach the goal in sight is the point r_pg ahead.
        let mut f = RouteFollower::new(Route::from_points(vec![
            Vec2::new(2.0, 5.0),
            Vec2::new(38.0, 5.0),
        ]));
        let p = Vec2::new(10.0, 5.0);
        f.update(p);
        let g = f.goal_in_sight(&m, p, 15.0, 2.0, 0.5, true);
        assert!(g.distance(Vec2::new(25.0, 5.0)) < 1e-6, "{g:?}");
    }

    const BRIDGE: &str = r#"
code = "BR"
name = "bridge"
description = "A 17 m canal under a bridge of two 7.5 m arches (test fixture)"
width_m = 60.0
height_m = 17.0
[[water]]
name = "canal"
points = [[0.0, 0.0], [60.0, 0.0], [60.0, 17.0], [0.0, 17.0], [0.0, 0.0]]
[[obstacle]]
name = "pier"
kind = "pier"
points = [[27.0, 7.5], [33.0, 7.5], [33.0, 9.5], [27.0, 9.5], [27.0, 7.5]]
"#;

    #[test]
    fn a_vessel_in_the_other_arch_rejoins_its_route_through_its_own() {
        let m = Map::from_toml_str(BRIDGE, "bridge.toml", Some(0.1)).unwrap();
        // Westbound through the north arch (y = 13); the vessel was pushed into the south arch.
        let route = Route::from_points(vec![Vec2::new(55.0, 13.0), Vec2::new(5.0, 13.0)]);
        let mut f = RouteFollower::new(route);
        let p = Vec2::new(30.0, 4.0);
        f.update(p);
        let (radius, clearance, step) = (15.0, 2.0, 0.5);
        // No route point within 15 m is in sight past the pier: the old fallback is the route
        // point nearest to the vessel, behind the pier.
        let old = f.goal_in_sight(&m, p, radius, clearance, step, false);
        assert!(old.distance(Vec2::new(30.0, 13.0)) < 1e-6, "{old:?}");
        assert!(m.segment_clearance(p, old) < 0.0, "{old:?}");
        // The rejoin waypoint: in sight, west of the bridge through the south arch, and a route
        // point farther along than the progress is in sight from it.
        let q = f.goal_in_sight(&m, p, radius, clearance, step, true);
        assert_eq!(Some(q), f.rejoin_waypoint(&m, p, radius, clearance, step));
        assert!(q.distance(p) <= radius + 1e-9, "{q:?}");
        assert!(q.x < 27.0, "{q:?}");
        let need = clearance.min(m.clearance(p)).min(m.clearance(q));
        assert!(m.segment_clearance(p, q) >= need - 0.05, "{q:?}");
        let sees = (0..=50).any(|i| {
            let g = f.route.point_at(f.progress_m + i as f64);
            let need = clearance.min(m.clearance(q)).min(m.clearance(g));
            i > 0 && m.segment_clearance(q, g) >= need - 0.05
        });
        assert!(sees, "{q:?}");
        // With the route in sight the rejoin changes nothing: the farthest point in sight.
        let p = Vec2::new(40.0, 13.0);
        f.update(p);
        let g = f.goal_in_sight(&m, p, radius, clearance, step, true);
        assert!(g.distance(Vec2::new(25.0, 13.0)) < 1e-6, "{g:?}");
    }

    #[test]
    fn no_route_through_land() {
        let m = straight();
        let rp = RoutePlanner::new(&m, RouteConfig::for_beam(2.0));
        let e = rp
            .plan(Vec2::new(8.0, 20.0), Vec2::new(50.0, 2.0))
            .unwrap_err();
        assert!(e.to_string().contains("not in open water"), "{e}");
    }
}
