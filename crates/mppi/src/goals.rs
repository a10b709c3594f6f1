//! Local-goal extraction from a forecast trajectory (paper §III-D).
//!
//! Walk the forecast backwards to the last position within `r_pg` of the vessel. If that point is
//! in (or too close to) a static obstacle, take the circle around the vessel through it and the
//! point on that circle nearest to it (by angle, searching both ways) that is free. A forecast that
//! leaves the radius at once gives the point at `r_pg` towards its first position; a vessel with no
//! free point on the circle keeps its own position as its goal.
//!
//! A vessel's *own* local goal comes from its route instead: [`route_goal`].

use crate::config::PlannerConfig;
use gracht_world::route::RouteFollower;
use gracht_world::{Map, Vec2, VesselParams, VesselState, World};

/// Vessel `i`'s own local goal in `world`: the farthest point of its route within r_pg that it
/// can sail to in a straight line with clearance (`RouteFollower::goal_in_sight`). The centralized
/// planner, every navigator and the communicated goals all use it.
pub fn route_goal(world: &World, i: usize, config: &PlannerConfig) -> Vec2 {
    let v = &world.vessels[i];
    follower_goal(&world.map, &world.followers[i], &v.state, &v.params, config)
}

/// [`route_goal`] of a vessel in `state` following `follower` on `map`, outside a simulator.
pub fn follower_goal(
    map: &Map,
    follower: &RouteFollower,
    state: &VesselState,
    params: &VesselParams,
    config: &PlannerConfig,
) -> Vec2 {
    follower.goal_in_sight(
        map,
        state.position(),
        params.local_goal_radius_m,
        0.5 * params.beam_m + config.goal_sight_margin_m,
        config.goal_sight_step_m,
        config.goal_rejoin,
    )
}

/// Settings of the extraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractionConfig {
    /// r_pg, m.
    pub radius_m: f64,
    /// A goal needs at least this clearance from obstacles to count as free, m (default: hull
    /// half-beam).
    pub min_clearance_m: f64,
    /// Angular step of the search on the circle, rad (default: 1°).
    pub angle_step_rad: f64,
}

impl ExtractionConfig {
    pub fn new(radius_m: f64, min_clearance_m: f64) -> Self {
        Self {
            radius_m,
            min_clearance_m,
            angle_step_rad: 1f64.to_radians(),
        }
    }
}

/// The local goal of a vessel at `position` whose forecast is `forecast` (positions after now).
pub fn extract_local_goal(
    map: &Map,
    position: Vec2,
    forecast: &[Vec2],
    cfg: &ExtractionConfig,
) -> Vec2 {
    let within = forecast
        .iter()
        .rposition(|p| p.distance(position) <= cfg.radius_m);
    let candidate = match (within, forecast.first()) {
        (Some(i), _) => forecast[i],
        (None, Some(first)) => {
            let d = *first - position;
            position + d * (cfg.radius_m / d.norm())
        }
        (None, None) => return position,
    };
    let free = |p: Vec2| map.clearance(p) >= cfg.min_clearance_m;
    if free(candidate) {
        return candidate;
    }
    let r = candidate.distance(position);
    if r < 1e-9 {
        return position;
    }
    let base = (candidate - position).angle();
    let steps = (std::f64::consts::PI / cfg.angle_step_rad).ceil() as usize;
    for k in 1..=steps {
        for sign in [1.0, -1.0] {
            let p = position + Vec2::from_angle(base + sign * k as f64 * cfg.angle_step_rad) * r;
            if free(p) {
                return p;
            }
        }
    }
    position
}

/// A forecast (positions every `forecast_dt_s` after now) resampled at the planner's step: the
/// current state, then `n_steps` states at `dt_s` intervals, linearly interpolated (held after the
/// forecast ends). Velocity is the forecast's slope; heading follows the motion above 0.2 m/s and
/// is otherwise the current one. For decoupled planning, where forecasts are moving obstacles.
pub fn forecast_states(
    current: &VesselState,
    forecast: &[Vec2],
    forecast_dt_s: f64,
    dt_s: f64,
    n_steps: usize,
) -> Vec<VesselState> {
    let mut out = Vec::with_capacity(n_steps + 1);
    forecast_states_into(current, forecast, forecast_dt_s, dt_s, n_steps, &mut out);
    out
}

