//! `gracht ros2 sim`: the simulator as a ROS 2 node.
//!
//! Every step it publishes each sailing vessel's `nav_msgs/Odometry` (map frame, twist in the
//! body frame), each autonomous vessel's goal (`geometry_msgs/PoseStamped`) and `/clock`; it
//! takes the `gracht_msgs/Thrusts` of the autonomous vessels that are ROS nodes, drives the
//! scenario's traffic (replayed tracks, skippers, stubborn vessels) itself, and may plan other
//! autonomous vessels in-process with their own [`Autopilot`]s.
//!
//! In lock step (the default) the simulator waits, at each step, for the thrusts stamped with
//! that step's time from every node (up to `wait_s` of wall time; then it applies the last
//! thrusts it had, and counts the step as missed): the nodes, on `use_sim_time`, see simulated
//! time advance only as fast as they plan, so an episode runs the same on a slow machine as on a
//! fast one. With `realtime` it steps with the wall clock and applies whatever thrusts came.

use crate::RosError;
use crate::config::{NeighbourConfig, NodeConfig, Topics, topic_for};
use crate::dds::{DdsConfig, advertise, latest, open_node, subscribe};
use crate::frames::FrameConfig;
use crate::msgs::{Clock, Header, Odometry, PoseStamped, Thrusts, Time};
use gracht_autopilot::simulation::{Simulation, status_word};
use gracht_autopilot::{Autopilot, AutopilotConfig, Command, Neighbour, Observation};
use gracht_world::log::{TrajectoryRecord, TrajectoryRecorder};
use gracht_world::{AgentId, Map, Scenario};
use ros2_client::{Publisher, Subscription};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// How the simulator node runs.
#[derive(Clone, Debug)]
pub struct SimOptions {
    pub dds: DdsConfig,
    /// A vessel's name; `{id}` is its id (`vessel{id}`: `vessel0`, `vessel1`, …).
    pub name_template: String,
    pub topics: Topics,
    pub frame_id: String,
    /// The autonomous vessels that are ROS nodes (`None`: all of them). The others are planned
    /// in-process with `internal`.
    pub external: Option<Vec<AgentId>>,
    /// The method and settings of the in-process autopilots.
    pub internal: Option<(String, AutopilotConfig)>,
    /// Wait for the nodes' thrusts at every step (lock step), or step with the wall clock.
    pub lockstep: bool,
    /// Lock step: how long to wait for a step's thrusts, s of wall time.
    pub wait_s: f64,
    /// How long to wait for every node's first thrusts (discovery, warm-up), s.
    pub connect_s: f64,
    /// The simulator's settings (step, timeout, goal tolerance).
    pub sim: gracht_world::SimConfig,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            dds: DdsConfig::default(),
            name_template: "vessel{id}".into(),
            topics: Topics::default(),
            frame_id: "map".into(),
            external: None,
            internal: None,
            lockstep: true,
            wait_s: 2.0,
            connect_s: 60.0,
            sim: gracht_world::SimConfig::default(),
        }
    }
}

impl SimOptions {
    pub fn name_of(&self, id: AgentId) -> String {
        self.name_template.replace("{id}", &id.to_string())
    }
}

/// How the episode went, as `outcome.json` records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimReport {
    /// `success`, `collision`, `deadlock` (or `stopped` when the run was cut short).
    pub outcome: String,
    pub text: String,
    pub time_s: f64,
    pub steps: u64,
    /// Per vessel: name, status (`sailing`, `arrived`, `collided`), whether it was a ROS node,
    /// and the steps at which its thrusts did not come in time.
    pub vessels: Vec<SimVesselReport>,
    pub wall_time_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimVesselReport {
    pub id: AgentId,
    pub name: String,
    pub status: String,
    pub node: bool,
    pub missed_steps: u64,
    pub closest_approach_m: f64,
}

/// A node config for each external vessel of the scenario: its neighbours are every other
/// vessel, on simulated time, on `map` (as the node must load it). A vessel that finishes stops
/// being published, so its neighbours forget it as soon as it is stale.
pub fn node_configs(
    scenario: &Scenario,
    map: &str,
    method: &str,
    options: &SimOptions,
) -> Vec<NodeConfig> {
    let ext = external_ids(scenario, options);
    ext.iter()
        .map(|&id| NodeConfig {
            name: options.name_of(id),
            map: map.to_string(),
            method: method.to_string(),
            use_sim_time: true,
            forget_after_s: NodeConfig::default().stale_after_s,
            frame_id: options.frame_id.clone(),
            neighbours: scenario
                .vessels
                .iter()
                .filter(|v| v.id != id)
                .map(|v| NeighbourConfig {
                    name: options.name_of(v.id),
                    communicates: v.behaviour.kind().is_autonomous(),
                    length_m: v.hull_m.map(|h| h[0]),
                    beam_m: v.hull_m.map(|h| h[1]),
                })
                .collect(),
            topics: options.topics.clone(),
            dds: options.dds.clone(),
            ..NodeConfig::default()
        })
        .collect()
}

