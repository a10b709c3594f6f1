//! The simulator: every vessel stepped with the same model, hull–hull and hull–obstacle contact,
//! arrival, and the episode outcome (success, collision, deadlock).
//!
//! State is explicit — a [`World`] owns everything — so any number of worlds can run at once.

use crate::error::WorldError;
use crate::geometry::Vec2;
use crate::map::Map;
use crate::route::{Route, RouteFollower};
use crate::traffic::VesselKind;
use crate::vessel::{self, Thrust, VesselParams, VesselState};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

pub use crate::vessel::AgentId;

/// Simulator settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Time step, s (default: 0.1).
    pub dt_s: f64,
    /// A vessel this close to its goal is done and leaves the scene, m (default: 2.0).
    pub goal_tolerance_m: f64,
    /// Shortest episode timeout, s (default: 60).
    pub min_timeout_s: f64,
    /// The timeout is at least this many times the longest route's length over v_ref (default: 3).
    pub timeout_route_factor: f64,
    /// End as a deadlock when no vessel has progressed along its route for this long, s (default: 20).
    pub stall_timeout_s: f64,
    /// Progress smaller than this does not count, m (default: 0.5).
    pub stall_progress_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.1,
            goal_tolerance_m: 2.0,
            min_timeout_s: 60.0,
            timeout_route_factor: 3.0,
            stall_timeout_s: 20.0,
            stall_progress_m: 0.5,
        }
    }
}

impl SimConfig {
    /// The episode timeout when the longest route takes `longest_route_s` at cruise speed:
    /// max(min_timeout_s, timeout_route_factor · longest_route_s).
    pub fn timeout_for(&self, longest_route_s: f64) -> f64 {
        self.min_timeout_s
            .max(self.timeout_route_factor * longest_route_s)
    }

    pub fn validate(&self, origin: &str) -> Result<(), WorldError> {
        // Ranges that bound an episode's work: a step of 1e-300 s would never end.
        for (key, v, lo, hi) in [
            ("dt_s", self.dt_s, 0.001, 1.0),
            ("goal_tolerance_m", self.goal_tolerance_m, 0.01, 100.0),
            ("min_timeout_s", self.min_timeout_s, 0.1, 1e5),
            (
                "timeout_route_factor",
                self.timeout_route_factor,
                1e-3,
                100.0,
            ),
            ("stall_timeout_s", self.stall_timeout_s, 0.1, 1e5),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(WorldError::config(
                    origin,
                    format!("sim.{key}"),
                    format!("must be in [{lo}, {hi}], got {v}"),
                ));
            }
        }
        if !(self.stall_progress_m.is_finite() && self.stall_progress_m >= 0.0) {
            return Err(WorldError::config(
                origin,
                "sim.stall_progress_m",
                "must be ≥ 0",
            ));
        }
        Ok(())
    }
}

/// Where a vessel is in its episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status")]
pub enum VesselStatus {
    Active,
    /// Reached its goal at `time_s` and left the scene.
    Done {
        time_s: f64,
    },
    /// Touched another hull or an obstacle.
    Collided,
}

/// One vessel in the simulator.
#[derive(Clone, Debug)]
pub struct SimVessel {
    pub id: AgentId,
    pub params: VesselParams,
    pub state: VesselState,
    pub goal: Vec2,
    pub status: VesselStatus,
    /// Distance sailed so far, m.
    pub distance_m: f64,
    /// Last input applied (after clamping), N.
    pub last_input: Thrust,
    /// Who steers it: the planners (autonomous), or its own behaviour (`traffic`), which the
    /// episode applies through [`World::step_mixed`].
    pub kind: VesselKind,
}

impl SimVessel {
    pub fn new(id: AgentId, params: VesselParams, state: VesselState, goal: Vec2) -> Self {
        Self {
            id,
            params,
            state,
            goal,
            status: VesselStatus::Active,
            distance_m: 0.0,
            last_input: [0.0; 4],
            kind: VesselKind::Autonomous,
        }
    }
    pub fn is_active(&self) -> bool {
        self.status == VesselStatus::Active
    }
    pub fn hull(&self) -> crate::geometry::OrientedRect {
        self.params.hull(self.state.position(), self.state.heading)
    }
}

/// What a collision hit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "with")]
pub enum Contact {
    Vessel { other: AgentId },
    Obstacle,
}

