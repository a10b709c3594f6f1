//! What to draw over a map: vessel tracks, their plans at one moment, and the words around them.
//!
//! A [`Scene`] is plain data, independent of the output format, so that the still pictures of this
//! crate, an animation (one scene per frame, moving [`Scene::time_s`]) and an HTML replay can all
//! be built from the same description of a run.

use gracht_world::geometry::Aabb;
use gracht_world::{AgentId, Vec2, VesselParams, VesselState};

/// Default goal tolerance drawn around every goal, m (the simulator's default).
pub const DEFAULT_GOAL_TOLERANCE_M: f64 = 2.0;

/// Everything drawn over the map.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Title line; the map's title and code follow it. `None`: the map's title and code only.
    pub title: Option<String>,
    /// A smaller line under the title, e.g. the method and the episode's outcome.
    pub caption: Option<String>,
    /// The vessels, in the order of their colours ([`Scene::colours`]: autonomous vessels and
    /// traffic never share one).
    pub vessels: Vec<VesselTrack>,
    /// The moment shown, s: tracks are drawn up to it, the pose at it is the filled hull, and the
    /// vessels' `planned` trajectories and `local_goal`s belong to it. `None`: the whole run, the
    /// filled hull is each vessel's last state.
    pub time_s: Option<f64>,
    /// Radius of the circle drawn around every goal, m (default: 2, the simulator's tolerance).
    pub goal_tolerance_m: f64,
}

impl Scene {
    /// Each vessel's colour ([`crate::style::fleet_colours`]).
    pub fn colours(&self) -> Vec<[u8; 3]> {
        let autonomous: Vec<bool> = self.vessels.iter().map(|v| v.autonomous).collect();
        crate::style::fleet_colours(&autonomous)
    }
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            title: None,
            caption: None,
            vessels: Vec::new(),
            time_s: None,
            goal_tolerance_m: DEFAULT_GOAL_TOLERANCE_M,
        }
    }
}

impl Scene {
    /// The rectangle around every start, goal, state, planned point and local goal, grown by
    /// `margin_m` on each side (a view for [`crate::RenderOptions::view`]); `None` without vessels.
    pub fn extent(&self, margin_m: f64) -> Option<Aabb> {
        let points = self.vessels.iter().flat_map(|v| {
            [v.start, v.goal]
                .into_iter()
                .chain(v.states.iter().map(|(_, s)| s.position()))
                .chain(v.planned.iter().copied())
                .chain(v.local_goal)
        });
        let mut bb: Option<Aabb> = None;
        for p in points.filter(|p| p.is_finite()) {
            let b = bb.get_or_insert(Aabb { min: p, max: p });
            b.min = Vec2::new(b.min.x.min(p.x), b.min.y.min(p.y));
            b.max = Vec2::new(b.max.x.max(p.x), b.max.y.max(p.y));
        }
        bb.map(|b| Aabb {
            min: b.min - Vec2::new(margin_m, margin_m),
            max: b.max + Vec2::new(margin_m, margin_m),
        })
    }
}

/// One vessel's run.
#[derive(Clone, Debug, PartialEq)]
pub struct VesselTrack {
    pub id: AgentId,
    /// Shown in the legend, e.g. `"vessel 0"` or `"ego"`.
    pub label: String,
    /// Hull length L, m.
    pub length_m: f64,
    /// Hull beam B, m.
    pub beam_m: f64,
    /// `(time s, state)` in non-decreasing time order.
    pub states: Vec<(f64, VesselState)>,
    pub start: Vec2,
    pub goal: Vec2,
    /// The planned (optimal) trajectory at the scene's time, world positions; empty: none drawn.
    pub planned: Vec<Vec2>,
    /// The local goal at the scene's time, if any.
    pub local_goal: Option<Vec2>,
    /// Planned by the method (`true`), or non-cooperative traffic steered by its own behaviour
    /// (mixed traffic): drawn with a dashed track and a hollow hull.
    pub autonomous: bool,
    /// Cooperation-aware planning, at the scene's time: how much this vessel estimated each
    /// neighbour to cooperate (0–1) and whether it planned it jointly — drawn as a ring around
    /// the neighbour in this vessel's colour (solid: joint, dashed: a fixed obstacle) with the
    /// estimate in per cent. Empty: none drawn.
    pub cooperation: Vec<(AgentId, f64, bool)>,
}

impl VesselTrack {
    /// A track with no states yet, for a vessel with the hull of `params`.
    pub fn new(
        id: AgentId,
        label: impl Into<String>,
        params: &VesselParams,
        start: Vec2,
        goal: Vec2,
    ) -> Self {
        Self {
            id,
            label: label.into(),
            length_m: params.length_m,
            beam_m: params.beam_m,
            states: Vec::new(),
            start,
            goal,
            planned: Vec::new(),
            local_goal: None,
            autonomous: true,
            cooperation: Vec::new(),
        }
    }

    /// Appends a state at `time_s`.
    pub fn push(&mut self, time_s: f64, state: VesselState) {
        self.states.push((time_s, state));
    }

    /// The states up to and including `until_s` (all of them for `None`).
    pub(crate) fn states_until(&self, until_s: Option<f64>) -> &[(f64, VesselState)] {
        match until_s {
            None => &self.states,
            Some(t) => {
                let n = self.states.partition_point(|(ts, _)| *ts <= t);
                &self.states[..n]
            }
        }
    }

    /// Why this track cannot be drawn, if it cannot.
    pub(crate) fn problem(&self) -> Option<String> {
        let who = format!("vessel {} (`{}`)", self.id, self.label);
        if !(self.length_m.is_finite()
            && self.length_m > 0.0
            && self.beam_m.is_finite()
            && self.beam_m > 0.0)
        {
            return Some(format!(
                "{who}: hull {} m × {} m must be positive",
                self.length_m, self.beam_m
            ));
        }
        if !self.start.is_finite() || !self.goal.is_finite() {
            return Some(format!("{who}: start or goal is not finite"));
        }
        for (i, (t, s)) in self.states.iter().enumerate() {
            if !t.is_finite() || !s.is_finite() {
                return Some(format!("{who}: state {i} (t = {t} s) is not finite"));
            }
            if i > 0 && *t < self.states[i - 1].0 {
                return Some(format!(
                    "{who}: state {i} goes back in time ({t} s after {} s)",
                    self.states[i - 1].0
                ));
            }
        }
        if self.planned.iter().any(|p| !p.is_finite())
            || self.local_goal.is_some_and(|g| !g.is_finite())
        {
            return Some(format!(
                "{who}: planned trajectory or local goal is not finite"
            ));
        }
        None
    }
}