fn external_ids(scenario: &Scenario, options: &SimOptions) -> Vec<AgentId> {
    scenario
        .vessels
        .iter()
        .filter(|v| v.behaviour.kind().is_autonomous())
        .map(|v| v.id)
        .filter(|id| options.external.as_ref().is_none_or(|e| e.contains(id)))
        .collect()
}

struct SimVessel {
    name: String,
    odometry: Publisher<Odometry>,
    goal: Publisher<PoseStamped>,
    /// A ROS node steers it: its thrusts topic and subscription.
    thrusts: Option<(String, Subscription<Thrusts>)>,
    /// Planned in-process.
    pilot: Option<Autopilot>,
    /// The last thrust it sent, and its stamp.
    last: ([f64; 4], f64),
    missed: u64,
}

/// The simulator node, set up for one episode.
pub struct SimNode {
    sim: Simulation,
    vessels: Vec<SimVessel>,
    clock: Publisher<Clock>,
    options: SimOptions,
    frame: FrameConfig,
    recorder: TrajectoryRecorder,
    _node: ros2_client::Node,
    command: Command,
}

impl std::fmt::Debug for SimNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimNode")
            .field("time_s", &self.sim.world().time_s)
            .finish_non_exhaustive()
    }
}

impl SimNode {
    pub fn new(map: Map, scenario: &Scenario, options: SimOptions) -> Result<Self, RosError> {
        if !(options.wait_s.is_finite() && options.wait_s > 0.0) {
            return Err(RosError::Config(format!(
                "wait_s = {}: expected a positive number of seconds",
                options.wait_s
            )));
        }
        let ext = external_ids(scenario, &options);
        if let Some(e) = &options.external
            && let Some(bad) = e.iter().find(|id| !ext.contains(id))
        {
            return Err(RosError::Config(format!(
                "external vessel {bad}: not an autonomous vessel of the scenario"
            )));
        }
        let mut node = open_node(&options.dds, "gracht_sim")?;
        let t = &options.topics;
        let mut vessels = Vec::new();
        for (v, route) in scenario.vessels.iter().zip(&scenario.routes) {
            let name = options.name_of(v.id);
            let autonomous = v.behaviour.kind().is_autonomous();
            let thrusts = if ext.contains(&v.id) {
                let topic = topic_for(&t.thrusts, &name, &name);
                Some((topic.clone(), subscribe::<Thrusts>(&mut node, &topic)?))
            } else {
                None
            };
            let pilot = match (&options.internal, autonomous && thrusts.is_none()) {
                (Some((method, config)), true) => {
                    let mut config = config.clone();
                    config.own_id = v.id;
                    let mut p = Autopilot::new(map.clone(), None, method, config)?;
                    // The scenario's route, as the in-process episode follows it.
                    p.set_route(route.points.clone())?;
                    Some(p)
                }
                (None, true) => {
                    return Err(RosError::Config(format!(
                        "vessel {} is autonomous and not a ROS node: give a method to plan it in-process",
                        v.id
                    )));
                }
                _ => None,
            };
            vessels.push(SimVessel {
                odometry: advertise(&mut node, &topic_for(&t.odometry, &name, &name))?,
                goal: advertise(&mut node, &topic_for(&t.goal, &name, &name))?,
                name,
                thrusts,
                pilot,
                last: ([0.0; 4], f64::NEG_INFINITY),
                missed: 0,
            });
        }
        let clock = advertise::<Clock>(&mut node, &t.clock)?;
        let sim = Simulation::with_config(map, scenario, options.sim.clone())?;
        let mut recorder = TrajectoryRecorder::new(0, 0.0, 0);
        recorder.record(sim.world());
        Ok(Self {
            sim,
            vessels,
            clock,
            options,
            frame: FrameConfig::default(),
            recorder,
            _node: node,
            command: Command::empty(),
        })
    }

    /// The simulator (its world, rules and closest approaches).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Every vessel's rows so far (the `trajectory.csv` of the run).
    pub fn records(&self) -> &[TrajectoryRecord] {
        &self.recorder.records
    }

    fn publish_state(&self) {
        let w = self.sim.world();
        let now = w.time_s;
        let frame = &self.options.frame_id;
        for (v, sv) in w.vessels.iter().zip(&self.vessels) {
            if !v.is_active() {
                continue;
            }
            let body = format!("{}/base_link", sv.name);
            let _ = sv
                .odometry
                .publish(self.frame.odometry_of(&v.state, now, frame, &body));
            if v.kind.is_autonomous() {
                let _ = sv.goal.publish(PoseStamped {
                    header: Header::new(now, frame),
                    pose: self.frame.pose_of(v.goal, 0.0),
                });
            }
        }
        let _ = self.clock.publish(Clock {
            clock: Time::from_secs(now),
        });
    }