/// Why an episode counts as a deadlock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeadlockReason {
    Timeout,
    Stalled,
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum Outcome {
    Success {
        time_s: f64,
    },
    Collision {
        time_s: f64,
        vessel: AgentId,
        contact: Contact,
    },
    Deadlock {
        time_s: f64,
        reason: DeadlockReason,
    },
}

/// The kind of an [`Outcome`] without its details: what suite rows, dataset summaries and tables
/// record (serialised as `success`, `collision`, `deadlock`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    Success,
    Collision,
    Deadlock,
}

impl OutcomeKind {
    /// Every kind, in the order tables list them.
    pub const ALL: [OutcomeKind; 3] = [
        OutcomeKind::Success,
        OutcomeKind::Collision,
        OutcomeKind::Deadlock,
    ];

    pub fn label(self) -> &'static str {
        match self {
            OutcomeKind::Success => "success",
            OutcomeKind::Collision => "collision",
            OutcomeKind::Deadlock => "deadlock",
        }
    }
}

impl std::fmt::Display for OutcomeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

impl std::str::FromStr for OutcomeKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        OutcomeKind::ALL
            .into_iter()
            .find(|k| k.label() == s)
            .ok_or_else(|| {
                format!("unknown outcome `{s}` (expected success, collision or deadlock)")
            })
    }
}

impl Outcome {
    pub fn kind(&self) -> OutcomeKind {
        match self {
            Outcome::Success { .. } => OutcomeKind::Success,
            Outcome::Collision { .. } => OutcomeKind::Collision,
            Outcome::Deadlock { .. } => OutcomeKind::Deadlock,
        }
    }
    pub fn label(&self) -> &'static str {
        self.kind().label()
    }
    pub fn time_s(&self) -> f64 {
        match *self {
            Outcome::Success { time_s }
            | Outcome::Collision { time_s, .. }
            | Outcome::Deadlock { time_s, .. } => time_s,
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Success { time_s } => write!(f, "success after {time_s:.1} s"),
            Outcome::Collision {
                time_s,
                vessel,
                contact: Contact::Obstacle,
            } => {
                write!(
                    f,
                    "collision at {time_s:.1} s: vessel {vessel} hit an obstacle"
                )
            }
            Outcome::Collision {
                time_s,
                vessel,
                contact: Contact::Vessel { other },
            } => {
                write!(
                    f,
                    "collision at {time_s:.1} s: vessels {vessel} and {other}"
                )
            }
            Outcome::Deadlock { time_s, reason } => write!(
                f,
                "deadlock at {time_s:.1} s ({})",
                match reason {
                    DeadlockReason::Timeout => "timeout",
                    DeadlockReason::Stalled => "no progress",
                }
            ),
        }
    }
}

/// A multi-vessel world on one map.
#[derive(Clone, Debug)]
pub struct World {
    pub map: Arc<Map>,
    pub config: SimConfig,
    pub vessels: Vec<SimVessel>,
    /// One route per vessel, used for progress (deadlock detection) and the timeout.
    pub followers: Vec<RouteFollower>,
    pub time_s: f64,
    pub step_index: u64,
    /// The episode ends as a deadlock at this time, s.
    pub timeout_s: f64,
    best_remaining: Vec<f64>,
    last_progress_s: f64,
    outcome: Option<Outcome>,
}

