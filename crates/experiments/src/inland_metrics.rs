//! Violations of the Dutch inland rules beyond head-on and crossing (`docs/rules.md`), counted
//! whether or not the planner had them on (`[cost.inland]`), so that a table can show them before
//! and after. Each is counted for the vessel that broke the rule, at most once per ordered pair
//! (give way, overtaking) or per spell (speed, keeping to starboard):
//!
//! - **give way** (CEVNI / BPR art. 6.02, 6.16): i must keep out of j's way — by class (a small
//!   craft and a vessel of 20 m or more or a passenger vessel; a motor craft and a sailing or
//!   rowing one; a rowing and a sailing one) or, neither class first, i on a side canal and j on
//!   the main canal — while j moves faster than 0.2 m/s, within 30 m and closing. A violation
//!   when i's hull then comes within 1 m of j's, or i's centre is on j's lane ahead of its bow
//!   (within both half-beams plus 1 m of its line, up to 2 m + 5 s at j's speed ahead);
//! - **overtaking** (art. 6.09–6.10): i comes up from astern of j (headings within 22.5°, i faster
//!   by 0.1 m/s, within 30 m) and passes it — i's centre gets ahead of j's. A violation when the
//!   fairway across j was narrower than both beams plus 4.5 m when it began, or when the hulls
//!   came within 1 m while alongside;
//! - **speed**: a vessel faster than the speed limit of the water it is on (a map's
//!   `speed_limit_kmh`) by more than 0.05 m/s for 1 s or longer — each such spell once;
//! - **keep to starboard** (art. 6.04): a vessel sailing (faster than 0.2 m/s) more than 1 m to
//!   port of a canal's centre line (the routes' lanes: not in open water) for 10 s or longer —
//!   each spell once; not while it overtakes (art. 6.10 has the overtaker pass to port): while a
//!   vessel sailing the same way (headings within 22.5°, faster than 0.2 m/s) is at most 10 m to
//!   its starboard and 15 m ahead or astern.

use gracht_world::{
    AgentId, Fairway, LaneField, Map, OrientedRect, RouteConfig, Vec2, VesselClass, VesselState,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

const MIN_SPEED: f64 = 0.2;
const RANGE: f64 = 30.0;
const SPEED_SPELL_S: f64 = 1.0;
const PORT_SPELL_S: f64 = 10.0;
const PORT_MARGIN_M: f64 = 1.0;

/// The inland rules' violations of one episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InlandCounts {
    pub give_way: usize,
    pub overtaking: usize,
    pub speed: usize,
    pub keep_starboard: usize,
}

impl InlandCounts {
    /// The rules broken, by name, with their counts.
    pub fn by_rule(&self) -> std::collections::BTreeMap<String, usize> {
        [
            ("give_way", self.give_way),
            ("overtaking", self.overtaking),
            ("speed", self.speed),
            ("keep_starboard", self.keep_starboard),
        ]
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .map(|(k, n)| (k.to_string(), n))
        .collect()
    }
    pub fn is_zero(&self) -> bool {
        self.total() == 0
    }
    pub fn total(&self) -> usize {
        self.give_way + self.overtaking + self.speed + self.keep_starboard
    }
}

impl std::ops::AddAssign for InlandCounts {
    fn add_assign(&mut self, o: Self) {
        self.give_way += o.give_way;
        self.overtaking += o.overtaking;
        self.speed += o.speed;
        self.keep_starboard += o.keep_starboard;
    }
}

/// An overtaking under way: whether the fairway allowed it and whether the hulls came too close.
#[derive(Clone, Copy, Debug)]
struct Overtaking {
    allowed: bool,
    too_close: bool,
}

