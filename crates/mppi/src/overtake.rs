//! Overtaking a slow vessel ahead (`[planner.overtake]`, off by default).
//!
//! The ego's local goal is the farthest point of its route within r_pg that it can see. Behind a
//! slower vessel sailing the same way on the same line that point lies in the other's path, so no
//! plan gets nearer to it than following: the planner never overtakes, not even in a canal wide
//! enough for three boats (RESULTS.md, issue 33). With overtaking on, while such a vessel is
//! ahead the ego's local goal becomes a point on a *passing lane* on the slow vessel's port side
//! (CEVNI / BPR art. 6.10: the overtaker passes to port of the overtaken vessel where the fairway
//! allows), `ahead_m` beyond its bow — where the ego means to be once past. The ego then keeps
//! that goal, recomputed each step from the other's position, until its own stern is
//! `clear_ahead_m` ahead of the other's bow; then it goes back to its route (which brings it back
//! to starboard). Everything else — the hulls kept apart, the overtaker keeping clear, oncoming
//! traffic — is the planner's costs and the last line of defence, as for any goal.
//!
//! An overtaking starts only where it can end: the whole passing lane, from the other's stern to
//! the goal, keeps the ego's half-beam plus `quay_margin_m` from every quay (a fairway too narrow
//! for both is not tried: art. 6.09), and no vessel that is not sailing the same way is on or near
//! it within `oncoming_clear_m` ahead. A pass whose lane closes (a bend, an oncoming boat) before
//! the ego is alongside is given up; once alongside it goes on.
//!
//! The frame is the slow vessel's: `h` its direction of travel, `n = perp(h)` its port side,
//! a point's `a` how far it is ahead of the other's centre along `h` and `b` how far to port.

use gracht_world::{AgentId, Map, Vec2, VesselParams, VesselState};
use serde::{Deserialize, Serialize};

/// Settings of overtaking (metres, metres per second, degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OvertakeConfig {
    /// Overtake at all (default: false, the behaviour every committed table was sailed with).
    pub enabled: bool,
    /// A vessel is slow when it sails at least this much below the ego's reference speed, and
    /// at least `min_speed_mps` the same way (a stopped one is an obstacle, not overtaken).
    pub speed_gain_mps: f64,
    pub min_speed_mps: f64,
    /// Its course within this of the ego's route direction.
    pub max_course_deg: f64,
    /// It is considered while its stern is at most this far ahead of the ego's bow.
    pub look_m: f64,
    /// Beside it on the passing lane: both half-beams plus this apart (CEVNI's 1.5 m of
    /// `[cost.inland] overtake_clearance_m`, plus a little for the planner's spread).
    pub clearance_m: f64,
    /// The goal this far ahead of its bow.
    pub ahead_m: f64,
    /// The overtaking ends when the ego's stern is this far ahead of its bow.
    pub clear_ahead_m: f64,
    /// The passing lane keeps the ego's half-beam plus this from every quay.
    pub quay_margin_m: f64,
    /// No vessel that is not sailing the same way on or near the passing lane this far ahead of
    /// the slow vessel's bow.
    pub oncoming_clear_m: f64,
    /// A vessel is passed only once it has been slow this long (not one accelerating from rest
    /// or slowed for a moment), s.
    pub slow_for_s: f64,
    /// A pass not finished in this long is given up, and that vessel not passed again for as
    /// long, s.
    pub max_pass_s: f64,
}

impl Default for OvertakeConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            speed_gain_mps: 0.3,
            min_speed_mps: 0.2,
            max_course_deg: 30.0,
            look_m: 20.0,
            clearance_m: 2.0,
            ahead_m: 6.0,
            clear_ahead_m: 3.0,
            quay_margin_m: 0.5,
            oncoming_clear_m: 50.0,
            slow_for_s: 5.0,
            max_pass_s: 60.0,
        }
    }
}

