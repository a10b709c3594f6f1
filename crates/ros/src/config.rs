//! `gracht ros2 node --config FILE`: the node's configuration (TOML). Every key but `name` and
//! `map` has a default; an unknown key is an error that names it.

use crate::RosError;
use crate::dds::DdsConfig;
use crate::frames::FrameConfig;
use gracht_mppi::{CostConfig, PlannerConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A tracked vessel whose odometry the node subscribes to.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourConfig {
    /// Its name: its topics are the templates of `[topics]` with `{name}` = this.
    pub name: String,
    /// An autonomous vessel that sends its local goal (`topics.local_goal`); `ia-mppi-comm`
    /// trusts it to cooperate.
    #[serde(default)]
    pub communicates: bool,
    /// Its hull, m (absent: the ego's).
    #[serde(default)]
    pub length_m: Option<f64>,
    #[serde(default)]
    pub beam_m: Option<f64>,
}

/// Topic names; `{name}` is a vessel's name, `{vessel}` a planned vessel's (for `plan`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Topics {
    /// `nav_msgs/Odometry` of every vessel, the ego's included.
    pub odometry: String,
    /// `geometry_msgs/PoseStamped`: the ego's goal.
    pub goal: String,
    /// `geometry_msgs/PointStamped`: the local goal a vessel steers for (the ego publishes its
    /// own; communicating neighbours' are read).
    pub local_goal: String,
    /// `gracht_msgs/Thrusts`: the ego's four thruster forces.
    pub thrusts: String,
    /// `nav_msgs/Path`: the ego's plan (`{vessel}` = the ego's name) and each neighbour's in the
    /// joint plan.
    pub plan: String,
    /// `visualization_msgs/MarkerArray`: hulls, plans, local goals.
    pub markers: String,
    /// `diagnostic_msgs/DiagnosticArray`: planner time, lateness, failure, staleness,
    /// cooperation of each neighbour.
    pub status: String,
    /// `rosgraph_msgs/Clock` (with `use_sim_time`).
    pub clock: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            odometry: "{name}/odometry/filtered".into(),
            goal: "{name}/goal".into(),
            local_goal: "{name}/local_goal".into(),
            thrusts: "{name}/thrusts".into(),
            plan: "{name}/plan/{vessel}".into(),
            markers: "{name}/planned_trajectories".into(),
            status: "{name}/status".into(),
            clock: "/clock".into(),
        }
    }
}

/// A topic template filled in for vessel `name` (and planned vessel `vessel`).
pub fn topic_for(template: &str, name: &str, vessel: &str) -> String {
    template.replace("{name}", name).replace("{vessel}", vessel)
}

/// The node of one autonomous vessel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NodeConfig {
    /// The ego's name (its topics, its frame `{name}/base_link`).
    pub name: String,
    /// A shipped map's name, a map `.toml` or a ROS `map_server` `.yaml` (relative to the
    /// config file's folder).
    pub map: String,
    /// The planning method (`gracht run --method`; default the recommended `ia-mppi-lbm`).
    pub method: String,
    /// The ego's vessel preset (empty: the map's).
    pub vessel: String,
    /// The learned predictor's folder for `-lbm` methods (empty: the shipped model).
    pub model: String,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// A plan later than this after its tick is not used; the previous plan's continuation is
    /// sent instead, ms (default 90 % of the period).
    pub deadline_ms: Option<f64>,
    /// Take time from `topics.clock` (a simulator's) instead of the wall clock.
    pub use_sim_time: bool,
    /// Odometry older than this is stale: the ego stops (zero thrust) until it is fresh, s.
    pub stale_after_s: f64,
    /// A neighbour unheard of for this long is no longer tracked (it has gone), s.
    pub forget_after_s: f64,
    /// The goal in the odometry frame (absent: wait for one on `topics.goal`).
    pub goal: Option<[f64; 2]>,
    /// The map frame's id in the messages the node sends.
    pub frame_id: String,
    pub neighbours: Vec<NeighbourConfig>,
    pub topics: Topics,
    pub frame: FrameConfig,
    pub dds: DdsConfig,
    /// The planner's and the costs' settings (`configs/default.toml`'s sections).
    pub planner: PlannerConfig,
    pub cost: CostConfig,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            name: String::new(),
            map: String::new(),
            method: "ia-mppi-lbm".into(),
            vessel: String::new(),
            model: String::new(),
            rate_hz: 10.0,
            deadline_ms: None,
            use_sim_time: false,
            stale_after_s: 0.5,
            forget_after_s: 10.0,
            goal: None,
            frame_id: "map".into(),
            neighbours: Vec::new(),
            topics: Topics::default(),
            frame: FrameConfig::default(),
            dds: DdsConfig::default(),
            planner: PlannerConfig::default(),
            cost: CostConfig::default(),
        }
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.starts_with(|c: char| c.is_ascii_digit())
}