/// Watches an episode, state by state, for violations of the inland rules.
#[derive(Clone, Debug)]
pub struct InlandMonitor {
    classes: BTreeMap<AgentId, VesselClass>,
    /// The vessels whose violations count (the autonomous ones).
    counted: BTreeSet<AgentId>,
    lanes: LaneField,
    give_way_open: BTreeSet<(AgentId, AgentId)>,
    give_way_pairs: BTreeSet<(AgentId, AgentId)>,
    overtaking: BTreeMap<(AgentId, AgentId), Overtaking>,
    overtaking_pairs: BTreeSet<(AgentId, AgentId)>,
    /// Per vessel: since when it has been too fast / to port, s, and whether that spell counted.
    fast_since: BTreeMap<AgentId, (f64, bool)>,
    port_since: BTreeMap<AgentId, (f64, bool)>,
    pub counts: InlandCounts,
}

fn hull(c: &VesselClass, q: &VesselState) -> OrientedRect {
    OrientedRect {
        center: q.position(),
        heading: q.heading,
        half_length: 0.5 * c.length_m,
        half_beam: 0.5 * c.beam_m,
    }
}

/// Whether the inland rules decide which of a vessel of class `ci` at `pi` and one of `cj` at
/// `pj` keeps out of the other's way — by class, or a side canal against the main canal
/// ([`gracht_world::map::gives_way`] either way round).
pub fn rules_decide(
    map: &Map,
    (ci, pi): (VesselClass, Vec2),
    (cj, pj): (VesselClass, Vec2),
) -> bool {
    let (a, b) = (
        (ci.priority(), map.water_rules(pi).fairway),
        (cj.priority(), map.water_rules(pj).fairway),
    );
    gracht_world::map::gives_way(a, b) || gracht_world::map::gives_way(b, a)
}

impl InlandMonitor {
    /// A monitor of `map` for vessels of these classes; only the violations of `counted` count.
    pub fn new(
        map: &Map,
        classes: impl IntoIterator<Item = (AgentId, VesselClass)>,
        counted: impl IntoIterator<Item = AgentId>,
    ) -> Self {
        let classes: BTreeMap<AgentId, VesselClass> = classes.into_iter().collect();
        let beam = classes.values().map(|c| c.beam_m).fold(2.0, f64::min);
        Self {
            classes,
            counted: counted.into_iter().collect(),
            lanes: LaneField::new(map, &RouteConfig::for_beam(beam)),
            give_way_open: BTreeSet::new(),
            give_way_pairs: BTreeSet::new(),
            overtaking: BTreeMap::new(),
            overtaking_pairs: BTreeSet::new(),
            fast_since: BTreeMap::new(),
            port_since: BTreeMap::new(),
            counts: InlandCounts::default(),
        }
    }

    /// Whether the inland rules decide which of `i` at `pi` and `j` at `pj` keeps out of the
    /// other's way — by class, or a side canal against the main canal — so that a crossing
    /// between them is the give-way rule's to judge, not COLREG's
    /// ([`crate::metrics::RuleMonitor::observe_with`]).
    pub fn decides(&self, map: &Map, (i, pi): (AgentId, Vec2), (j, pj): (AgentId, Vec2)) -> bool {
        rules_decide(map, (self.class(i), pi), (self.class(j), pj))
    }

    fn class(&self, id: AgentId) -> VesselClass {
        self.classes.get(&id).copied().unwrap_or_default()
    }

    /// Feeds the states of the vessels still in the scene at `time_s`.
    pub fn observe(&mut self, map: &Map, time_s: f64, vessels: &[(AgentId, VesselState)]) {
        let fairways: Vec<Option<Fairway>> = vessels
            .iter()
            .map(|(_, q)| map.water_rules(q.position()).fairway)
            .collect();
        for (a, (i, qi)) in vessels.iter().enumerate() {
            if !self.counted.contains(i) {
                continue;
            }
            let overtaking = vessels.iter().any(|(j, qj)| j != i && is_passing(qi, qj));
            self.solo_step(map, time_s, *i, qi, overtaking);
            for (b, (j, qj)) in vessels.iter().enumerate() {
                if i != j {
                    self.give_way_step((*i, *j), qi, qj, (fairways[a], fairways[b]));
                    self.overtaking_step(map, (*i, *j), qi, qj);
                }
            }
        }
    }