impl OvertakeConfig {
    /// Checks every number (a message naming the key).
    pub fn validate(&self) -> Result<(), String> {
        // (key, value, whether 0 is allowed)
        for (k, v, zero_ok) in [
            ("speed_gain_mps", self.speed_gain_mps, false),
            ("look_m", self.look_m, false),
            ("clearance_m", self.clearance_m, false),
            ("ahead_m", self.ahead_m, false),
            ("max_pass_s", self.max_pass_s, false),
            ("min_speed_mps", self.min_speed_mps, true),
            ("clear_ahead_m", self.clear_ahead_m, true),
            ("quay_margin_m", self.quay_margin_m, true),
            ("oncoming_clear_m", self.oncoming_clear_m, true),
            ("slow_for_s", self.slow_for_s, true),
        ] {
            if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                let bound = if zero_ok { "≥ 0" } else { "> 0" };
                return Err(format!("overtake.{k} must be {bound}, got {v}"));
            }
        }
        if !(self.max_course_deg > 0.0 && self.max_course_deg < 90.0) {
            return Err(format!(
                "overtake.max_course_deg must be in (0, 90), got {}",
                self.max_course_deg
            ));
        }
        Ok(())
    }
}

/// A vessel as the overtaking logic sees it.
#[derive(Clone, Copy, Debug)]
pub struct Other<'a> {
    pub id: AgentId,
    pub state: VesselState,
    pub params: &'a VesselParams,
}

/// The slow vessel's frame.
struct Frame {
    centre: Vec2,
    h: Vec2,
    n: Vec2,
}

impl Frame {
    fn of(state: &VesselState) -> Option<Self> {
        let v = state.velocity();
        let s = v.norm();
        if !(s.is_finite() && s > 1e-6) {
            return None;
        }
        let h = v * (1.0 / s);
        Some(Self {
            centre: state.position(),
            h,
            n: h.perp(),
        })
    }
    /// (ahead, to port) of `p`.
    fn local(&self, p: Vec2) -> (f64, f64) {
        let d = p - self.centre;
        (d.dot(self.h), d.dot(self.n))
    }
    fn world(&self, a: f64, b: f64) -> Vec2 {
        self.centre + self.h * a + self.n * b
    }
}

/// The ego's overtaking: which vessel it is passing, and the local goal that passes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pass {
    pub overtaken: AgentId,
    pub goal: Vec2,
}

