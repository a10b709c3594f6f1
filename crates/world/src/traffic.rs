//! Traffic that does not cooperate: vessels the autonomous planners see but cannot
//! steer. Each is *driven* — its next state comes from its behaviour, not from the thruster model
//! — so that what it does is exactly what its behaviour says, whatever the planners do:
//!
//! - [`VesselKind::Replay`]: sails a recorded track ([`ReplayTrack`], resampled from any rate by
//!   interpolation on its timestamps), whatever the others do.
//! - [`VesselKind::Stubborn`]: follows its route at its preferred speed and never reacts (holds
//!   course and speed regardless: the worst case).
//! - [`VesselKind::Skipper`]: a simple human-like skipper ([`SkipperConfig`]): follows its route
//!   (which keeps to starboard) at a preferred speed; only when a collision is *imminent* — the
//!   closest point of approach within `imminent_s` and closer than the two hulls plus a margin —
//!   does it react, after a reaction time, by slowing down and moving over to starboard as far as
//!   the canal allows, and it stops when the other is already close and closing. Once the danger
//!   has passed it speeds up again and comes back to its route. It is late and coarse on purpose:
//!   it models a skipper who keeps to the rules of the road but is not planning around anyone.
//!
//! The route sailors move along their route's polyline with bounded acceleration, the hull
//! turned along the route's chord over one hull length (smooth through the polyline's corners).

use crate::error::WorldError;
use crate::geometry::{Vec2, wrap_angle};
use crate::map::Map;
use crate::route::Route;
use crate::vessel::{VesselParams, VesselState};
use serde::{Deserialize, Serialize};

/// Who steers a vessel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VesselKind {
    /// Planned by the method under test.
    #[default]
    Autonomous,
    /// Sails a recorded track.
    Replay,
    /// A human-like skipper that reacts late.
    Skipper,
    /// Holds course (its route) and speed regardless.
    Stubborn,
}

impl VesselKind {
    pub fn is_autonomous(self) -> bool {
        self == VesselKind::Autonomous
    }
    /// [`VesselKind::is_autonomous`] by reference (serde's `skip_serializing_if`).
    pub fn is_autonomous_ref(&self) -> bool {
        self.is_autonomous()
    }
    pub fn label(self) -> &'static str {
        match self {
            VesselKind::Autonomous => "autonomous",
            VesselKind::Replay => "replay",
            VesselKind::Skipper => "skipper",
            VesselKind::Stubborn => "stubborn",
        }
    }
    pub fn parse(s: &str) -> Option<VesselKind> {
        [
            VesselKind::Autonomous,
            VesselKind::Replay,
            VesselKind::Skipper,
            VesselKind::Stubborn,
        ]
        .into_iter()
        .find(|k| k.label() == s)
    }
}

/// A recorded track: states at increasing times from 0 (the first sample).
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayTrack {
    pub times: Vec<f64>,
    pub states: Vec<VesselState>,
    /// The file it was read from, when it was (scenario files write it back).
    pub source: Option<crate::scenario_file::TrackRef>,
}

impl ReplayTrack {
    /// A track from samples `(time, state)` in any order and at any rate; times are shifted so
    /// that the first is 0. Needs two samples at different times, all finite.
    pub fn new(mut samples: Vec<(f64, VesselState)>, origin: &str) -> Result<Self, WorldError> {
        let bad = |message: String| WorldError::Config {
            origin: origin.to_string(),
            key: "track".into(),
            message,
        };
        if let Some((t, _)) = samples
            .iter()
            .find(|(t, s)| !(t.is_finite() && s.is_finite()))
        {
            return Err(bad(format!("a non-finite sample at t = {t}")));
        }
        samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        samples.dedup_by(|b, a| a.0 == b.0);
        if samples.len() < 2 {
            return Err(bad(format!(
                "has {} sample(s) at distinct times; a replay needs at least two",
                samples.len()
            )));
        }
        let t0 = samples[0].0;
        Ok(Self {
            times: samples.iter().map(|(t, _)| t - t0).collect(),
            states: samples.into_iter().map(|(_, s)| s).collect(),
            source: None,
        })
    }