impl World {
    /// A world at time 0. `routes[i]` is vessel i's global route. Fails when the starts overlap an
    /// obstacle or each other.
    pub fn new(
        map: Arc<Map>,
        config: SimConfig,
        vessels: Vec<SimVessel>,
        routes: Vec<Route>,
    ) -> Result<World, WorldError> {
        config.validate("sim config")?;
        if routes.len() != vessels.len() {
            return Err(WorldError::Simulation {
                message: format!("{} vessels but {} routes", vessels.len(), routes.len()),
            });
        }
        for (i, v) in vessels.iter().enumerate() {
            if !v.state.is_finite() {
                return Err(WorldError::Simulation {
                    message: format!("vessel {} has a non-finite start state", v.id),
                });
            }
            if map.hull_collides(&v.hull()) {
                return Err(WorldError::Simulation {
                    message: format!(
                        "vessel {} starts in contact with an obstacle at ({:.1}, {:.1})",
                        v.id, v.state.x, v.state.y
                    ),
                });
            }
            for o in &vessels[..i] {
                if o.id == v.id {
                    return Err(WorldError::Simulation {
                        message: format!("vessel id {} is used twice", v.id),
                    });
                }
                if v.hull().overlaps(&o.hull()) {
                    return Err(WorldError::Simulation {
                        message: format!("vessels {} and {} start overlapping", o.id, v.id),
                    });
                }
            }
        }
        // The episode is the autonomous vessels' (all of them when none is).
        let any_autonomous = vessels.iter().any(|v| v.kind.is_autonomous());
        let longest = vessels
            .iter()
            .zip(&routes)
            .filter(|(v, _)| v.kind.is_autonomous() || !any_autonomous)
            .map(|(v, r)| r.length() / v.params.v_ref_mps)
            .fold(0.0, f64::max);
        let timeout_s = config.timeout_for(longest);
        let followers: Vec<RouteFollower> = routes.into_iter().map(RouteFollower::new).collect();
        let best_remaining = followers.iter().map(|f| f.remaining_m()).collect();
        Ok(World {
            map,
            config,
            vessels,
            followers,
            time_s: 0.0,
            step_index: 0,
            timeout_s,
            best_remaining,
            last_progress_s: 0.0,
            outcome: None,
        })
    }

    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    pub fn is_over(&self) -> bool {
        self.outcome.is_some()
    }

    /// Applies `inputs[i]` (clamped to the vessel's limits) to vessel i for one step; inputs of
    /// vessels that are done are ignored. Returns the outcome once the episode is over.
    pub fn step(&mut self, inputs: &[Thrust]) -> Result<Option<Outcome>, WorldError> {
        self.step_mixed(inputs, &[])
    }

    /// [`World::step`] where `placed[i]`, when given, is vessel i's next state (a driven,
    /// non-cooperative vessel: its input is ignored). Vessels that are not autonomous do not end
    /// the episode: it succeeds when every autonomous vessel has arrived (every vessel, when
    /// none is autonomous), its timeout and stall count the autonomous vessels' progress, two
    /// driven vessels pass through each other, and a driven vessel's contact with land is not
    /// a collision (its behaviour put it there, not a planner). A driven vessel leaves the scene
    /// at its goal like the others.
    pub fn step_mixed(
        &mut self,
        inputs: &[Thrust],
        placed: &[Option<VesselState>],
    ) -> Result<Option<Outcome>, WorldError> {
        if let Some(o) = self.outcome {
            return Ok(Some(o));
        }
        if !placed.is_empty() && placed.len() != self.vessels.len() {
            return Err(WorldError::Simulation {
                message: format!(
                    "step got {} placed states for {} vessels",
                    placed.len(),
                    self.vessels.len()
                ),
            });
        }
        if inputs.len() != self.vessels.len() {
            return Err(WorldError::Simulation {
                message: format!(
                    "step got {} inputs for {} vessels",
                    inputs.len(),
                    self.vessels.len()
                ),
            });
        }
        let dt = self.config.dt_s;
        for (i, (v, u)) in self.vessels.iter_mut().zip(inputs).enumerate() {
            if !v.is_active() {
                continue;
            }
            if let Some(Some(next)) = placed.get(i) {
                if !next.is_finite() {
                    return Err(WorldError::Simulation {
                        message: format!("vessel {} was placed at a non-finite state", v.id),
                    });
                }
                let mut next = *next;
                next.heading = crate::geometry::wrap_angle(next.heading);
                v.distance_m += next.position().distance(v.state.position());
                v.state = next;
                v.last_input = [0.0; 4];
                continue;
            }
            let u = vessel::clamp_thrust(&v.params, u);
            let mut next = vessel::step(&v.params, &v.state, &u, dt);
            next.heading = crate::geometry::wrap_angle(next.heading);
            v.distance_m += next.position().distance(v.state.position());
            v.state = next;
            v.last_input = u;
        }
        self.time_s = (self.step_index + 1) as f64 * dt;
        self.step_index += 1;

        if let Some(o) = self.check_collisions() {
            self.outcome = Some(o);
            return Ok(self.outcome);
        }
        let tol = self.config.goal_tolerance_m;
        let any_autonomous = self.vessels.iter().any(|v| v.kind.is_autonomous());
        for (k, v) in self.vessels.iter_mut().enumerate() {
            if !v.is_active() {
                continue;
            }
            let counts = v.kind.is_autonomous() || !any_autonomous;
            let remaining = {
                self.followers[k].update(v.state.position());
                self.followers[k].remaining_m()
            };
            if v.state.position().distance(v.goal) <= tol {
                v.status = VesselStatus::Done {
                    time_s: self.time_s,
                };
                if counts {
                    self.last_progress_s = self.time_s;
                }
            } else if remaining < self.best_remaining[k] - self.config.stall_progress_m {
                self.best_remaining[k] = remaining;
                if counts {
                    self.last_progress_s = self.time_s;
                }
            }
        }
        let eps = 1e-9;
        let finished = self
            .vessels
            .iter()
            .filter(|v| v.kind.is_autonomous() || !any_autonomous)
            .all(|v| !v.is_active());
        self.outcome = if finished {
            Some(Outcome::Success {
                time_s: self.time_s,
            })
        } else if self.time_s >= self.timeout_s - eps {
            Some(Outcome::Deadlock {
                time_s: self.time_s,
                reason: DeadlockReason::Timeout,
            })
        } else if self.time_s - self.last_progress_s >= self.config.stall_timeout_s - eps {
            Some(Outcome::Deadlock {
                time_s: self.time_s,
                reason: DeadlockReason::Stalled,
            })
        } else {
            None
        };
        Ok(self.outcome)
    }

