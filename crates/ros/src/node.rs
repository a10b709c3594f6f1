//! `gracht ros2 node`: one autonomous vessel's planner as a ROS 2 node.
//!
//! At a fixed rate (10 Hz by default) the node reads the latest odometry of the ego and of each
//! configured neighbour, plans with an [`Autopilot`] on a thread of its own, and publishes the
//! thrusts, the planned paths, markers, the ego's local goal and a diagnostics status. Time is
//! the wall clock, or a simulator's `/clock` with `use_sim_time`.
//!
//! - **A deadline**: a plan not back within `deadline_ms` of its tick is not waited for; the node
//!   sends the previous plan's continuation (its thrust for this instant; zero past its
//!   horizon), reports the tick as late, and takes the late plan up when it arrives.
//! - **Stale odometry**: the ego's, or a tracked neighbour's, older than `stale_after_s` stops
//!   the boat (zero thrust, an error status naming the vessel) until it is fresh again: the
//!   planner never guesses where a boat is. A neighbour unheard of for `forget_after_s` has
//!   gone and is no longer tracked.
//! - **No goal, no odometry, a planner failure**: zero thrust and a status saying why.

use crate::RosError;
use crate::config::{NodeConfig, topic_for};
use crate::dds::{advertise, latest, open_node, subscribe};
use crate::frames::FrameConfig;
use crate::msgs::{
    Clock, ColorRGBA, DiagnosticArray, DiagnosticStatus, Duration, Header, KeyValue, Marker,
    MarkerArray, Odometry, Path, Point, PointStamped, PoseStamped, Thrusts, Vector3,
};
use gracht_autopilot::{Autopilot, Command, Neighbour, Observation};
use gracht_world::{AgentId, Thrust, Vec2, VesselState};
use ros2_client::{Node, Publisher, Subscription};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration as StdDuration, Instant, SystemTime};

/// What the node did, for the command line's summary and for tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeReport {
    /// Control ticks.
    pub ticks: u64,
    /// Ticks that sent a fresh plan's thrust.
    pub planned: u64,
    /// Ticks whose plan missed the deadline (the previous plan's continuation was sent).
    pub late: u64,
    /// Ticks stopped for stale odometry.
    pub stale: u64,
    /// Ticks stopped for another reason (no odometry, no goal, a planner failure).
    pub stopped: u64,
    /// Each fresh plan's step time, ms (the planner's own measure).
    pub step_ms: Vec<f64>,
    /// Whether the ego reported arrival at its goal.
    pub arrived: bool,
}

/// A vessel's latest odometry.
#[derive(Clone, Copy, Debug)]
struct Fix {
    state: VesselState,
    /// Its stamp (simulated time) or when it came (wall time), s on the node's clock.
    at_s: f64,
}

/// The planner's thread: observation in, command out.
struct Job {
    time_s: f64,
    obs: Observation,
    new_goal: Option<Vec2>,
    command: Command,
}

struct Reply {
    time_s: f64,
    result: Result<(), String>,
    command: Command,
}

fn planner_thread(mut pilot: Autopilot, jobs: Receiver<Job>, replies: Sender<Reply>) {
    while let Ok(mut job) = jobs.recv() {
        let mut result = Ok(());
        if let Some(goal) = job.new_goal
            && let Err(e) = pilot.set_goal(job.obs.own.position(), goal)
        {
            result = Err(format!("goal ({:.1}, {:.1}): {e}", goal.x, goal.y));
        }
        if result.is_ok() {
            result = pilot
                .step_into(&job.obs, &mut job.command)
                .map_err(|e| e.to_string());
        }
        let reply = Reply {
            time_s: job.time_s,
            result,
            command: job.command,
        };
        if replies.send(reply).is_err() {
            return;
        }
    }
}

/// The node's clock: the wall clock (UNIX time) or `/clock`.
enum NodeClock {
    Wall,
    Sim {
        sub: Box<Subscription<Clock>>,
        topic: String,
        now: Option<f64>,
    },
}

impl NodeClock {
    fn now(&mut self) -> Result<Option<f64>, RosError> {
        match self {
            NodeClock::Wall => Ok(Some(unix_now())),
            NodeClock::Sim { sub, topic, now } => {
                if let Some(c) = latest(sub, topic)? {
                    *now = Some(c.clock.as_secs());
                }
                Ok(*now)
            }
        }
    }
}