    /// Length of the track, s.
    pub fn duration_s(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    pub fn start(&self) -> VesselState {
        self.states[0]
    }

    pub fn end(&self) -> VesselState {
        self.states[self.states.len() - 1]
    }

    /// The state at `t` (clamped to the track): position and velocity interpolated linearly,
    /// heading along the shorter arc, yaw rate from the two samples' headings.
    pub fn state_at(&self, t: f64) -> VesselState {
        let n = self.times.len();
        if t <= 0.0 {
            return self.states[0];
        }
        if t >= self.times[n - 1] {
            let mut s = self.states[n - 1];
            (s.vx, s.vy, s.yaw_rate) = (0.0, 0.0, 0.0);
            return s;
        }
        let i = self.times.partition_point(|&x| x <= t).clamp(1, n - 1);
        let (ta, tb) = (self.times[i - 1], self.times[i]);
        let f = (t - ta) / (tb - ta);
        let (a, b) = (&self.states[i - 1], &self.states[i]);
        let dh = wrap_angle(b.heading - a.heading);
        VesselState {
            x: a.x + f * (b.x - a.x),
            y: a.y + f * (b.y - a.y),
            heading: wrap_angle(a.heading + f * dh),
            vx: a.vx + f * (b.vx - a.vx),
            vy: a.vy + f * (b.vy - a.vy),
            yaw_rate: dh / (tb - ta),
        }
    }
}

/// The route sailors' settings (the stubborn vessel uses the speed and acceleration only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkipperConfig {
    /// Preferred speed; 0 means the vessel preset's reference speed, m/s.
    pub speed_mps: f64,
    /// Largest speed change, m/s².
    pub accel_mps2: f64,
    /// A closest approach within this time counts as imminent, s.
    pub imminent_s: f64,
    /// … when closer than the two hulls' half lengths plus this, m.
    pub margin_m: f64,
    /// How long the danger must last before the skipper acts, s.
    pub reaction_s: f64,
    /// Speed while reacting, as a fraction of the preferred speed.
    pub slow_fraction: f64,
    /// Moves over to starboard by at most this while reacting, m.
    pub starboard_m: f64,
    /// Lateral speed of that move, m/s.
    pub lateral_mps: f64,
    /// Stops when the other is closer than this (centre to centre, closing), m.
    pub stop_m: f64,
}

impl Default for SkipperConfig {
    fn default() -> Self {
        Self {
            speed_mps: 0.0,
            accel_mps2: 0.25,
            imminent_s: 6.0,
            margin_m: 1.0,
            reaction_s: 1.0,
            slow_fraction: 0.4,
            starboard_m: 2.0,
            lateral_mps: 0.3,
            stop_m: 0.0,
        }
    }
}

impl SkipperConfig {
    pub fn validate(&self, origin: &str, key: &str) -> Result<(), WorldError> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(WorldError::Config {
                    origin: origin.to_string(),
                    key: format!("{key}.{name}"),
                    message: format!("{v} must be in [{lo}, {hi}]"),
                })
            }
        };
        check("speed_mps", self.speed_mps, 0.0, 10.0)?;
        check("accel_mps2", self.accel_mps2, 1e-3, 10.0)?;
        check("imminent_s", self.imminent_s, 0.0, 60.0)?;
        check("margin_m", self.margin_m, 0.0, 50.0)?;
        check("reaction_s", self.reaction_s, 0.0, 30.0)?;
        check("slow_fraction", self.slow_fraction, 0.0, 1.0)?;
        check("starboard_m", self.starboard_m, 0.0, 20.0)?;
        check("lateral_mps", self.lateral_mps, 0.0, 5.0)?;
        check("stop_m", self.stop_m, 0.0, 100.0)
    }
}

/// How a scenario vessel is steered, with what its behaviour needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Behaviour {
    #[default]
    Autonomous,
    Replay(std::sync::Arc<ReplayTrack>),
    Skipper(SkipperConfig),
    Stubborn(SkipperConfig),
}

impl Behaviour {
    pub fn kind(&self) -> VesselKind {
        match self {
            Behaviour::Autonomous => VesselKind::Autonomous,
            Behaviour::Replay(_) => VesselKind::Replay,
            Behaviour::Skipper(_) => VesselKind::Skipper,
            Behaviour::Stubborn(_) => VesselKind::Stubborn,
        }
    }
}

/// What a driver sees of another vessel.
#[derive(Clone, Copy, Debug)]
pub struct Seen {
    pub state: VesselState,
    pub length_m: f64,
}

/// Drives one non-cooperative vessel: its next state at every simulator step.
#[derive(Clone, Debug)]
pub enum Driver {
    Replay { track: std::sync::Arc<ReplayTrack> },
    Sailor(RouteSailor),
}