    /// Reads the nodes' thrusts; returns whether every sailing node has sent its thrusts for
    /// the time `now`.
    fn read_thrusts(&mut self, now: f64) -> Result<bool, RosError> {
        let w = self.sim.world();
        let mut all = true;
        for (v, sv) in w.vessels.iter().zip(self.vessels.iter_mut()) {
            let Some((topic, sub)) = &sv.thrusts else {
                continue;
            };
            if let Some(m) = latest(sub, topic)?
                && m.force.iter().all(|f| f.is_finite())
                && m.header.stamp.as_secs() >= sv.last.1
            {
                sv.last = (m.force, m.header.stamp.as_secs());
            }
            if v.is_active() && sv.last.1 < now - 1e-6 {
                all = false;
            }
        }
        Ok(all)
    }

    /// Waits for this step's thrusts from every node (lock step), republishing the state
    /// every 100 ms meanwhile (a best-effort sample may be lost); `Ok(false)` if some did not
    /// come within `limit_s`.
    fn wait_for_thrusts(&mut self, limit_s: f64) -> Result<bool, RosError> {
        let now = self.sim.world().time_s;
        let start = Instant::now();
        let mut last_publish = Instant::now();
        loop {
            if self.read_thrusts(now)? {
                return Ok(true);
            }
            if start.elapsed().as_secs_f64() >= limit_s {
                return Ok(false);
            }
            if last_publish.elapsed() >= Duration::from_millis(100) {
                self.publish_state();
                last_publish = Instant::now();
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The in-process autopilots' thrusts for now.
    fn plan_internal(&mut self) -> Result<(), RosError> {
        let w = self.sim.world();
        let now = w.time_s;
        for i in 0..self.vessels.len() {
            let v = &w.vessels[i];
            let Some(pilot) = self.vessels[i].pilot.as_mut() else {
                continue;
            };
            if !v.is_active() {
                continue;
            }
            let neighbours = w
                .vessels
                .iter()
                .filter(|o| o.id != v.id && o.is_active())
                .map(|o| Neighbour {
                    id: o.id,
                    state: o.state,
                    length_m: Some(o.params.length_m),
                    beam_m: Some(o.params.beam_m),
                    autonomous: o.kind.is_autonomous(),
                    local_goal: None,
                })
                .collect();
            let obs = Observation {
                time_s: now,
                own: v.state,
                neighbours,
            };
            pilot.step_into(&obs, &mut self.command)?;
            self.vessels[i].last = (self.command.thrust, now);
        }
        Ok(())
    }

    /// Runs the episode to its end (or until `stop(time_s)`), returning how it went.
    pub fn run(&mut self, mut stop: impl FnMut(f64) -> bool) -> Result<SimReport, RosError> {
        let wall = Instant::now();
        let dt = self.sim.world().config.dt_s;
        let mut first = true;
        let mut stopped = false;
        loop {
            let now = self.sim.world().time_s;
            if stop(now) {
                stopped = true;
                break;
            }
            self.publish_state();
            if self.options.lockstep {
                let limit = if first {
                    self.options.connect_s
                } else {
                    self.options.wait_s
                };
                if !self.wait_for_thrusts(limit)? {
                    if first {
                        let missing: Vec<&str> = self
                            .vessels
                            .iter()
                            .filter(|v| v.thrusts.is_some() && v.last.1 < now - 1e-6)
                            .map(|v| v.name.as_str())
                            .collect();
                        return Err(RosError::Dds(format!(
                            "no thrusts from {} within {} s (are their nodes running, on the same DDS domain?)",
                            missing.join(", "),
                            self.options.connect_s
                        )));
                    }
                    for sv in &mut self.vessels {
                        if sv.thrusts.is_some() && sv.last.1 < now - 1e-6 {
                            sv.missed += 1;
                        }
                    }
                }
            } else {
                let due = wall + Duration::from_secs_f64(now + dt);
                std::thread::sleep(due.saturating_duration_since(Instant::now()));
                self.read_thrusts(now)?;
            }
            first = false;
            self.plan_internal()?;
            let inputs: Vec<[f64; 4]> = self.vessels.iter().map(|v| v.last.0).collect();
            let over = self.sim.step(&inputs)?;
            self.recorder.record(self.sim.world());
            if over {
                // The last state, for whoever listens.
                self.publish_state();
                break;
            }
        }
        Ok(self.report(stopped, wall.elapsed().as_secs_f64()))
    }

    fn report(&self, stopped: bool, wall_time_s: f64) -> SimReport {
        let w = self.sim.world();
        let (outcome, text) = match w.outcome() {
            Some(o) if !stopped => (o.label().to_string(), o.to_string()),
            _ => (
                "stopped".to_string(),
                format!("stopped at {:.1} s", w.time_s),
            ),
        };
        SimReport {
            outcome,
            text,
            time_s: w.time_s,
            steps: w.step_index,
            vessels: w
                .vessels
                .iter()
                .zip(&self.vessels)
                .zip(self.sim.closest_approach())
                .map(|((v, sv), c)| SimVesselReport {
                    id: v.id,
                    name: sv.name.clone(),
                    status: status_word(&v.status).to_string(),
                    node: sv.thrusts.is_some(),
                    missed_steps: sv.missed,
                    closest_approach_m: *c,
                })
                .collect(),
            wall_time_s,
        }
    }
}