    /// Speed and keeping to starboard: one vessel's spells.
    fn solo_step(
        &mut self,
        map: &Map,
        time_s: f64,
        id: AgentId,
        q: &VesselState,
        overtaking: bool,
    ) {
        let limit = map.water_rules(q.position()).speed_limit_mps;
        let fast = limit.is_some_and(|l| q.speed() > l + 0.05);
        if spell(&mut self.fast_since, id, fast, time_s, SPEED_SPELL_S) {
            self.counts.speed += 1;
        }
        let port = q.speed() > MIN_SPEED
            && !overtaking
            && self
                .lanes
                .starboard_offset(q.position(), Vec2::from_angle(q.heading))
                .is_some_and(|o| o < -PORT_MARGIN_M);
        if spell(&mut self.port_since, id, port, time_s, PORT_SPELL_S) {
            self.counts.keep_starboard += 1;
        }
    }

    fn give_way_step(
        &mut self,
        key: (AgentId, AgentId),
        qi: &VesselState,
        qj: &VesselState,
        (fi, fj): (Option<Fairway>, Option<Fairway>),
    ) {
        let (ci, cj) = (self.class(key.0), self.class(key.1));
        let rel = qj.position() - qi.position();
        let d = rel.norm();
        if self.give_way_open.contains(&key) {
            if d > 1.5 * RANGE {
                self.give_way_open.remove(&key);
                return;
            }
            let hj = Vec2::from_angle(qj.heading);
            let e = qi.position() - qj.position();
            let (a, b) = (hj.dot(e) - 0.5 * cj.length_m, hj.cross(e).abs());
            let on_lane =
                a > 0.0 && a < 2.0 + 5.0 * qj.speed() && b < 0.5 * (ci.beam_m + cj.beam_m) + 1.0;
            let close = hull(&ci, qi).gap(&hull(&cj, qj)) < 1.0;
            if (on_lane || close) && self.give_way_pairs.insert(key) {
                self.counts.give_way += 1;
            }
            return;
        }
        let gives_way = gracht_world::map::gives_way((ci.priority(), fi), (cj.priority(), fj));
        let closing = rel.dot(qj.velocity() - qi.velocity()) < 0.0;
        if gives_way && qj.speed() > MIN_SPEED && d < RANGE && closing {
            self.give_way_open.insert(key);
        }
    }

    fn overtaking_step(
        &mut self,
        map: &Map,
        key: (AgentId, AgentId),
        qi: &VesselState,
        qj: &VesselState,
    ) {
        let (ci, cj) = (self.class(key.0), self.class(key.1));
        let hj = Vec2::from_angle(qj.heading);
        let e = qi.position() - qj.position();
        let along = hj.dot(e);
        if let Some(o) = self.overtaking.get_mut(&key) {
            if e.norm() > 1.5 * RANGE {
                self.overtaking.remove(&key);
                return;
            }
            if along.abs() < 0.5 * (ci.length_m + cj.length_m) + 1.0
                && hull(&ci, qi).gap(&hull(&cj, qj)) < 1.0
            {
                o.too_close = true;
            }
            if along > 0.0 {
                // Passed.
                let o = *o;
                self.overtaking.remove(&key);
                if (!o.allowed || o.too_close) && self.overtaking_pairs.insert(key) {
                    self.counts.overtaking += 1;
                }
            }
            return;
        }
        let same_way = Vec2::from_angle(qi.heading).dot(hj) > 22.5f64.to_radians().cos();
        if same_way
            && along < 0.0
            && e.norm() < RANGE
            && hj.cross(e).abs() < 0.5 * RANGE
            && qj.speed() > MIN_SPEED
            && qi.speed() > qj.speed() + 0.1
        {
            let width = fairway_width(map, qj.position(), hj);
            let needed = ci.beam_m + cj.beam_m + 4.5;
            self.overtaking.insert(
                key,
                Overtaking {
                    allowed: width >= needed,
                    too_close: false,
                },
            );
        }
    }
}