impl Driver {
    /// The driver of a vessel with behaviour `b` on `route` (`None` for an autonomous vessel).
    pub fn new(b: &Behaviour, route: &Route, params: &VesselParams) -> Option<Driver> {
        match b {
            Behaviour::Autonomous => None,
            Behaviour::Replay(track) => Some(Driver::Replay {
                track: track.clone(),
            }),
            Behaviour::Skipper(c) => Some(Driver::Sailor(RouteSailor::new(
                route.clone(),
                c.clone(),
                true,
                params,
            ))),
            Behaviour::Stubborn(c) => Some(Driver::Sailor(RouteSailor::new(
                route.clone(),
                c.clone(),
                false,
                params,
            ))),
        }
    }

    /// The state at `time_s + dt` from the state `now`, seeing `others`.
    pub fn next(
        &mut self,
        map: &Map,
        now: &VesselState,
        time_s: f64,
        dt: f64,
        others: &[Seen],
    ) -> VesselState {
        match self {
            Driver::Replay { track } => track.state_at(time_s + dt),
            Driver::Sailor(s) => s.next(map, now, dt, others),
        }
    }

    /// Whether the skipper is reacting to someone now (for logs and tests).
    pub fn is_reacting(&self) -> bool {
        matches!(self, Driver::Sailor(s) if s.reacting)
    }
}

/// A vessel sailing its route kinematically at a preferred speed; as a skipper, reacting late to
/// imminent collisions.
#[derive(Clone, Debug)]
pub struct RouteSailor {
    route: Route,
    cfg: SkipperConfig,
    skipper: bool,
    /// Arc length along the route, m.
    s: f64,
    speed: f64,
    /// Offset to starboard of the route, m.
    offset: f64,
    preferred: f64,
    length_m: f64,
    half_beam_m: f64,
    /// How long the danger has lasted, s.
    danger_s: f64,
    /// How long since the last danger, s.
    calm_s: f64,
    pub reacting: bool,
}

impl RouteSailor {
    pub fn new(route: Route, cfg: SkipperConfig, skipper: bool, params: &VesselParams) -> Self {
        let preferred = if cfg.speed_mps > 0.0 {
            cfg.speed_mps
        } else {
            params.v_ref_mps
        };
        Self {
            route,
            cfg,
            skipper,
            s: 0.0,
            speed: 0.0,
            offset: 0.0,
            preferred,
            length_m: params.length_m,
            half_beam_m: 0.5 * params.beam_m,
            danger_s: 0.0,
            calm_s: f64::INFINITY,
            reacting: false,
        }
    }

    /// Where the route sailor is at arc length `s` with offset `off` to starboard, and the
    /// route's direction there (the chord over one hull length).
    fn pose(&self, s: f64, off: f64) -> (Vec2, f64) {
        let half = 0.5 * self.length_m;
        let a = self.route.point_at(s - half);
        let b = self.route.point_at(s + half);
        let dir = b - a;
        let heading = if dir.norm() > 1e-9 { dir.angle() } else { 0.0 };
        let d = Vec2::from_angle(heading);
        let starboard = Vec2::new(d.y, -d.x);
        (self.route.point_at(s) + starboard * off, heading)
    }

    /// Is a collision with `o` imminent from `me`, and is it already close and closing?
    fn danger(&self, me: &VesselState, o: &Seen) -> (bool, bool) {
        let dp = o.state.position() - me.position();
        let dv = o.state.velocity() - me.velocity();
        let reach = 0.5 * (self.length_m + o.length_m) + self.cfg.margin_m;
        let closing = dp.dot(dv) < 0.0;
        let dist = dp.norm();
        let stop = if self.cfg.stop_m > 0.0 {
            self.cfg.stop_m
        } else {
            reach + self.length_m
        };
        if dist <= reach {
            return (true, closing);
        }
        let v2 = dv.norm_sq();
        if v2 < 1e-9 || !closing {
            return (false, false);
        }
        let t_cpa = -dp.dot(dv) / v2;
        let d_cpa = (dp + dv * t_cpa).norm();
        (
            t_cpa <= self.cfg.imminent_s && d_cpa <= reach,
            dist <= stop && closing,
        )
    }

