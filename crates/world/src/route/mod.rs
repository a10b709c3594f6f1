//! Global routes: A* on a coarse copy of the map's distance field that keeps clearance from quays,
//! shortened by line-of-sight, and the "point r_pg ahead along the route" used as local goal.
//!
//! Lives in the world crate (not the planner) because scenario sampling must know that a route
//! exists and the episode timeout depends on its length.
//!
//! This file holds the route and its follower; `planner.rs` the search that makes routes.

mod planner;

pub use planner::{Lane, LaneField, RouteConfig, RoutePlanner};

use crate::geometry::{Vec2, segment_param};
use crate::map::Map;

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
            let t = segment_param(p, a, b);
            let d = p.distance(a + (b - a) * t);
            if d < best.0 {
                best = (d, self.cumulative[i - 1] + t * (b - a).norm_sq().sqrt());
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
    /// (a vessel pushed off its route) the goal is [`Self::rejoin_waypoint`] when `rejoin` is set,
    /// and otherwise (the behaviour before 2026-12-22) the route point nearest to the vessel —
    /// which, with a bridge pier between the two, holds the vessel in the other arch for good.
    pub fn goal_in_sight(
        &self,
        map: &Map,
        p: Vec2,
        radius_m: f64,
        clearance_m: f64,
        step_m: f64,
        rejoin: bool,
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
            if in_sight(map, p, own, g, clearance_m) {
                return g;
            }
        }
        if rejoin && let Some(q) = self.rejoin_waypoint(map, p, radius_m, clearance_m, step_m) {
            return q;
        }
        let s = self.route.project(p, lo, hi);
        self.route.point_at(s)
    }

    /// Where a vessel at `p` that sees no point of its route heads to rejoin it: a waypoint `q`
    /// within `radius_m` (on rings of `radius_m`, ⅔ and ⅓ of it, every 10°) that is in sight of
    /// `p` and from which a route point is in sight, by the rule of [`Self::goal_in_sight`] —
    /// the waypoint that sees the point farthest along the route (searched from `radius_m` behind
    /// the progress to `2 · radius_m` ahead of it, every `max(step_m, 1 m)`), the shorter way
    /// through it on a tie. A vessel in one arch of a bridge whose route runs through the other
    /// heads through its own arch and back, instead of for the route point behind the pier.
    /// `None` when no waypoint sees the route.
    pub fn rejoin_waypoint(
        &self,
        map: &Map,
        p: Vec2,
        radius_m: f64,
        clearance_m: f64,
        step_m: f64,
    ) -> Option<Vec2> {
        let end = self.route.length();
        let hi = (self.progress_m + 2.0 * radius_m).min(end);
        let lo = (self.progress_m - radius_m).max(0.0);
        let step = step_m.max(1.0);
        let own = map.clearance(p);
        let n = ((hi - lo) / step).ceil() as usize;
        // (arc length seen, length of the way through q, q)
        let mut best: Option<(f64, f64, Vec2)> = None;
        for ring in [1.0, 2.0 / 3.0, 1.0 / 3.0] {
            for k in 0..36 {
                let q = p + Vec2::from_angle(k as f64 * 10f64.to_radians()) * (radius_m * ring);
                let cq = map.clearance(q);
                if cq < clearance_m.min(own) || !in_sight(map, p, own, q, clearance_m) {
                    continue;
                }
                for i in 0..=n {
                    let s = (hi - i as f64 * step).max(lo);
                    if best.is_some_and(|(bs, _, _)| s < bs - 1e-9) {
                        break;
                    }
                    let g = self.route.point_at(s);
                    if g.distance(q) > 2.0 * radius_m + 1e-9 {
                        continue;
                    }
                    if in_sight(map, q, cq, g, clearance_m) {
                        let way = p.distance(q) + q.distance(g);
                        let better = match best {
                            None => true,
                            Some((bs, bw, _)) => s > bs + 1e-9 || way < bw,
                        };
                        if better {
                            best = Some((s, way, q));
                        }
                        break;
                    }
                }
            }
        }
        best.map(|(_, _, q)| q)
    }

    /// Route length still to go, m.
    pub fn remaining_m(&self) -> f64 {
        (self.route.length() - self.progress_m).max(0.0)
    }
}

/// Whether `b` is in sight from `a` (whose clearance is `clear_a`) by the rule of
/// [`RouteFollower::goal_in_sight`]: the segment keeps `clearance_m` from every obstacle, or as
/// much as the nearer of its two ends has.
fn in_sight(map: &Map, a: Vec2, clear_a: f64, b: Vec2, clearance_m: f64) -> bool {
    segment_clear(map, a, b, clearance_m.min(clear_a).min(map.clearance(b)))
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