/// Seconds since the UNIX epoch.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// A configured neighbour, its subscriptions and what was last heard of it.
struct Tracked {
    name: String,
    id: AgentId,
    odometry_topic: String,
    odometry: Subscription<Odometry>,
    local_goal: Option<(String, Subscription<PointStamped>)>,
    plan: Publisher<Path>,
    fix: Option<Fix>,
    goal: Option<Vec2>,
    length_m: Option<f64>,
    beam_m: Option<f64>,
    communicates: bool,
}

struct Outputs {
    thrusts: Publisher<Thrusts>,
    local_goal: Publisher<PointStamped>,
    plan: Publisher<Path>,
    markers: Publisher<MarkerArray>,
    status: Publisher<DiagnosticArray>,
}

/// The planner's state as the control loop sees it.
struct Plans {
    jobs: Sender<Job>,
    replies: Receiver<Reply>,
    /// The last fresh plan and its tick's time.
    previous: Option<(f64, Command)>,
    /// A buffer for the next job.
    spare: Option<Command>,
    /// A plan is out and not back yet.
    pending: bool,
    /// `previous` is a plan not yet published (its paths, markers and local goal).
    unpublished: bool,
}

/// What one tick decided.
struct Decision {
    thrust: Thrust,
    level: u8,
    message: String,
    late: bool,
}

/// The node, set up: subscriptions and publishers made, the planner's thread started.
pub struct RosNode {
    config: NodeConfig,
    frame: FrameConfig,
    dt_s: f64,
    hull: (f64, f64),
    _node: Node,
    clock: NodeClock,
    own_topic: String,
    own: Subscription<Odometry>,
    own_fix: Option<Fix>,
    goal_topic: String,
    goal_sub: Subscription<PoseStamped>,
    goal: Option<Vec2>,
    goal_sent: Option<Vec2>,
    neighbours: Vec<Tracked>,
    out: Outputs,
    plans: Plans,
    report: NodeReport,
    last_warning: Option<String>,
}

impl std::fmt::Debug for RosNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosNode")
            .field("name", &self.config.name)
            .field("report", &self.report)
            .finish_non_exhaustive()
    }
}

impl RosNode {
    /// The node of `config` planning with `pilot` (made for the same map, boat and method).
    pub fn new(config: NodeConfig, pilot: Autopilot) -> Result<Self, RosError> {
        config.validate().map_err(RosError::Config)?;
        let name = config.name.clone();
        let t = config.topics.clone();
        let mut node = open_node(&config.dds, &format!("gracht_{name}"))?;
        let own_topic = topic_for(&t.odometry, &name, &name);
        let own = subscribe::<Odometry>(&mut node, &own_topic)?;
        let goal_topic = topic_for(&t.goal, &name, &name);
        let goal_sub = subscribe::<PoseStamped>(&mut node, &goal_topic)?;
        let clock = if config.use_sim_time {
            NodeClock::Sim {
                sub: Box::new(subscribe::<Clock>(&mut node, &t.clock)?),
                topic: t.clock.clone(),
                now: None,
            }
        } else {
            NodeClock::Wall
        };
        let mut neighbours = Vec::new();
        for (i, n) in config.neighbours.iter().enumerate() {
            let odometry_topic = topic_for(&t.odometry, &n.name, &n.name);
            let local_goal = if n.communicates {
                let topic = topic_for(&t.local_goal, &n.name, &n.name);
                Some((topic.clone(), subscribe::<PointStamped>(&mut node, &topic)?))
            } else {
                None
            };
            neighbours.push(Tracked {
                name: n.name.clone(),
                id: i as AgentId + 1,
                odometry: subscribe::<Odometry>(&mut node, &odometry_topic)?,
                odometry_topic,
                local_goal,
                plan: advertise::<Path>(&mut node, &topic_for(&t.plan, &name, &n.name))?,
                fix: None,
                goal: None,
                length_m: n.length_m,
                beam_m: n.beam_m,
                communicates: n.communicates,
            });
        }
        let out = Outputs {
            thrusts: advertise(&mut node, &topic_for(&t.thrusts, &name, &name))?,
            local_goal: advertise(&mut node, &topic_for(&t.local_goal, &name, &name))?,
            plan: advertise(&mut node, &topic_for(&t.plan, &name, &name))?,
            markers: advertise(&mut node, &topic_for(&t.markers, &name, &name))?,
            status: advertise(&mut node, &topic_for(&t.status, &name, &name))?,
        };
        let hull = (pilot.vessel().length_m, pilot.vessel().beam_m);
        let (jobs, job_rx) = mpsc::channel();
        let (reply_tx, replies) = mpsc::channel();
        std::thread::Builder::new()
            .name(format!("gracht-planner-{name}"))
            .spawn(move || planner_thread(pilot, job_rx, reply_tx))
            .map_err(|e| RosError::Dds(format!("planner thread: {e}")))?;
        let goal = config
            .goal
            .map(|g| config.frame.to_map(Vec2::new(g[0], g[1])));
        Ok(Self {
            frame: config.frame.clone(),
            dt_s: config.planner.dt_s,
            hull,
            _node: node,
            clock,
            own_topic,
            own,
            own_fix: None,
            goal_topic,
            goal_sub,
            goal,
            goal_sent: None,
            neighbours,
            out,
            plans: Plans {
                jobs,
                replies,
                previous: None,
                spare: Some(Command::empty()),
                pending: false,
                unpublished: false,
            },
            report: NodeReport::default(),
            last_warning: None,
            config,
        })
    }