/// [`forecast_states`] into `out` (its buffer reused).
pub fn forecast_states_into(
    current: &VesselState,
    forecast: &[Vec2],
    forecast_dt_s: f64,
    dt_s: f64,
    n_steps: usize,
    out: &mut Vec<VesselState>,
) {
    out.clear();
    out.push(*current);
    let at = |k: usize| {
        if k == 0 {
            current.position()
        } else {
            forecast
                .get(k - 1)
                .or(forecast.last())
                .copied()
                .unwrap_or(current.position())
        }
    };
    let mut heading = current.heading;
    for t in 1..=n_steps {
        let time = t as f64 * dt_s;
        let seg = (time / forecast_dt_s).floor() as usize;
        let alpha = time / forecast_dt_s - seg as f64;
        let (p0, p1) = (at(seg), at(seg + 1));
        let p = p0 + (p1 - p0) * alpha;
        let v = if seg < forecast.len() && forecast_dt_s > 0.0 {
            (p1 - p0) * (1.0 / forecast_dt_s)
        } else {
            Vec2::new(0.0, 0.0)
        };
        if v.norm() > 0.2 {
            heading = v.y.atan2(v.x);
        }
        out.push(VesselState {
            x: p.x,
            y: p.y,
            heading,
            vx: v.x,
            vy: v.y,
            yaw_rate: 0.0,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight 24 m canal along x (water for 8 ≤ y ≤ 32).
    fn canal() -> Map {
        gracht_world::test_maps::load(gracht_world::test_maps::STRAIGHT_CANAL, 0.2)
    }

    fn line(from: Vec2, step: Vec2, n: usize) -> Vec<Vec2> {
        (1..=n).map(|k| from + step * k as f64).collect()
    }

    #[test]
    fn last_point_within_the_radius() {
        let map = canal();
        let cfg = ExtractionConfig::new(15.0, 1.0);
        let p = Vec2::new(20.0, 20.0);
        // 1 m per point along the canal: the 15th point is exactly 15 m away.
        let g = extract_local_goal(&map, p, &line(p, Vec2::new(1.0, 0.0), 30), &cfg);
        assert!((g - Vec2::new(35.0, 20.0)).norm() < 1e-9, "{g:?}");
        // A short forecast: its last point.
        let g = extract_local_goal(&map, p, &line(p, Vec2::new(1.0, 0.0), 5), &cfg);
        assert!((g - Vec2::new(25.0, 20.0)).norm() < 1e-9);
        // One that leaves the radius at once: r_pg towards its first point.
        let g = extract_local_goal(&map, p, &[Vec2::new(60.0, 20.0)], &cfg);
        assert!((g - Vec2::new(35.0, 20.0)).norm() < 1e-9);
        assert_eq!(extract_local_goal(&map, p, &[], &cfg), p);
    }

    #[test]
    fn forecast_into_a_quay_is_moved_along_the_circle() {
        let map = canal();
        let cfg = ExtractionConfig::new(15.0, 1.0);
        // Heading straight for the south quay (y = 8) from 6 m away: the point 15 m out is on land.
        let p = Vec2::new(50.0, 14.0);
        let forecast = line(p, Vec2::new(0.0, -1.0), 20);
        let g = extract_local_goal(&map, p, &forecast, &cfg);
        // The nearest free point on the 15 m circle, with 1 m clearance: y = 9 on the circle.
        assert!((g.distance(p) - 15.0).abs() < 1e-6, "{g:?}");
        assert!(map.clearance(g) >= 1.0, "{g:?}");
        assert!((g.y - 9.0).abs() < 0.3, "{g:?}");
        // Of the two equally near free points, the search found one of them, close to the quay.
        let alt = Vec2::new(2.0 * p.x - g.x, g.y);
        assert!(map.clearance(alt) >= 1.0);
    }

    #[test]
    fn forecasts_resample_at_the_planner_step() {
        let q = VesselState {
            x: 0.0,
            y: 0.0,
            heading: 0.3,
            vx: 1.0,
            vy: 0.0,
            yaw_rate: 0.0,
        };
        // 1 m/s east, every 0.4 s, for 2 s.
        let f: Vec<Vec2> = (1..=5).map(|k| Vec2::new(0.4 * k as f64, 0.0)).collect();
        let s = forecast_states(&q, &f, 0.4, 0.1, 30);
        assert_eq!(s.len(), 31);
        assert_eq!(s[0], q);
        assert!((s[3].x - 0.3).abs() < 1e-12 && s[3].y.abs() < 1e-12);
        assert!((s[3].vx - 1.0).abs() < 1e-12 && s[3].heading.abs() < 1e-12);
        // Held at the last forecast point after 2 s, at rest, heading kept.
        assert!((s[30].x - 2.0).abs() < 1e-12 && s[30].vx == 0.0);
        assert!(s[30].heading.abs() < 1e-12);
        // An empty forecast holds the current position and heading.
        let s = forecast_states(&q, &[], 0.4, 0.1, 5);
        assert!(s.iter().all(|x| x.x == 0.0 && x.heading == 0.3));
    }
}
