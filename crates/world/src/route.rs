//! Global routes: A* on a coarse copy of the map's distance field that keeps clearance from quays,
//! shortened by line-of-sight, and the "point r_pg ahead along the route" used as local goal.
//!
//! Lives in the world crate (not the planner) because scenario sampling must know that a route
//! exists and the episode timeout depends on its length.

use crate::error::WorldError;
use crate::geometry::{Vec2, point_segment_distance};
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
}

impl RouteConfig {
    /// Defaults for a vessel of beam `beam_m`.
    pub fn for_beam(beam_m: f64) -> Self {
        let min = 0.5 * beam_m + 0.5;
        Self {
            cell_m: 0.5,
            min_clearance_m: min,
            preferred_clearance_m: min + 4.0,
        }
    }
}

/// A polyline from start to goal with its cumulative arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    pub points: Vec<Vec2>,
    /// `cumulative[i]` = arc length from the start to `points[i]`, m.
    pub cumulative: Vec<f64>,
}

impl Route {
    pub fn from_points(points: Vec<Vec2>) -> Route {
        let mut cumulative = Vec::with_capacity(points.len());
        let mut s = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                s += p.distance(points[i - 1]);
            }
            cumulative.push(s);
        }
        Route { points, cumulative }
    }

    pub fn length(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    pub fn goal(&self) -> Vec2 {
        self.points.last().copied().unwrap_or_default()
    }

    /// The point at arc length `s` (clamped to the route).
    pub fn point_at(&self, s: f64) -> Vec2 {
        if self.points.len() < 2 {
            return self.goal();
        }
        let s = s.clamp(0.0, self.length());
        let i = match self.cumulative.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => return self.points[i],
            Err(i) => i.clamp(1, self.points.len() - 1),
        };
        let (a, b) = (self.points[i - 1], self.points[i]);
        let seg = self.cumulative[i] - self.cumulative[i - 1];
        if seg <= 0.0 {
            return b;
        }
        a.lerp(b, (s - self.cumulative[i - 1]) / seg)
    }

    /// Arc length of the point of the route closest to `p`, searching only the part with arc length
    /// in `[from_s, to_s]` (pass the whole range for a global projection).
    pub fn project(&self, p: Vec2, from_s: f64, to_s: f64) -> f64 {
        if self.points.len() < 2 {
            return 0.0;
        }
        let mut best = (f64::INFINITY, 0.0);
        for i in 1..self.points.len() {
            if self.cumulative[i] < from_s || self.cumulative[i - 1] > to_s {
                continue;
            }
            let (a, b) = (self.points[i - 1], self.points[i]);
            let ab = b - a;
            let len2 = ab.norm_sq();
            let t = if len2 > 0.0 {
                ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = point_segment_distance(p, a, b);
            if d < best.0 {
                best = (d, self.cumulative[i - 1] + t * len2.sqrt());
            }
        }
        best.1
    }
}

/// Follows a route: remembers the progress so that projections cannot jump across a U-bend.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteFollower {
    pub route: Route,
    /// Arc length reached so far, m.
    pub progress_m: f64,
}

impl RouteFollower {
    pub fn new(route: Route) -> Self {
        Self {
            route,
            progress_m: 0.0,
        }
    }

    /// Updates the progress with the vessel's position; returns it.
    pub fn update(&mut self, p: Vec2) -> f64 {
        let s = self
            .route
            .project(p, self.progress_m - 10.0, self.progress_m + 30.0);
        self.progress_m = self.progress_m.max(s);
        self.progress_m
    }

    /// The local goal: `radius_m` ahead of the vessel's progress along the route (the goal itself
    /// when closer).
    pub fn local_goal(&mut self, p: Vec2, radius_m: f64) -> Vec2 {
        let s = self.update(p);
        self.route.point_at(s + radius_m)
    }

    /// The point `radius_m` ahead of the current progress, without updating it.
    pub fn goal_ahead(&self, radius_m: f64) -> Vec2 {
        self.route.point_at(self.progress_m + radius_m)
    }