    /// What the node has done so far.
    pub fn report(&self) -> &NodeReport {
        &self.report
    }

    /// Runs the control loop until `stop(time_s)` says so, e.g. after a number of seconds, or
    /// on Ctrl-C. It is asked at every tick and while waiting for one (with the node's time,
    /// `None` before a simulated clock has been heard).
    pub fn run(&mut self, mut stop: impl FnMut(Option<f64>) -> bool) -> Result<(), RosError> {
        let period = self.config.period_s();
        let mut next: Option<f64> = None;
        loop {
            let Some(now) = self.wait_for_tick(next, &mut stop)? else {
                return Ok(());
            };
            self.read_inputs(now)?;
            let tick_start = Instant::now();
            let d = self.decide(now, tick_start);
            self.publish(now, &d);
            self.report.ticks += 1;
            // The next tick one period on (skipping ticks a slow step overran).
            let mut n = next.unwrap_or(now) + period;
            if n <= now {
                n = now + period;
            }
            next = Some(n);
        }
    }

    /// Sleeps (wall) or polls `/clock` (sim) until `next`; returns the node's time, or `None`
    /// when `stop` says so.
    fn wait_for_tick(
        &mut self,
        next: Option<f64>,
        stop: &mut impl FnMut(Option<f64>) -> bool,
    ) -> Result<Option<f64>, RosError> {
        loop {
            let now = self.clock.now()?;
            if stop(now) {
                return Ok(None);
            }
            if let Some(now) = now {
                match next {
                    None => return Ok(Some(now)),
                    Some(t) if now >= t - 1e-6 => return Ok(Some(now)),
                    Some(t) => {
                        if matches!(self.clock, NodeClock::Wall) {
                            std::thread::sleep(StdDuration::from_secs_f64((t - now).min(0.1)));
                            continue;
                        }
                    }
                }
            }
            std::thread::sleep(StdDuration::from_millis(1));
        }
    }

    fn fix_of(&self, o: &Odometry, now: f64) -> Result<Fix, String> {
        let state = self.frame.state_of(o)?;
        let at_s = if self.config.use_sim_time {
            o.header.stamp.as_secs()
        } else {
            now
        };
        Ok(Fix { state, at_s })
    }

    /// Takes the latest of every subscription. A message that does not decode or holds a
    /// number that is not finite is reported and ignored.
    fn read_inputs(&mut self, now: f64) -> Result<(), RosError> {
        let mut warnings = Vec::new();
        // With simulated time the odometry of this instant may trail its clock by a moment.
        let wait_until = Instant::now() + StdDuration::from_secs_f64(0.25 * self.config.period_s());
        loop {
            match latest(&self.own, &self.own_topic) {
                Ok(Some(o)) => match self.fix_of(&o, now) {
                    Ok(f) => self.own_fix = Some(f),
                    Err(e) => warnings.push(format!("{}: {e}", self.own_topic)),
                },
                Ok(None) => {}
                Err(e) => warnings.push(e.to_string()),
            }
            let fresh = self.own_fix.is_some_and(|f| f.at_s >= now - 1e-6);
            if !self.config.use_sim_time || fresh || Instant::now() >= wait_until {
                break;
            }
            std::thread::sleep(StdDuration::from_millis(1));
        }
        match latest(&self.goal_sub, &self.goal_topic) {
            Ok(Some(g)) => {
                let p = g.pose.position;
                if p.x.is_finite() && p.y.is_finite() {
                    self.goal = Some(self.frame.to_map(Vec2::new(p.x, p.y)));
                } else {
                    warnings.push(format!("{}: a goal that is not finite", self.goal_topic));
                }
            }
            Ok(None) => {}
            Err(e) => warnings.push(e.to_string()),
        }
        for i in 0..self.neighbours.len() {
            let n = &self.neighbours[i];
            match latest(&n.odometry, &n.odometry_topic) {
                Ok(Some(o)) => match self.fix_of(&o, now) {
                    Ok(f) => self.neighbours[i].fix = Some(f),
                    Err(e) => warnings.push(format!("{}: {e}", n.odometry_topic)),
                },
                Ok(None) => {}
                Err(e) => warnings.push(e.to_string()),
            }
            let n = &mut self.neighbours[i];
            if let Some((topic, sub)) = &n.local_goal {
                match latest(sub, topic) {
                    Ok(Some(g)) if g.point.x.is_finite() && g.point.y.is_finite() => {
                        n.goal = Some(self.frame.to_map(Vec2::new(g.point.x, g.point.y)));
                    }
                    Ok(Some(_)) => warnings.push(format!("{topic}: a point that is not finite")),
                    Ok(None) => {}
                    Err(e) => warnings.push(e.to_string()),
                }
            }
        }
        self.last_warning = (!warnings.is_empty()).then(|| warnings.join("; "));
        Ok(())
    }