/// The ego's local goal for this step: a passing goal while it overtakes (`current`: the vessel
/// it was overtaking at the last step), or `None` to keep its route goal `route_goal`. A pass
/// starts only of a vessel `eligible` says may be passed ([`OvertakeState`] asks how long it has
/// been slow).
#[allow(clippy::too_many_arguments)]
pub fn passing_goal(
    map: &Map,
    ego: &VesselState,
    ego_params: &VesselParams,
    route_goal: Vec2,
    others: &[Other<'_>],
    current: Option<AgentId>,
    eligible: &dyn Fn(AgentId) -> bool,
    cfg: &OvertakeConfig,
) -> Option<Pass> {
    if !cfg.enabled {
        return None;
    }
    let to_goal = route_goal - ego.position();
    let dist = to_goal.norm();
    if !(dist.is_finite() && dist > 1e-6) {
        return None;
    }
    let route_dir = to_goal * (1.0 / dist);
    let (half_le, half_be) = (0.5 * ego_params.length_m, 0.5 * ego_params.beam_m);
    let cos_max = cfg.max_course_deg.to_radians().cos();

    // Carry on with the one being overtaken while it is still there, the route still ahead along
    // its course (seen from the passing lane the route's goal lies off to starboard) and not yet
    // passed.
    if let Some(id) = current
        && let Some(o) = others.iter().find(|o| o.id == id)
        && let Some(f) = Frame::of(&o.state)
        && f.h.dot(route_dir) > 0.0
    {
        let (a, _) = f.local(ego.position());
        let half_lo = 0.5 * o.params.length_m;
        let alongside = a > -(half_lo + half_le);
        if a - half_le < half_lo + cfg.clear_ahead_m
            && (alongside || lane_is_clear(map, &f, o, others, half_le, half_be, cfg))
        {
            return Some(Pass {
                overtaken: id,
                goal: goal_of(&f, o, half_le, half_be, cfg),
            });
        }
        return None;
    }

    // A new one: the nearest slow vessel ahead on the ego's line.
    let v_ref = ego_params.v_ref_mps;
    let mut best: Option<(f64, &Other<'_>, Frame)> = None;
    for o in others.iter().filter(|o| eligible(o.id)) {
        let Some(f) = Frame::of(&o.state) else {
            continue;
        };
        if f.h.dot(route_dir) < cos_max || !is_slow(&o.state, v_ref, cfg) {
            continue;
        }
        let (half_lo, half_bo) = (0.5 * o.params.length_m, 0.5 * o.params.beam_m);
        let (a, b) = f.local(ego.position());
        // Astern of it, its stern within `look_m` of the ego's bow, and on its line.
        let gap = -a - half_lo - half_le;
        if !(0.0..=cfg.look_m).contains(&gap) || b.abs() >= half_bo + half_be + cfg.clearance_m {
            continue;
        }
        if best.as_ref().is_none_or(|(g, _, _)| gap < *g) {
            best = Some((gap, o, f));
        }
    }
    let (_, o, f) = best?;
    lane_is_clear(map, &f, o, others, half_le, half_be, cfg).then(|| Pass {
        overtaken: o.id,
        goal: goal_of(&f, o, half_le, half_be, cfg),
    })
}

/// Slow: sailing at least `min_speed_mps` along its velocity, and at least `speed_gain_mps` below
/// the ego's reference speed `v_ref`.
fn is_slow(state: &VesselState, v_ref: f64, cfg: &OvertakeConfig) -> bool {
    let speed = state.speed();
    speed >= cfg.min_speed_mps.max(1e-6) && speed <= v_ref - cfg.speed_gain_mps
}

/// What a navigator keeps between steps: since when each neighbour has been slow, the pass under
/// way (whom, since when) and the passes given up (whom, until when).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OvertakeState {
    slow_since: Vec<(AgentId, f64)>,
    passing: Option<(AgentId, f64)>,
    given_up: Vec<(AgentId, f64)>,
}

impl OvertakeState {
    /// The vessel being overtaken now.
    pub fn overtaking(&self) -> Option<AgentId> {
        self.passing.map(|(id, _)| id)
    }

    /// [`passing_goal`] at `time_s`, with the neighbours slow for `slow_for_s` eligible and a
    /// pass given up after `max_pass_s`.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        map: &Map,
        time_s: f64,
        ego: &VesselState,
        ego_params: &VesselParams,
        route_goal: Vec2,
        others: &[Other<'_>],
        cfg: &OvertakeConfig,
    ) -> Option<Pass> {
        let v_ref = ego_params.v_ref_mps;
        let was: Vec<(AgentId, f64)> = std::mem::take(&mut self.slow_since);
        self.slow_since.extend(
            others
                .iter()
                .filter(|o| is_slow(&o.state, v_ref, cfg))
                .map(|o| {
                    let since = was
                        .iter()
                        .find(|(id, _)| *id == o.id)
                        .map_or(time_s, |&(_, t)| t);
                    (o.id, since)
                }),
        );
        self.given_up.retain(|&(_, until)| until > time_s);
        let (slow, given_up) = (&self.slow_since, &self.given_up);
        let eligible = |id: AgentId| {
            slow.iter()
                .any(|&(s, since)| s == id && time_s - since >= cfg.slow_for_s)
                && !given_up.iter().any(|&(g, _)| g == id)
        };
        let current = self.overtaking();
        let pass = passing_goal(
            map, ego, ego_params, route_goal, others, current, &eligible, cfg,
        );
        match (pass, self.passing) {
            // The same pass, on too long: given up, and that vessel not passed for as long.
            (Some(p), Some((id, since))) if p.overtaken == id => {
                if time_s - since > cfg.max_pass_s {
                    self.given_up.push((id, time_s + cfg.max_pass_s));
                    self.passing = None;
                    return None;
                }
            }
            (Some(p), _) => self.passing = Some((p.overtaken, time_s)),
            (None, _) => self.passing = None,
        }
        pass
    }
}

/// How far to port of the overtaken vessel's centre the passing lane runs.
fn lane_offset(o: &Other<'_>, half_be: f64, cfg: &OvertakeConfig) -> f64 {
    0.5 * o.params.beam_m + half_be + cfg.clearance_m
}

fn goal_of(f: &Frame, o: &Other<'_>, half_le: f64, half_be: f64, cfg: &OvertakeConfig) -> Vec2 {
    f.world(
        0.5 * o.params.length_m + half_le + cfg.ahead_m,
        lane_offset(o, half_be, cfg),
    )
}

/// The passing lane from the overtaken vessel's stern (less the ego's length) to the goal keeps
/// the ego's half-beam plus the margin from the quays, and nobody who is not sailing the same way
/// is on it or beside it within `oncoming_clear_m` ahead.
fn lane_is_clear(
    map: &Map,
    f: &Frame,
    o: &Other<'_>,
    others: &[Other<'_>],
    half_le: f64,
    half_be: f64,
    cfg: &OvertakeConfig,
) -> bool {
    let half_lo = 0.5 * o.params.length_m;
    let b = lane_offset(o, half_be, cfg);
    let (from, to) = (-(half_lo + 2.0 * half_le), half_lo + half_le + cfg.ahead_m);
    let need = half_be + cfg.quay_margin_m;
    let steps = ((to - from) / 0.5).ceil().max(1.0) as usize;
    let room = (0..=steps).all(|k| {
        let a = from + (to - from) * k as f64 / steps as f64;
        map.clearance(f.world(a, b)) >= need
    });
    if !room {
        return false;
    }
    let cos_same = 0.5f64.sqrt();
    others.iter().filter(|x| x.id != o.id).all(|x| {
        let (a, bx) = f.local(x.state.position());
        let same_way = x.state.velocity().dot(f.h) >= cos_same * x.state.speed()
            && x.state.speed() >= cfg.min_speed_mps;
        let reach = 0.5 * x.params.length_m.hypot(x.params.beam_m);
        same_way
            || a < from - reach
            || a > half_lo + cfg.oncoming_clear_m
            || bx < 0.5 * o.params.beam_m - reach
            || bx > b + half_be + cfg.clearance_m + reach
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::moving as boat;
    use gracht_world::Map;

    /// A straight canal along x, its water from y = 5 to 5 + `width`.
    fn canal(width: f64) -> Map {
        let top = 5.0 + width;
        let text = format!(
            "code = \"SC\"\nname = \"straight\"\ndescription = \"test\"\nwidth_m = 200.0\nheight_m = {h}\n\n[[water]]\nname = \"canal\"\npoints = [[0.0, 5.0], [200.0, 5.0], [200.0, {top}], [0.0, {top}], [0.0, 5.0]]\n",
            h = top + 5.0
        );
        Map::from_toml_str(&text, "straight.toml", Some(0.25)).expect("a straight canal")
    }

    fn on() -> OvertakeConfig {
        OvertakeConfig {
            enabled: true,
            ..OvertakeConfig::default()
        }
    }

    #[test]
    fn a_slow_boat_ahead_in_a_wide_canal_is_passed_to_port_and_then_left() {
        let p = VesselParams::preset("roboat-full").expect("preset");
        let map = canal(24.0);
        let slow = Other {
            id: 7,
            state: boat(40.0, 9.0, 0.0, 0.6),
            params: &p,
        };
        let ego = boat(30.0, 9.0, 0.0, 1.5);
        let route = Vec2::new(45.0, 9.0);
        let pass = passing_goal(&map, &ego, &p, route, &[slow], None, &|_| true, &on())
            .expect("it passes");
        assert_eq!(pass.overtaken, 7);
        // 2 + 2 + 6 m ahead of its centre, 1 + 1 + 2 m to port (north, heading east).
        assert!((pass.goal.x - 50.0).abs() < 1e-9 && (pass.goal.y - 13.0).abs() < 1e-9);
        // Off: never.
        let off = OvertakeConfig::default();
        assert_eq!(
            passing_goal(&map, &ego, &p, route, &[slow], None, &|_| true, &off),
            None
        );
        // Alongside, it goes on; once its stern is 3 m ahead of the other's bow, it is done.
        let beside = boat(41.0, 13.0, 0.0, 1.5);
        assert!(
            passing_goal(&map, &beside, &p, route, &[slow], Some(7), &|_| true, &on()).is_some()
        );
        let past = boat(40.0 + 2.0 + 3.0 + 2.0 + 0.1, 13.0, 0.0, 1.5);
        assert_eq!(
            passing_goal(&map, &past, &p, route, &[slow], Some(7), &|_| true, &on()),
            None
        );
    }

    #[test]
    fn no_pass_in_a_narrow_canal_against_oncoming_traffic_or_of_a_fast_or_stopped_boat() {
        let p = VesselParams::preset("roboat-full").expect("preset");
        let ego = boat(30.0, 9.5, 0.0, 1.5);
        let route = Vec2::new(45.0, 9.5);
        let slow = |y: f64, speed: f64| Other {
            id: 7,
            state: boat(40.0, y, 0.0, speed),
            params: &p,
        };
        // 9 m: the lane 4 m to port of a boat in the middle is 0.5 m from the quay.
        let narrow = canal(9.0);
        assert_eq!(
            passing_goal(
                &narrow,
                &ego,
                &p,
                route,
                &[slow(9.5, 0.6)],
                None,
                &|_| true,
                &on()
            ),
            None
        );
        let wide = canal(24.0);
        let ego = boat(30.0, 9.0, 0.0, 1.5);
        let route = Vec2::new(45.0, 9.0);
        // Too fast (1.3 > 1.5 − 0.3) or stopped.
        for speed in [1.3, 0.0] {
            assert_eq!(
                passing_goal(
                    &wide,
                    &ego,
                    &p,
                    route,
                    &[slow(9.0, speed)],
                    None,
                    &|_| true,
                    &on()
                ),
                None,
                "{speed}"
            );
        }
        // Beside the line, not on it: nothing to overtake.
        assert_eq!(
            passing_goal(
                &wide,
                &ego,
                &p,
                route,
                &[slow(15.0, 0.6)],
                None,
                &|_| true,
                &on()
            ),
            None
        );
        // A boat coming the other way on the passing lane, 30 m ahead.
        let oncoming = Other {
            id: 8,
            state: boat(70.0, 13.0, std::f64::consts::PI, 1.2),
            params: &p,
        };
        assert_eq!(
            passing_goal(
                &wide,
                &ego,
                &p,
                route,
                &[slow(9.0, 0.6), oncoming],
                None,
                &|_| true,
                &on()
            ),
            None
        );
        // … but one on the overtaken boat's starboard side is no obstacle to the pass.
        let other_lane = Other {
            state: boat(70.0, 6.5, std::f64::consts::PI, 1.2),
            ..oncoming
        };
        assert!(
            passing_goal(
                &wide,
                &ego,
                &p,
                route,
                &[slow(9.0, 0.6), other_lane],
                None,
                &|_| true,
                &on()
            )
            .is_some()
        );
    }

    #[test]
    fn a_boat_is_passed_once_it_has_been_slow_for_a_while_and_a_pass_is_given_up_after_a_time() {
        let p = VesselParams::preset("roboat-full").expect("preset");
        let map = canal(24.0);
        let route = Vec2::new(45.0, 9.0);
        let ego = boat(30.0, 9.0, 0.0, 1.5);
        let slow = [Other {
            id: 7,
            state: boat(40.0, 9.0, 0.0, 0.6),
            params: &p,
        }];
        let mut st = OvertakeState::default();
        let at = |st: &mut OvertakeState, t: f64| st.step(&map, t, &ego, &p, route, &slow, &on());
        // Slow since 0 s: not before 5 s.
        assert_eq!(at(&mut st, 0.0), None);
        assert_eq!(at(&mut st, 4.9), None);
        assert!(at(&mut st, 5.0).is_some());
        assert_eq!(st.overtaking(), Some(7));
        // Still passing at 64.9 s (59.9 s in); at 65.1 s given up, and not tried again for 60 s.
        assert!(at(&mut st, 64.9).is_some());
        assert_eq!(at(&mut st, 65.1), None);
        assert_eq!(st.overtaking(), None);
        assert_eq!(at(&mut st, 100.0), None);
        assert!(at(&mut st, 125.2).is_some());
        // A boat that speeds up is no longer slow: its clock starts again.
        let fast = [Other {
            state: boat(40.0, 9.0, 0.0, 1.4),
            ..slow[0]
        }];
        let mut st = OvertakeState::default();
        assert_eq!(st.step(&map, 0.0, &ego, &p, route, &slow, &on()), None);
        assert_eq!(st.step(&map, 3.0, &ego, &p, route, &fast, &on()), None);
        assert_eq!(st.step(&map, 6.0, &ego, &p, route, &slow, &on()), None);
        assert!(st.step(&map, 11.0, &ego, &p, route, &slow, &on()).is_some());
    }

    #[test]
    fn bad_settings_are_named() {
        let mut c = on();
        c.max_course_deg = 95.0;
        assert!(
            c.validate()
                .unwrap_err()
                .contains("overtake.max_course_deg")
        );
        let mut c = on();
        c.ahead_m = f64::NAN;
        assert!(c.validate().unwrap_err().contains("overtake.ahead_m"));
        assert!(on().validate().is_ok());
    }
}