    fn next(&mut self, map: &Map, now: &VesselState, dt: f64, others: &[Seen]) -> VesselState {
        let (mut target, mut target_off) = (self.preferred, 0.0);
        if self.skipper {
            let (mut imminent, mut stop) = (false, false);
            for o in others {
                let (i, s) = self.danger(now, o);
                imminent |= i;
                stop |= s;
            }
            if imminent {
                self.danger_s += dt;
                self.calm_s = 0.0;
            } else {
                self.danger_s = 0.0;
                self.calm_s += dt;
            }
            if self.danger_s >= self.cfg.reaction_s - 1e-9 {
                self.reacting = true;
            } else if self.calm_s >= 2.0 * self.cfg.reaction_s.max(1.0) {
                self.reacting = false;
            }
            if self.reacting {
                target = if stop {
                    0.0
                } else {
                    self.cfg.slow_fraction * self.preferred
                };
                target_off = self.cfg.starboard_m;
            }
        }
        let dv = (target - self.speed).clamp(-self.cfg.accel_mps2 * dt, self.cfg.accel_mps2 * dt);
        self.speed = (self.speed + dv).max(0.0);
        let ds = self.speed * dt;
        let s_next = (self.s + ds).min(self.route.length());
        // Lateral move towards the target offset, as far as the water allows.
        let step = self.cfg.lateral_mps * dt;
        let mut off = self.offset + (target_off - self.offset).clamp(-step, step);
        let clear = |off: f64| {
            let (p, h) = self.pose(s_next, off);
            map.clearance(p) >= self.half_beam_m + 0.5
                && map.clearance(p + Vec2::from_angle(h) * (0.5 * self.length_m))
                    >= self.half_beam_m
        };
        if off > self.offset && !clear(off) {
            off = self.offset;
        }
        while off > 1e-9 && !clear(off) {
            off = (off - step.max(0.05)).max(0.0);
        }
        // Near the goal the route leads in: come back onto it.
        if self.route.length() - s_next < self.length_m {
            off = (self.offset - step.max(0.05)).max(0.0).min(off);
        }
        let (p, heading) = self.pose(s_next, off);
        let (vx, vy) = ((p.x - now.x) / dt, (p.y - now.y) / dt);
        let next = VesselState {
            x: p.x,
            y: p.y,
            heading,
            vx,
            vy,
            yaw_rate: wrap_angle(heading - now.heading) / dt,
        };
        self.s = s_next;
        self.offset = off;
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::tests::straight;
    use crate::sim::{Outcome, SimConfig, SimVessel, World};

    fn full() -> VesselParams {
        VesselParams::preset("roboat-full").unwrap()
    }

    fn line(a: (f64, f64), b: (f64, f64)) -> Route {
        Route::from_points(vec![Vec2::new(a.0, a.1), Vec2::new(b.0, b.1)])
    }

    fn moving(x: f64, y: f64, heading: f64, speed: f64) -> VesselState {
        VesselState {
            x,
            y,
            heading,
            vx: speed * heading.cos(),
            vy: speed * heading.sin(),
            yaw_rate: 0.0,
        }
    }

    #[test]
    fn a_replay_track_interpolates_and_ends_at_rest() {
        let s = |t: f64, x: f64, h: f64| (t, moving(x, 20.0, h, 1.0));
        // 1 Hz samples, out of order, headings across ±π.
        let t = ReplayTrack::new(
            vec![s(11.0, 10.0, 3.1), s(10.0, 9.0, 3.0), s(12.0, 11.0, -3.1)],
            "f",
        )
        .unwrap();
        assert_eq!(t.times, vec![0.0, 1.0, 2.0]);
        let m = t.state_at(0.5);
        assert!((m.x - 9.5).abs() < 1e-12 && (m.heading - 3.05).abs() < 1e-12);
        // Across ±π the shorter way: 3.1 → −3.1 passes π.
        let m = t.state_at(1.5);
        assert!(
            (m.heading.abs() - std::f64::consts::PI).abs() < 1e-9,
            "{m:?}"
        );
        let end = t.state_at(5.0);
        assert_eq!((end.x, end.vx, end.vy), (11.0, 0.0, 0.0));
        assert!(ReplayTrack::new(vec![s(1.0, 0.0, 0.0)], "f").is_err());
        let e = ReplayTrack::new(vec![s(1.0, f64::NAN, 0.0), s(2.0, 1.0, 0.0)], "my.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("my.csv") && e.contains("non-finite"), "{e}");
    }

    #[test]
    fn a_stubborn_vessel_holds_its_route_and_speed_whatever_comes() {
        let map = straight();
        let p = full();
        let route = line((10.0, 20.0), (90.0, 20.0));
        let mut d =
            Driver::new(&Behaviour::Stubborn(SkipperConfig::default()), &route, &p).unwrap();
        let mut s = VesselState::at_rest(Vec2::new(10.0, 20.0), 0.0);
        // Someone dead ahead, coming straight at it.
        let ahead = Seen {
            state: moving(25.0, 20.0, std::f64::consts::PI, 1.0),
            length_m: 4.0,
        };
        for k in 0..200 {
            s = d.next(&map, &s, k as f64 * 0.1, 0.1, &[ahead]);
        }
        assert!((s.speed() - p.v_ref_mps).abs() < 1e-9, "{s:?}");
        assert!((s.y - 20.0).abs() < 1e-9 && s.heading.abs() < 1e-9);
        assert!(!d.is_reacting());
    }

    #[test]
    fn a_skipper_reacts_late_slowing_and_moving_to_starboard() {
        let map = straight();
        let p = full();
        let route = line((10.0, 20.0), (90.0, 20.0));
        let mut d = Driver::new(&Behaviour::Skipper(SkipperConfig::default()), &route, &p).unwrap();
        let mut s = VesselState::at_rest(Vec2::new(10.0, 20.0), 0.0);
        // Alone: up to its preferred speed along the route.
        for k in 0..100 {
            s = d.next(&map, &s, k as f64 * 0.1, 0.1, &[]);
        }
        assert!((s.speed() - p.v_ref_mps).abs() < 1e-6 && !d.is_reacting());
        // A vessel far ahead on the same line, head-on: no reaction while the closest approach
        // is more than `imminent_s` away.
        let far = Seen {
            state: moving(s.x + 40.0, 20.0, std::f64::consts::PI, 1.0),
            length_m: 4.0,
        };
        s = d.next(&map, &s, 10.0, 0.1, &[far]);
        assert!(!d.is_reacting());
        // Close and closing: it reacts after its reaction time, slows and moves over to
        // starboard (south, −y, when heading east).
        let mut other = moving(s.x + 10.0, 20.0, std::f64::consts::PI, 1.0);
        let mut reacted_at = None;
        for k in 0..40 {
            s = d.next(
                &map,
                &s,
                10.1 + k as f64 * 0.1,
                0.1,
                &[Seen {
                    state: other,
                    length_m: 4.0,
                }],
            );
            other.x -= 0.1;
            if d.is_reacting() && reacted_at.is_none() {
                reacted_at = Some(k);
            }
        }
        let k = reacted_at.expect("the skipper reacts");
        assert!(k >= 9, "not before its 1 s reaction time: {k}");
        assert!(s.speed() < 0.8 * p.v_ref_mps, "{s:?}");
        assert!(s.y < 20.0 - 0.5, "to starboard: {s:?}");
    }

    #[test]
    fn driven_vessels_do_not_end_the_episode_and_pass_through_each_other() {
        let map = std::sync::Arc::new(straight());
        let p = full();
        let mut vessels = vec![
            SimVessel::new(
                0,
                p.clone(),
                VesselState::at_rest(Vec2::new(20.0, 14.0), 0.0),
                Vec2::new(21.0, 14.0),
            ),
            SimVessel {
                kind: VesselKind::Stubborn,
                ..SimVessel::new(
                    1,
                    p.clone(),
                    VesselState::at_rest(Vec2::new(30.0, 24.0), 0.0),
                    Vec2::new(90.0, 24.0),
                )
            },
            SimVessel {
                kind: VesselKind::Replay,
                ..SimVessel::new(
                    2,
                    p.clone(),
                    VesselState::at_rest(Vec2::new(40.0, 24.0), 0.0),
                    Vec2::new(90.0, 24.0),
                )
            },
        ];
        vessels[0].state.vx = 1.0;
        let routes = vec![
            line((20.0, 14.0), (21.0, 14.0)),
            line((30.0, 24.0), (90.0, 24.0)),
            line((40.0, 24.0), (90.0, 24.0)),
        ];
        let world = World::new(map, SimConfig::default(), vessels, routes).unwrap();
        // The two driven vessels on top of each other, one of them half on the pier's quay:
        // neither is a collision; the autonomous vessel arrives and the episode succeeds.
        let on_top = VesselState::at_rest(Vec2::new(50.0, 28.5), 0.0);
        let mut w = world.clone();
        let out = w
            .step_mixed(&[[0.0; 4]; 3], &[None, Some(on_top), Some(on_top)])
            .unwrap();
        assert!(matches!(out, Some(Outcome::Success { .. })), "{out:?}");
        assert!(w.vessels[1].is_active() && w.vessels[2].is_active());
        // Placed states must be finite.
        let mut w2 = world.clone();
        let bad = VesselState {
            x: f64::NAN,
            ..on_top
        };
        assert!(
            w2.step_mixed(&[[0.0; 4]; 3], &[None, Some(bad), None])
                .is_err()
        );
    }
}