    fn check_collisions(&mut self) -> Option<Outcome> {
        let t = self.time_s;
        let n = self.vessels.len();
        for i in 0..n {
            if !self.vessels[i].is_active() {
                continue;
            }
            let hi = self.vessels[i].hull();
            let driven_i = !self.vessels[i].kind.is_autonomous();
            if !driven_i && self.map.hull_collides(&hi) {
                self.vessels[i].status = VesselStatus::Collided;
                return Some(Outcome::Collision {
                    time_s: t,
                    vessel: self.vessels[i].id,
                    contact: Contact::Obstacle,
                });
            }
            for j in (i + 1)..n {
                if !self.vessels[j].is_active()
                    || (driven_i && !self.vessels[j].kind.is_autonomous())
                {
                    continue;
                }
                let far = 2.0 * (hi.circumradius() + self.vessels[j].hull().circumradius());
                if self.vessels[i]
                    .state
                    .position()
                    .distance(self.vessels[j].state.position())
                    > far
                {
                    continue;
                }
                if hi.overlaps(&self.vessels[j].hull()) {
                    self.vessels[i].status = VesselStatus::Collided;
                    self.vessels[j].status = VesselStatus::Collided;
                    let other = self.vessels[j].id;
                    return Some(Outcome::Collision {
                        time_s: t,
                        vessel: self.vessels[i].id,
                        contact: Contact::Vessel { other },
                    });
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: (f64, f64), b: (f64, f64)) -> Route {
        Route::from_points(vec![Vec2::new(a.0, a.1), Vec2::new(b.0, b.1)])
    }

    #[test]
    fn driven_vessels_do_not_end_the_episode_and_pass_through_each_other() {
        let map = std::sync::Arc::new(straight());
        let p = VesselParams::preset("roboat-full").unwrap();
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

    #[test]
    fn unbounded_simulator_settings_are_refused_with_their_range() {
        for (cfg, key) in [
            (
                SimConfig {
                    dt_s: 1e-300,
                    ..SimConfig::default()
                },
                "sim.dt_s",
            ),
            (
                SimConfig {
                    min_timeout_s: 1e12,
                    ..SimConfig::default()
                },
                "sim.min_timeout_s",
            ),
            (
                SimConfig {
                    goal_tolerance_m: f64::NAN,
                    ..SimConfig::default()
                },
                "sim.goal_tolerance_m",
            ),
        ] {
            let e = cfg.validate("x.toml").unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("must be in ["), "{e}");
        }
        SimConfig::default().validate("x.toml").unwrap();
    }
    use crate::map::tests::straight;
    use crate::route::{RouteConfig, RoutePlanner};

    fn full() -> VesselParams {
        VesselParams::preset("roboat-full").unwrap()
    }

    /// Steps `world` with the same inputs for every vessel until the episode ends.
    fn run_to_end(world: &mut World, input: Thrust) -> Outcome {
        loop {
            let n = world.vessels.len();
            if let Some(o) = world.step(&vec![input; n]).unwrap() {
                return o;
            }
        }
    }

    fn world_with(starts: &[(Vec2, f64, Vec2)]) -> World {
        let map = Arc::new(straight());
        let rp = RoutePlanner::new(&map, RouteConfig::for_beam(2.0));
        let mut vessels = Vec::new();
        let mut routes = Vec::new();
        for (i, (p, h, g)) in starts.iter().enumerate() {
            vessels.push(SimVessel::new(
                i as AgentId,
                full(),
                VesselState::at_rest(*p, *h),
                *g,
            ));
            routes.push(rp.plan(*p, *g).unwrap());
        }
        World::new(map, SimConfig::default(), vessels, routes).unwrap()
    }

    #[test]
    fn head_on_vessels_collide() {
        let mut w = world_with(&[
            (Vec2::new(30.0, 20.0), 0.0, Vec2::new(90.0, 20.0)),
            (
                Vec2::new(60.0, 20.0),
                std::f64::consts::PI,
                Vec2::new(10.0, 20.0),
            ),
        ]);
        let full_ahead = [225.0, 225.0, 0.0, 0.0];
        let out = run_to_end(&mut w, full_ahead);
        match out {
            Outcome::Collision {
                vessel: 0,
                contact: Contact::Vessel { other: 1 },
                time_s,
            } => {
                // 30 m gap minus one hull length, closing at up to 3.6 m/s: not before ~7 s.
                assert!(time_s > 7.0 && time_s < 20.0, "{time_s}");
            }
            o => panic!("expected a head-on collision, got {o:?}"),
        }
        let d = w.vessels[0]
            .state
            .position()
            .distance(w.vessels[1].state.position());
        assert!(d <= 4.0 + 0.4, "hulls just touched: centres {d} m apart");
    }

    #[test]
    fn vessel_driven_into_quay_collides() {
        let mut w = world_with(&[(
            Vec2::new(30.0, 20.0),
            -std::f64::consts::FRAC_PI_2,
            Vec2::new(90.0, 20.0),
        )]);
        let out = run_to_end(&mut w, [225.0, 225.0, 0.0, 0.0]);
        assert!(
            matches!(
                out,
                Outcome::Collision {
                    contact: Contact::Obstacle,
                    ..
                }
            ),
            "{out:?}"
        );
        // The quay is at y = 8; the bow (2 m ahead of the centre) touched it.
        assert!(
            (w.vessels[0].state.y - 10.0).abs() < 0.3,
            "{}",
            w.vessels[0].state.y
        );
    }

    #[test]
    fn arrival_success_and_deadlock() {
        // Driven straight east along its route: done, success.
        let mut w = world_with(&[(Vec2::new(30.0, 20.0), 0.0, Vec2::new(60.0, 20.0))]);
        let out = run_to_end(&mut w, [100.0, 100.0, 0.0, 0.0]);
        assert!(matches!(out, Outcome::Success { .. }), "{out:?}");
        assert!(w.vessels[0].distance_m > 27.0 && w.vessels[0].distance_m < 30.0);
        // Sitting still: no progress for 20 s ⇒ deadlock (stalled), long before the timeout.
        let mut w = world_with(&[(Vec2::new(30.0, 20.0), 0.0, Vec2::new(60.0, 20.0))]);
        let out = run_to_end(&mut w, [0.0; 4]);
        assert_eq!(
            out,
            Outcome::Deadlock {
                time_s: out.time_s(),
                reason: DeadlockReason::Stalled
            }
        );
        assert!((out.time_s() - 20.0).abs() < 0.11);
        assert!(w.timeout_s >= 60.0);
    }

    #[test]
    fn overlapping_starts_are_rejected() {
        let map = Arc::new(straight());
        let v = |id| {
            SimVessel::new(
                id,
                full(),
                VesselState::at_rest(Vec2::new(30.0, 20.0), 0.0),
                Vec2::new(60.0, 20.0),
            )
        };
        let r = Route::from_points(vec![Vec2::new(30.0, 20.0), Vec2::new(60.0, 20.0)]);
        let e = World::new(
            map,
            SimConfig::default(),
            vec![v(0), v(1)],
            vec![r.clone(), r],
        )
        .unwrap_err();
        assert!(e.to_string().contains("overlapping"), "{e}");
    }
}