/// The free width of the fairway across `p` perpendicular to the unit heading `h`, m (0.25 m
/// steps, up to 60 m each side).
pub fn fairway_width(map: &Map, p: Vec2, h: Vec2) -> f64 {
    let n = Vec2::new(-h.y, h.x);
    let side = |s: f64| {
        let mut d = 0.0;
        while d < 60.0 {
            let next = d + 0.25;
            if map.clearance(p + n * (s * next)) <= 0.0 {
                break;
            }
            d = next;
        }
        d
    };
    side(1.0) + side(-1.0)
}

/// Tracks a per-vessel spell: `on` now, since when; true the moment it has lasted `min_s` (once
/// per spell).
fn spell(
    since: &mut BTreeMap<AgentId, (f64, bool)>,
    id: AgentId,
    on: bool,
    time_s: f64,
    min_s: f64,
) -> bool {
    if !on {
        since.remove(&id);
        return false;
    }
    let (start, counted) = since.entry(id).or_insert((time_s, false));
    if !*counted && time_s - *start >= min_s - 1e-9 {
        *counted = true;
        return true;
    }
    false
}

/// `i` is overtaking `j` (or sailing past it) on `j`'s port side: both sailing the same way
/// (headings within 22.5°, `j` faster than 0.2 m/s), `j` at most 10 m to `i`'s starboard and
/// `i`'s centre within 15 m ahead or astern of `j`'s.
fn is_passing(qi: &VesselState, qj: &VesselState) -> bool {
    let (hi, hj) = (Vec2::from_angle(qi.heading), Vec2::from_angle(qj.heading));
    if qj.speed() <= MIN_SPEED || hi.dot(hj) < 22.5f64.to_radians().cos() {
        return false;
    }
    let d = qi.position() - qj.position();
    let (along, to_port) = (d.dot(hj), d.dot(hj.perp()));
    along.abs() <= 15.0 && (0.0..=10.0).contains(&to_port)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gracht_world::VesselType;

    fn canal() -> Map {
        gracht_world::test_maps::load(gracht_world::test_maps::STRAIGHT_CANAL, 0.1)
    }

    fn boat(x: f64, y: f64, heading: f64, speed: f64) -> VesselState {
        VesselState {
            x,
            y,
            heading,
            vx: speed * heading.cos(),
            vy: speed * heading.sin(),
            yaw_rate: 0.0,
        }
    }

    fn small() -> VesselClass {
        VesselClass::default()
    }

    #[test]
    fn a_small_craft_on_a_passenger_boats_lane_is_a_give_way_violation() {
        let map = canal();
        let (y0, w) = lane_y(&map);
        let big = VesselClass {
            kind: VesselType::Passenger,
            length_m: 20.0,
            beam_m: 4.0,
        };
        for (dy, expected) in [(0.0, 1), (0.5 * w - 1.5, 0)] {
            let mut m = InlandMonitor::new(&map, [(0, small()), (1, big)], [0]);
            // 0 heads east along the centre line, 1 comes west: 0 sails into its lane ahead, or
            // (offset) passes beside it.
            for k in 0..300 {
                let t = k as f64 * 0.1;
                let q0 = boat(20.0 + 1.0 * t, y0 + dy, 0.0, 1.0);
                let q1 = boat(60.0 - 1.0 * t, y0 - 0.0, std::f64::consts::PI, 1.0);
                m.observe(&map, t, &[(0, q0), (1, q1)]);
            }
            assert_eq!(m.counts.give_way, expected, "offset {dy}");
        }
    }

    #[test]
    fn the_inland_rules_decide_between_classes_or_fairways_not_between_equals() {
        let map = canal();
        let rower = VesselClass {
            kind: VesselType::Rowing,
            ..small()
        };
        let m = InlandMonitor::new(&map, [(0, small()), (1, rower), (2, small())], []);
        let (p, q) = (Vec2::new(30.0, 20.0), Vec2::new(40.0, 20.0));
        // A motor boat and a rower: the rules say who keeps clear, either way round.
        assert!(m.decides(&map, (0, p), (1, q)));
        assert!(m.decides(&map, (1, p), (0, q)));
        // Two motor boats on untagged water: COLREG's to judge.
        assert!(!m.decides(&map, (0, p), (2, q)));
        // On a side canal against the main canal: the rules decide.
        let tagged = Map::from_toml_str(
            r#"
code = "TJ"
name = "t-junction"
description = "A side canal (south) meeting a main canal (test)"
width_m = 60.0
height_m = 60.0
[[water]]
name = "main"
fairway = "main"
points = [[0.0, 30.0], [60.0, 30.0], [60.0, 50.0], [0.0, 50.0], [0.0, 30.0]]
[[water]]
name = "side"
fairway = "side"
points = [[25.0, 0.0], [35.0, 0.0], [35.0, 30.0], [25.0, 30.0], [25.0, 0.0]]
"#,
            "t.toml",
            Some(0.5),
        )
        .unwrap();
        let m = InlandMonitor::new(&tagged, [(0, small()), (2, small())], []);
        let (side, main) = (Vec2::new(30.0, 20.0), Vec2::new(20.0, 40.0));
        assert!(m.decides(&tagged, (0, side), (2, main)));
        assert!(m.decides(&tagged, (2, main), (0, side)));
        assert!(!m.decides(&tagged, (0, main), (2, Vec2::new(45.0, 40.0))));
    }

    #[test]
    fn speeding_and_sailing_to_port_are_counted_once_per_spell() {
        let map = canal();
        let (y0, _) = lane_y(&map);
        let mut m = InlandMonitor::new(&map, [(0, small())], [0]);
        // 1 m to port of the centre line for 12 s, then on it: one spell; two motor boats, no
        // speed limit on the test canal: none for speed.
        for k in 0..200 {
            let t = k as f64 * 0.1;
            let y = if t < 12.0 { y0 + 1.6 } else { y0 };
            m.observe(&map, t, &[(0, boat(10.0 + t, y, 0.0, 1.0))]);
        }
        assert_eq!(m.counts.keep_starboard, 1);
        assert_eq!(m.counts.speed, 0);
        // Heading west at the same offset is its starboard side: none.
        let mut m = InlandMonitor::new(&map, [(0, small())], [0]);
        for k in 0..200 {
            let t = k as f64 * 0.1;
            m.observe(
                &map,
                t,
                &[(0, boat(80.0 - t, y0 + 1.6, std::f64::consts::PI, 1.0))],
            );
        }
        assert_eq!(m.counts.keep_starboard, 0);
        // The same 12 s to port while overtaking a slower boat in the lane: none.
        let mut m = InlandMonitor::new(&map, [(0, small()), (1, small())], [0]);
        for k in 0..200 {
            let t = k as f64 * 0.1;
            let y = if t < 12.0 { y0 + 1.6 } else { y0 };
            m.observe(
                &map,
                t,
                &[
                    (0, boat(10.0 + 1.2 * t, y, 0.0, 1.2)),
                    (1, boat(16.0 + 0.6 * t, y0 - 2.5, 0.0, 0.6)),
                ],
            );
        }
        assert_eq!(m.counts.keep_starboard, 0);
    }

    /// The centre line's y and the width of the test canal.
    fn lane_y(map: &Map) -> (f64, f64) {
        let x = 0.5 * map.width_m;
        let w = fairway_width(map, Vec2::new(x, 0.5 * map.height_m), Vec2::new(1.0, 0.0));
        (0.5 * map.height_m, w)
    }
}