    /// The thrust to send now, and why.
    fn decide(&mut self, now: f64, tick_start: Instant) -> Decision {
        let stop = |level, message: String| Decision {
            thrust: [0.0; 4],
            level,
            message,
            late: false,
        };
        let stale_after = self.config.stale_after_s;
        let Some(own) = self.own_fix else {
            self.report.stopped += 1;
            return stop(
                DiagnosticStatus::WARN,
                format!("stopped: no odometry yet on {}", self.own_topic),
            );
        };
        let mut stale = Vec::new();
        if now - own.at_s > stale_after {
            stale.push(format!(
                "{} ({:.2} s old)",
                self.config.name,
                now - own.at_s
            ));
        }
        let forget = self.config.forget_after_s;
        for n in &mut self.neighbours {
            if let Some(f) = n.fix {
                let age = now - f.at_s;
                if age > forget {
                    n.fix = None;
                } else if age > stale_after {
                    stale.push(format!("{} ({age:.2} s old)", n.name));
                }
            }
        }
        if !stale.is_empty() {
            self.report.stale += 1;
            return stop(
                DiagnosticStatus::ERROR,
                format!("stopped: stale odometry of {}", stale.join(", ")),
            );
        }
        let Some(goal) = self.goal else {
            self.report.stopped += 1;
            return stop(
                DiagnosticStatus::WARN,
                format!("stopped: waiting for a goal on {}", self.goal_topic),
            );
        };
        self.plan(now, own.state, goal, tick_start)
    }

    fn observation(&self, now: f64, own: VesselState) -> Observation {
        let neighbours = self
            .neighbours
            .iter()
            .filter_map(|n| {
                n.fix.map(|f| Neighbour {
                    id: n.id,
                    state: f.state,
                    length_m: n.length_m,
                    beam_m: n.beam_m,
                    autonomous: n.communicates,
                    local_goal: n.goal,
                })
            })
            .collect();
        Observation {
            time_s: now,
            own,
            neighbours,
        }
    }