impl NodeConfig {
    /// Reads and checks a config file; the error names the file and the key.
    pub fn read(path: &Path) -> Result<Self, RosError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| RosError::Config(format!("{}: {e}", path.display())))?;
        let mut c: NodeConfig = toml::from_str(&text)
            .map_err(|e| RosError::Config(format!("{}: {e}", path.display())))?;
        c.resolve_paths(path.parent().unwrap_or(Path::new("")));
        c.validate()
            .map_err(|e| RosError::Config(format!("{}: {e}", path.display())))?;
        Ok(c)
    }

    /// Map and model paths relative to the config file's folder (shipped names stay names).
    fn resolve_paths(&mut self, base: &Path) {
        let is_file = |s: &str| s.ends_with(".toml") || s.ends_with(".yaml") || s.ends_with(".yml");
        if is_file(&self.map) && Path::new(&self.map).is_relative() {
            self.map = base.join(&self.map).display().to_string();
        }
        if !self.model.is_empty() && Path::new(&self.model).is_relative() {
            self.model = base.join(&self.model).display().to_string();
        }
    }

    /// The learned model's folder, if one is configured.
    pub fn model_folder(&self) -> Option<PathBuf> {
        (!self.model.is_empty()).then(|| PathBuf::from(&self.model))
    }

    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The deadline after a tick, s.
    pub fn deadline_s(&self) -> f64 {
        self.deadline_ms
            .map(|ms| ms / 1000.0)
            .unwrap_or(0.9 * self.period_s())
    }

    pub fn validate(&self) -> Result<(), String> {
        if !valid_name(&self.name) {
            return Err(format!(
                "name = {:?}: expected a ROS name (letters, digits, `_`; not starting with a digit)",
                self.name
            ));
        }
        if self.map.is_empty() {
            return Err(
                "map: missing (a shipped map's name, a .toml or a map_server .yaml)".into(),
            );
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 100.0) {
            return Err(format!("rate_hz = {}: expected 0 to 100", self.rate_hz));
        }
        if let Some(d) = self.deadline_ms
            && !(d.is_finite() && d > 0.0 && d <= 1000.0 * self.period_s())
        {
            return Err(format!(
                "deadline_ms = {d}: expected more than 0 and at most the period ({} ms)",
                1000.0 * self.period_s()
            ));
        }
        for (key, v) in [
            ("stale_after_s", self.stale_after_s),
            ("forget_after_s", self.forget_after_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{key} = {v}: expected a positive number of seconds"
                ));
            }
        }
        if self.forget_after_s < self.stale_after_s {
            return Err(format!(
                "forget_after_s = {} is less than stale_after_s = {}",
                self.forget_after_s, self.stale_after_s
            ));
        }
        if let Some(g) = self.goal
            && g.iter().any(|v| !v.is_finite())
        {
            return Err(format!("goal = {g:?}: expected two finite numbers"));
        }
        for (i, n) in self.neighbours.iter().enumerate() {
            if !valid_name(&n.name) {
                return Err(format!(
                    "neighbours[{i}].name = {:?}: expected a ROS name",
                    n.name
                ));
            }
            if n.name == self.name {
                return Err(format!(
                    "neighbours[{i}].name = {:?} is the ego's own name",
                    n.name
                ));
            }
            if self.neighbours[..i].iter().any(|m| m.name == n.name) {
                return Err(format!("neighbours[{i}].name = {:?} appears twice", n.name));
            }
            for (key, v) in [("length_m", n.length_m), ("beam_m", n.beam_m)] {
                if let Some(v) = v
                    && !(v.is_finite() && v > 0.0)
                {
                    return Err(format!(
                        "neighbours[{i}].{key} = {v}: expected a positive length"
                    ));
                }
            }
        }
        self.frame.validate()?;
        self.dds.validate()?;
        self.planner
            .validate()
            .map_err(|e| format!("planner: {e}"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<NodeConfig, String> {
        let c: NodeConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate()?;
        Ok(c)
    }

    #[test]
    fn a_minimal_config_takes_the_defaults() {
        let c = parse("name = \"roboat1\"\nmap = \"prinsengracht\"\n").unwrap();
        assert_eq!(c.method, "ia-mppi-lbm");
        assert!((c.deadline_s() - 0.09).abs() < 1e-12);
        assert_eq!(
            topic_for(&c.topics.odometry, "roboat2", ""),
            "roboat2/odometry/filtered"
        );
    }

    #[test]
    fn bad_keys_and_values_are_named() {
        for (text, needle) in [
            (
                "name = \"r\"\nmap = \"pg\"\nrate = 5\n",
                "unknown field `rate`",
            ),
            ("name = \"1r\"\nmap = \"pg\"\n", "name = \"1r\""),
            ("name = \"r\"\n", "map: missing"),
            ("name = \"r\"\nmap = \"pg\"\nrate_hz = 0\n", "rate_hz = 0"),
            (
                "name = \"r\"\nmap = \"pg\"\ndeadline_ms = 200\n",
                "deadline_ms = 200",
            ),
            (
                "name = \"r\"\nmap = \"pg\"\n[[neighbours]]\nname = \"r\"\n",
                "the ego's own name",
            ),
            (
                "name = \"r\"\nmap = \"pg\"\n[dds]\nonly_networks = [\"lo\"]\n",
                "dds.only_networks[0]",
            ),
            ("name = \"r\"\nmap = \"pg\"\ngoal = [1.0, nan]\n", "goal = "),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