    /// The local goal of a vessel at `p` that it can sail to in a straight line: the farthest
    /// point of the route, searched every `step_m` of arc length from `radius_m` ahead of the
    /// progress back to `radius_m` behind it, that lies within `radius_m` of `p` and whose segment
    /// from `p` keeps at least `clearance_m` from every obstacle (or as much as the nearer of its
    /// two ends has: a vessel or a goal already closer to a quay may still sail along it).
    ///
    /// Why not [`Self::goal_ahead`]: at a sharp bend the point r_pg ahead along the route lies
    /// behind the quay corner; tracking it pulls the vessel straight into the corner, where the
    /// static-obstacle cost holds it at the free point nearest the goal for good (HG-014). A goal in
    /// sight is one the tracking term can reach without crossing land. The search goes back to
    /// `radius_m` behind the progress because progress can jump ahead of the vessel (it follows
    /// the nearest route point within 30 m ahead) and never decreases. Without any point in sight
    /// (a vessel pushed off its route), the route point nearest to the vessel is the goal.
    pub fn goal_in_sight(
        &self,
        map: &Map,
        p: Vec2,
        radius_m: f64,
        clearance_m: f64,
        step_m: f64,
    ) -> Vec2 {
        let end = self.route.length();
        let hi = (self.progress_m + radius_m).min(end);
        let lo = (self.progress_m - radius_m).max(0.0);
        let step = step_m.max(0.05);
        let own = map.clearance(p);
        let n = ((hi - lo) / step).ceil() as usize;
        for k in 0..=n {
            let s = (hi - k as f64 * step).max(lo);
            let g = self.route.point_at(s);
            if g.distance(p) > radius_m + 1e-9 {
                continue;
            }
            let need = clearance_m.min(own).min(map.clearance(g));
            if segment_clear(map, p, g, need) {
                return g;
            }
        }
        let s = self.route.project(p, lo, hi);
        self.route.point_at(s)
    }

    /// Route length still to go, m.
    pub fn remaining_m(&self) -> f64 {
        (self.route.length() - self.progress_m).max(0.0)
    }
}

/// Whether the segment `a`–`b` keeps at least `need` from every obstacle. Walks it by sphere
/// tracing: the clearance is 1-Lipschitz, so from a point with clearance c the next c − need
/// metres are clear too; steps are at least half a map cell (the resolution of the field).
fn segment_clear(map: &Map, a: Vec2, b: Vec2, need: f64) -> bool {
    let len = a.distance(b);
    let min_step = 0.5 * map.grid.resolution_m;
    let mut t = 0.0;
    loop {
        let c = map.clearance(a.lerp(b, if len > 0.0 { t / len } else { 0.0 }));
        if c < need - 1e-6 {
            return false;
        }
        if t >= len {
            return true;
        }
        t = (t + (c - need).max(min_step)).min(len);
    }
}

/// A* search grid for one map and clearance.
#[derive(Clone, Debug)]
pub struct RoutePlanner {
    config: RouteConfig,
    origin: Vec2,
    width: usize,
    height: usize,
    /// Clearance at each coarse cell centre, m.
    clearance: Vec<f32>,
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
        Self {
            config,
            origin: b.min,
            width,
            height,
            clearance,
        }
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
                let penalty = 2.0 * ((pref - c) / span).clamp(0.0, 1.0);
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
    /// (or than the preferred clearance, whichever is smaller).
    fn shorten(&self, raw: &[Vec2]) -> Vec<Vec2> {
        let clearance_at = |p: Vec2| -> f64 {
            self.cell(p)
                .map(|k| self.clearance[k] as f64)
                .unwrap_or(f64::NEG_INFINITY)
        };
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
                let ok = (1..steps)
                    .all(|t| clearance_at(a.lerp(b, t as f64 / steps as f64)) >= need - 1e-6);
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

    #[test]
    fn straight_canal_route_is_straight_and_clear() {
        let m = straight();
        let rp = RoutePlanner::new(&m, RouteConfig::for_beam(2.0));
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
        let g = f.goal_in_sight(&m, p, 15.0, 2.0, 0.5);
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
        let g = f.goal_in_sight(&m, p, 15.0, 2.0, 0.5);
        assert!(g.distance(Vec2::new(25.0, 5.0)) < 1e-6, "{g:?}");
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