    /// A fresh plan by the deadline, or the previous plan's continuation.
    fn plan(&mut self, now: f64, own: VesselState, goal: Vec2, tick_start: Instant) -> Decision {
        let deadline = tick_start + StdDuration::from_secs_f64(self.config.deadline_s());
        if self.plans.pending {
            // The late plan, if it has come in the meantime, becomes the previous plan.
            match self.plans.replies.try_recv() {
                Ok(r) => self.take_reply(r),
                Err(_) => return self.continuation(now, "the previous plan is still running"),
            }
        }
        let new_goal = (self.goal_sent != Some(goal)).then_some(goal);
        let command = self.plans.spare.take().unwrap_or_else(Command::empty);
        let job = Job {
            time_s: now,
            obs: self.observation(now, own),
            new_goal,
            command,
        };
        if self.plans.jobs.send(job).is_err() {
            self.report.stopped += 1;
            return Decision {
                thrust: [0.0; 4],
                level: DiagnosticStatus::ERROR,
                message: "stopped: the planner's thread has ended".into(),
                late: false,
            };
        }
        self.goal_sent = Some(goal);
        let wait = deadline.saturating_duration_since(Instant::now());
        match self.plans.replies.recv_timeout(wait) {
            Ok(r) => {
                let ok = r.result.clone();
                self.take_reply(r);
                match ok {
                    Ok(()) => self.fresh_decision(),
                    Err(e) => {
                        self.report.stopped += 1;
                        Decision {
                            thrust: [0.0; 4],
                            level: DiagnosticStatus::ERROR,
                            message: format!("stopped: {e}"),
                            late: false,
                        }
                    }
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                self.plans.pending = true;
                self.continuation(now, "the plan missed its deadline")
            }
            Err(RecvTimeoutError::Disconnected) => {
                self.report.stopped += 1;
                Decision {
                    thrust: [0.0; 4],
                    level: DiagnosticStatus::ERROR,
                    message: "stopped: the planner's thread has ended".into(),
                    late: false,
                }
            }
        }
    }

    fn take_reply(&mut self, r: Reply) {
        self.plans.pending = false;
        if r.result.is_ok() {
            if let Some((_, old)) = self.plans.previous.replace((r.time_s, r.command)) {
                self.plans.spare = Some(old);
            }
            self.plans.unpublished = true;
        } else {
            // A failed step leaves its command as it was: keep it as the spare buffer, and
            // ask for the route again with the next plan.
            self.plans.spare = Some(r.command);
            self.goal_sent = None;
        }
    }

    fn fresh_decision(&mut self) -> Decision {
        let Some((_, c)) = &self.plans.previous else {
            return Decision {
                thrust: [0.0; 4],
                level: DiagnosticStatus::ERROR,
                message: "stopped: no plan".into(),
                late: false,
            };
        };
        self.report.planned += 1;
        self.report.step_ms.push(c.step_ms);
        self.report.arrived |= c.arrived;
        let (level, message) = match &c.failure {
            Some(f) => (
                DiagnosticStatus::ERROR,
                format!("planner failure, stopped: {f}"),
            ),
            None if c.arrived => (DiagnosticStatus::OK, "arrived".to_string()),
            None => (DiagnosticStatus::OK, "planning".to_string()),
        };
        Decision {
            thrust: c.thrust,
            level,
            message,
            late: false,
        }
    }

    /// The previous plan's thrust for `now` (zero past its horizon, or without a plan).
    fn continuation(&mut self, now: f64, why: &str) -> Decision {
        self.report.late += 1;
        let thrust = match &self.plans.previous {
            Some((t, c)) => {
                let k = ((now - t) / self.dt_s).round().max(0.0) as usize;
                c.planned_thrust.get(k).copied().unwrap_or([0.0; 4])
            }
            None => [0.0; 4],
        };
        Decision {
            thrust,
            level: DiagnosticStatus::WARN,
            message: format!("late: {why}; sending the previous plan's continuation"),
            late: true,
        }
    }

    fn publish(&mut self, now: f64, d: &Decision) {
        let name = &self.config.name;
        let frame = &self.config.frame_id;
        let body = format!("{name}/base_link");
        // A publisher whose readers are slow may refuse a message; the next tick sends again.
        let _ = self.out.thrusts.publish(Thrusts {
            header: Header::new(now, &body),
            force: d.thrust,
        });
        // A new plan (in time, or late and taken up now): its paths, markers and local goal,
        // stamped with the tick it was planned for.
        if self.plans.unpublished
            && let Some((t, c)) = &self.plans.previous
        {
            self.plans.unpublished = false;
            let now = *t;
            let lg = self.frame.from_map(c.local_goal);
            let _ = self.out.local_goal.publish(PointStamped {
                header: Header::new(now, frame),
                point: Point {
                    x: lg.x,
                    y: lg.y,
                    z: 0.0,
                },
            });
            let _ = self.out.plan.publish(Path {
                header: Header::new(now, frame),
                poses: self.frame.poses_of(&c.planned, now, self.dt_s, frame),
            });
            for n in &self.neighbours {
                let planned = c.neighbours.iter().find(|p| p.id == n.id);
                let poses = planned
                    .map(|p| self.frame.poses_of(&p.planned, now, self.dt_s, frame))
                    .unwrap_or_default();
                let _ = n.plan.publish(Path {
                    header: Header::new(now, frame),
                    poses,
                });
            }
            let _ = self.out.markers.publish(self.markers(now, c));
        }
        let _ = self.out.status.publish(self.status(now, d));
    }

    fn status(&self, now: f64, d: &Decision) -> DiagnosticArray {
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        let mut values = vec![
            kv("time_s", format!("{now:.3}")),
            kv("late", d.late.to_string()),
            kv("late_ticks", self.report.late.to_string()),
            kv(
                "deadline_ms",
                format!("{:.1}", 1000.0 * self.config.deadline_s()),
            ),
            kv("thrust_n", format!("{:?}", d.thrust)),
        ];
        if let Some((_, c)) = &self.plans.previous {
            values.push(kv("step_ms", format!("{:.2}", c.step_ms)));
            values.push(kv("arrived", c.arrived.to_string()));
            values.push(kv("failure", c.failure.clone().unwrap_or_default()));
            values.push(kv(
                "defence",
                c.defence
                    .map(|r| {
                        format!(
                            "vessel {} within {:.2} m in {:.1} s{}",
                            r.threat.other,
                            r.threat.gap_m,
                            r.threat.in_s,
                            if r.acted { ", acted" } else { "" }
                        )
                    })
                    .unwrap_or_default(),
            ));
            for p in &c.neighbours {
                let Some(n) = self.neighbours.iter().find(|n| n.id == p.id) else {
                    continue;
                };
                if let Some((prob, joint)) = p.cooperation {
                    let how = if joint { "joint" } else { "fixed" };
                    values.push(kv(
                        &format!("cooperation/{}", n.name),
                        format!("{prob:.3} {how}"),
                    ));
                }
            }
        }
        if let Some(w) = &self.last_warning {
            values.push(kv("input_warning", w.clone()));
        }
        DiagnosticArray {
            header: Header::new(now, &self.config.frame_id),
            status: vec![DiagnosticStatus {
                level: d.level,
                name: format!("gracht/{}", self.config.name),
                message: d.message.clone(),
                hardware_id: self.config.name.clone(),
                values,
            }],
        }
    }

    fn markers(&self, now: f64, c: &Command) -> MarkerArray {
        let frame = &self.config.frame_id;
        let lifetime = Duration::from_secs(3.0 * self.config.period_s());
        let marker = |id: i32, kind: i32, color: ColorRGBA| Marker {
            header: Header::new(now, frame),
            ns: self.config.name.clone(),
            id,
            kind,
            action: Marker::ADD,
            color,
            lifetime,
            ..Default::default()
        };
        let own_colour = ColorRGBA {
            r: 0.1,
            g: 0.4,
            b: 0.9,
            a: 1.0,
        };
        let other_colour = ColorRGBA {
            r: 0.9,
            g: 0.5,
            b: 0.1,
            a: 1.0,
        };
        let (length, beam) = self.hull;
        let hull = |id: i32, q: &VesselState, l: f64, b: f64, colour: ColorRGBA| {
            let mut m = marker(id, Marker::CUBE, colour);
            m.pose = self.frame.pose_of(q.position(), q.heading);
            m.scale = Vector3 { x: l, y: b, z: 0.5 };
            m
        };
        let line = |id: i32, states: &[VesselState], colour: ColorRGBA| {
            let mut m = marker(id, Marker::LINE_STRIP, colour);
            m.scale.x = 0.15;
            m.points = states
                .iter()
                .map(|q| {
                    let p = self.frame.from_map(q.position());
                    Point {
                        x: p.x,
                        y: p.y,
                        z: 0.0,
                    }
                })
                .collect();
            m
        };
        let dot = |id: i32, p: Vec2, colour: ColorRGBA| {
            let mut m = marker(id, Marker::SPHERE, colour);
            let q = self.frame.from_map(p);
            m.pose.position = Point {
                x: q.x,
                y: q.y,
                z: 0.0,
            };
            m.scale = Vector3 {
                x: 0.8,
                y: 0.8,
                z: 0.8,
            };
            m
        };
        let mut markers = Vec::new();
        if let Some(q) = c.planned.first() {
            markers.push(hull(0, q, length, beam, own_colour));
        }
        markers.push(line(1, &c.planned, own_colour));
        markers.push(dot(2, c.local_goal, own_colour));
        for n in &self.neighbours {
            let base = 10 * n.id as i32;
            if let Some(f) = n.fix {
                let l = n.length_m.unwrap_or(length);
                let b = n.beam_m.unwrap_or(beam);
                markers.push(hull(base, &f.state, l, b, other_colour));
            }
            if let Some(p) = c.neighbours.iter().find(|p| p.id == n.id) {
                if !p.planned.is_empty() {
                    markers.push(line(base + 1, &p.planned, other_colour));
                }
                markers.push(dot(base + 2, p.estimated_goal, other_colour));
            }
        }
        MarkerArray { markers }
    }
}
