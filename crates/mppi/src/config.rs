//! Planner settings (`[planner]`) and cost weights (`[cost]`), as written in TOML. Every field has a
//! documented default; [`PlannerConfig::validate`] rejects what would make the planner wrong.

use crate::error::PlanError;
use serde::{Deserialize, Serialize};

/// The most planner threads a configuration may ask for: beyond the cores they only add
/// scheduling, and thousands of threads make a machine unusable.
pub const MAX_THREADS: usize = 256;

/// Lanes that share a decision. Two of the planner's shortcuts are taken per group of this many
/// lanes, not per lane: [`crate::costs::compute_pairs`] computes the exact footprint gap for every lane of a
/// group where the bounding circles of the pair come close in any lane of it (elsewhere it keeps
/// the gap between the bounding circles, smaller, so conservative, and cheap), and the
/// static-obstacle term skips the bow and stern lookups of a group whose hull centres are all far
/// from the quays. The groups are counted from the block's first lane, so a block of a multiple
/// of 64 lanes — 384 for the default K, 256 for K = 1000, or 64 — decides what 64-lane blocks
/// decide: the same plans for every such block size (`tests/exact.rs`).
pub const LANE_GROUP: usize = 64;

/// IA-MPPI sampling settings. Defaults are the paper's K and T with λ, ν, Σ tuned for `roboat-full`
/// (see ARCHITECTURE.md, "Tuning").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// K, sampled input sequences per iteration, the unperturbed prior included (default: 4500).
    pub n_samples: usize,
    /// T, horizon steps (default: 100).
    pub n_steps: usize,
    /// Step of the horizon, s (default: 0.1).
    pub dt_s: f64,
    /// λ, the temperature of the sample weights `exp(−(S_k − S_min)/λ)` (default: 0.3).
    pub lambda: f64,
    /// ν, scales the sampling covariance (default: 1.0).
    pub nu: f64,
    /// √Σ per thruster [u1, u2, u3, u4], N (default: [70, 70, 70, 70] — about a third of the
    /// 225 N limit of `roboat-full`).
    pub sigma_n: [f64; 4],
    /// Noise is drawn every this many steps and interpolated linearly in between (1 = i.i.d. per
    /// step, as in the paper). Fewer draws keep the noise from dominating the iteration time, and
    /// smoother input sequences suit thrusters (default: 5, i.e. every 0.5 s).
    pub noise_knot_interval: usize,
    /// Vessels within this distance of the ego are planned with it, m (default: 60).
    pub sensing_radius_m: f64,
    /// Worker threads for the rollouts; 0 = rayon's global pool (default: 0). Results do not depend
    /// on it.
    pub n_threads: usize,
    /// Seed of the sampling noise; every iteration derives its own stream from it (default: 0).
    pub seed: u64,
    /// The most samples per rayon task (default: 384). Only splits the work: from 64 up, the
    /// blocks are sized by [`Self::block_lanes`] in multiples of 64, and the plans are the same
    /// for any of them ([`LANE_GROUP`], `tests/exact.rs`).
    pub block_size: usize,
    /// Cell size of the planner's copy of the distance field, m: coarser than the map's 0.1 m
    /// keeps it in cache; coarsening is conservative (default: 0.2).
    pub field_resolution_m: f64,
    /// The straight line from a vessel to its own local goal keeps at least its half-beam plus
    /// this from every quay (or as much as the line's ends have), m: the local goal is the
    /// farthest route point within r_pg that is in sight this way (see
    /// `gracht_world::RouteFollower::goal_in_sight`) (default: 2.0).
    pub goal_sight_margin_m: f64,
    /// Arc-length step of the search for the local goal in sight, m (default: 0.5).
    pub goal_sight_step_m: f64,
    /// A vessel that sees no point of its route (pushed off it, behind a bridge pier) heads for a
    /// waypoint in sight from which the route is in sight (`RouteFollower::rejoin_waypoint`);
    /// `false`: for the route point nearest to it, as before 2026-12-22 (the committed tables
    /// sailed before then reproduce with it) (default: true).
    pub goal_rejoin: bool,
    /// The cooperation estimator of cooperation-aware planning (`ia-mppi-*`, `ca-mppi-*`):
    /// `[planner.cooperation]` in a config file (crate::cooperation; defaults there).
    pub cooperation: crate::cooperation::CooperationConfig,
    /// Overtaking a slow vessel ahead (`[planner.overtake]`, off by default; crate::overtake).
    pub overtake: crate::overtake::OvertakeConfig,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            n_samples: 4500,
            n_steps: 100,
            dt_s: 0.1,
            lambda: 0.3,
            nu: 1.0,
            sigma_n: [70.0; 4],
            noise_knot_interval: 5,
            sensing_radius_m: 60.0,
            n_threads: 0,
            seed: 0,
            block_size: 384,
            field_resolution_m: 0.2,
            goal_sight_margin_m: 2.0,
            goal_sight_step_m: 0.5,
            goal_rejoin: true,
            cooperation: crate::cooperation::CooperationConfig::default(),
            overtake: crate::overtake::OvertakeConfig::default(),
        }
    }
}

fn bad(key: &str, msg: String) -> PlanError {
    PlanError::Config {
        key: key.to_string(),
        message: msg,
    }
}

impl PlannerConfig {
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.n_samples < 2 || self.n_samples > 1_000_000 {
            return Err(bad(
                "planner.n_samples",
                format!("must be in [2, 1000000], got {}", self.n_samples),
            ));
        }
        if self.n_steps < 2 || self.n_steps > 10_000 {
            return Err(bad(
                "planner.n_steps",
                format!("must be in [2, 10000], got {}", self.n_steps),
            ));
        }
        // (key, value, least, most, whether the least is allowed): ranges outside which the
        // planner would be meaningless (a 1 km distance-field cell stops seeing quays).
        for (k, v, lo, hi, lo_ok) in [
            ("planner.dt_s", self.dt_s, 0.001, 1.0, true),
            ("planner.lambda", self.lambda, 0.0, 1e6, false),
            ("planner.nu", self.nu, 0.0, 100.0, false),
            (
                "planner.sensing_radius_m",
                self.sensing_radius_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "planner.goal_sight_step_m",
                self.goal_sight_step_m,
                0.05,
                10.0,
                true,
            ),
            (
                "planner.goal_sight_margin_m",
                self.goal_sight_margin_m,
                0.0,
                10.0,
                true,
            ),
            (
                "planner.field_resolution_m",
                self.field_resolution_m,
                0.01,
                1.0,
                true,
            ),
        ] {
            let inside = v.is_finite() && v <= hi && (v > lo || (lo_ok && v == lo));
            if !inside {
                let open = if lo_ok { "[" } else { "(" };
                return Err(bad(k, format!("must be in {open}{lo}, {hi}], got {v}")));
            }
        }
        if self.n_threads > MAX_THREADS {
            return Err(bad(
                "planner.n_threads",
                format!(
                    "must be in [0, {MAX_THREADS}] (0 = all cores), got {}",
                    self.n_threads
                ),
            ));
        }
        if self.sigma_n.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
            return Err(bad(
                "planner.sigma_n",
                "must be four non-negative numbers".into(),
            ));
        }
        if self.noise_knot_interval == 0 || self.noise_knot_interval > self.n_steps {
            return Err(bad(
                "planner.noise_knot_interval",
                format!("must be in [1, n_steps], got {}", self.noise_knot_interval),
            ));
        }
        if self.block_size == 0 || self.block_size > 4096 {
            return Err(bad(
                "planner.block_size",
                format!("must be in [1, 4096], got {}", self.block_size),
            ));
        }
        self.cooperation
            .validate()
            .map_err(|m| bad("planner.cooperation", m))?;
        self.overtake
            .validate()
            .map_err(|m| bad("planner.overtake", m))?;
        Ok(())
    }

    /// Lanes of each block of samples: as few blocks as `block_size` allows, each the smallest
    /// multiple of 64 that holds its share of the K samples — or one block more, where that pads
    /// fewer lanes (K = 4500: blocks of 384, the last shorter, [`Self::sample_lanes`]; K = 1000:
    /// 4 of 256, not 3 of 384).
    /// Fewer, larger blocks spend less on the per-block, per-step calls; the padding lanes past K
    /// are rolled out for nothing. A `block_size` under 64 is taken as it is (and plans
    /// differently: the shortcuts of [`LANE_GROUP`] are taken per 64 lanes).
    pub fn block_lanes(&self) -> usize {
        const GROUP: usize = LANE_GROUP;
        let (k, cap) = (self.n_samples.max(1), self.block_size.max(1));
        if cap < GROUP {
            return cap;
        }
        let cap = cap / GROUP * GROUP;
        let lanes_for = |blocks: usize| k.div_ceil(blocks).div_ceil(GROUP) * GROUP;
        let fewest = k.div_ceil(cap);
        let (b0, b1) = (lanes_for(fewest), lanes_for(fewest + 1));
        if b1 * (fewest + 1) < b0 * fewest {
            b1
        } else {
            b0
        }
    }

    /// Lanes of all blocks together: K rounded up to the 64-lane groups of
    /// [`LANE_GROUP`] — blocks of [`Self::block_lanes`], the last one as many
    /// groups as the rest of K needs (K = 4500: 11 × 384 + 320 = 4 544). A group of padding lanes
    /// alone would decide nothing for any sample. With blocks under 64 lanes, whole blocks.
    pub fn sample_lanes(&self) -> usize {
        let (k, b) = (self.n_samples.max(1), self.block_lanes());
        let unit = b.min(LANE_GROUP);
        k.div_ceil(unit) * unit
    }

    /// Lanes of the last block: what [`Self::sample_lanes`] leaves after the full blocks of
    /// [`Self::block_lanes`] (K = 4500: 320).
    pub fn last_block_lanes(&self) -> usize {
        let (total, b) = (self.sample_lanes(), self.block_lanes());
        total - (total - 1) / b * b
    }

    /// Number of noise knots over the horizon.
    pub fn n_knots(&self) -> usize {
        (self.n_steps - 1) / self.noise_knot_interval + 2
    }
}

/// Weights and parameters of every cost term; costs are summed over the horizon's steps and over
/// the planned vessels (agent terms) or pairs (system terms).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostConfig {
    /// k_tracking of paper eq. 5: `k · ‖p_g − p_t‖ / ‖p_g − p_t0‖` per step (default: 3.0).
    pub tracking: f64,
    /// Weight of `max(0, |v| − v_ref)²` per step, per (m/s)² (default: 20).
    pub speed: f64,
    /// Allowed speed above v_ref before `speed` applies, m/s (default: 0.1).
    pub speed_margin_mps: f64,
    /// Weight of `max(0, −surge)²` (sailing backwards), per (m/s)² (default: 10).
    pub reversing: f64,
    /// `reversing` for a vessel that is moving astern at the start of the horizon where it has
    /// no room to turn — its clearance less than its footprint's reach plus `static_margin_m`,
    /// a bridge arch, say (default: unset, `reversing` everywhere). Stern first in a 7 m arch a
    /// vessel can neither turn nor, with the full weight, go on faster than where reversing
    /// balances tracking: about 0.08 m/s over a 10 s horizon with its local goal 9 m out, to the
    /// timeout (Table II's PG-019, the dense suite's PG crossroads, mixed seed 2's BG-002:
    /// `scenarios/arch/`). With 2 it backs through at 0.3–0.5 m/s and those arrive, but over
    /// the mixed suite's second seed set it loses BG-008 to a stubborn vessel and Table II is
    /// 198 / 2 / 0 either way (RESULTS.md, "Why a crawl is that slow"), so it is off by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reversing_narrow: Option<f64>,
    /// Weight of the squared sway speed, per (m/s)² (default: 2).
    pub lateral: f64,
    /// Weight of the squared yaw rate, per (rad/s)² (default: 2).
    pub yaw_rate: f64,
    /// Weight of `1 − cos(angle between heading and the direction to the goal)` (default: 0.3).
    pub heading: f64,
    /// `heading` applies only farther than this from the goal, m (default: 3).
    pub heading_min_distance_m: f64,
    /// Weight of the hull turned off the course over the ground, `(|v| − surge)/max(|v|, v0)`
    /// with v0 = `course_speed_mps`: 0 sailing bow first or stopped, 1 sideways, 2 stern first,
    /// ramping in with the speed below v0 (`crate::costs::CourseCost`) (default: 0, off).
    pub course: f64,
    /// v0 of `course`, m/s (default: 0.3).
    pub course_speed_mps: f64,
    /// Cost per step of a hull footprint touching a static obstacle (default: 1000).
    pub static_collision: f64,
    /// Clearance below which the static-obstacle cost grows, m (default: 1.5).
    pub static_margin_m: f64,
    /// Weight of the graded static cost `(1 − d/margin)²` (default: 20).
    pub static_graded: f64,
    /// Cost per step of two footprints closer than `collision_margin_m` (default: 1000).
    pub collision: f64,
    /// Safety margin between two footprints, m (default: 0.5).
    pub collision_margin_m: f64,
    /// Weight of the graded proximity cost `(1 − d/proximity)²` between two footprints (default: 10).
    pub proximity: f64,
    /// Distance between footprints below which `proximity` applies, m (default: 4).
    pub proximity_m: f64,
    /// Cost per step of an oncoming vessel close on one's own starboard side (default: 20).
    pub head_on: f64,
    /// Range of the head-on rule, m (default: 15).
    pub head_on_radius_m: f64,
    /// Headings at least this far from parallel count as oncoming, deg (default: 135).
    pub head_on_angle_deg: f64,
    /// Cost per step of a give-way vessel on the stand-on vessel's lane ahead of its
    /// constant-velocity position, ramping down to 0 at `crossing_ahead_m` (default: 20).
    pub crossing: f64,
    /// Crossing encounters are decided within twice this distance, m (default: 15).
    pub crossing_radius_m: f64,
    /// Length of the stand-on vessel's lane, ahead of its predicted position, that the give-way
    /// vessel must not cross, m (default: 30: the range at which crossings are decided).
    pub crossing_ahead_m: f64,
    /// Half-width of that lane, m (default: 5: half a hull length plus a safety margin each side).
    pub crossing_lane_m: f64,
    /// Weight of the stand-on vessel's course change `2·(1 − cos Δψ)` ≈ Δψ² per step (default: 5).
    pub stand_on: f64,
    /// How far ahead a stand-on vessel that is planned (the ego, or a neighbour planned jointly
    /// with it) counts collision and proximity with a give-way vessel that is a fixed obstacle on
    /// its forecast, s (default: 4, the last line of defence's horizon; 0 counts the whole
    /// horizon, as before 2026-12-24). A stand-on vessel keeps its course and speed, and acts
    /// once it becomes apparent that the give-way vessel does not (COLREG rule 17 (a)): counting
    /// the whole horizon, it slowed and stopped 8–10 m from the give-way vessel's forecast, which
    /// then saw the way clear and crossed ahead (Table I, IA-MPPI-LBM: 17 crossing violations,
    /// 8 with 4 s). The whole horizon still counts for a stand-on vessel slower than half the
    /// reference speed (crawling at a bridge, say), for a give-way vessel more than 22.5° abaft
    /// its beam by its course over the ground (coming up from astern: overtaking it), in the last
    /// line of defence's trial plan, and with the inland rules on (`[cost.inland]`: class and
    /// fairway decide who gives way there, and a vessel leaving a side canal would stand on as it
    /// entered the main canal).
    pub stand_on_react_s: f64,
    /// Vessels slower than this have no course for the rules, m/s (default: 0.2).
    pub rule_min_speed_mps: f64,
    /// Hold a head-on encounter open at t0 for the whole horizon, whatever a sample does with
    /// headings and speeds ([`crate::rules::find_head_on`]) (default: false). It mirrors the
    /// violation metric, but on HG-002 (high suite, seed 1, w/comm.) it turned a success in 111 s
    /// into a four-vessel standoff to the timeout: a vessel turning left across an oncoming bow
    /// then pays until the other has passed, and the other was itself waiting.
    pub head_on_from_t0: bool,
    /// The Dutch inland rules beyond head-on and crossing (`[cost.inland]`, off by default; see
    /// [`InlandConfig`] and `docs/rules.md`).
    #[serde(skip_serializing_if = "InlandConfig::is_off_default")]
    pub inland: InlandConfig,
}

/// The rules of Dutch inland waters (the Binnenvaartpolitiereglement, which follows CEVNI's
/// chapter 6, and Amsterdam's speed limits) as cost terms; every term's weight 0 switches it
/// off. Which article each one stands for is in `docs/rules.md` and the terms' documentation
/// (`crate::costs::{GiveWayCost, OvertakingCost, SpeedLimitCost, KeepStarboardCost}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InlandConfig {
    /// Switches all of them on (default: false — the paper's rules only, so that the committed
    /// tables reproduce).
    pub enabled: bool,
    /// Per step of a vessel that must keep out of another's way (small craft of a large or
    /// passenger vessel, motor craft of sailing and rowing craft, a side canal's traffic of the
    /// main canal's) inside the box the other needs: its hull plus `give_way_clearance_m` each
    /// side and astern, and its lane ahead over `give_way_ahead_s` (default: 30).
    pub give_way: f64,
    /// The room to leave beside and astern of a vessel one gives way to, m (default: 3).
    pub give_way_clearance_m: f64,
    /// How far ahead of it, at its speed, its lane is kept clear, s (default: 10).
    pub give_way_ahead_s: f64,
    /// Per step of an overtaker alongside closer than `overtake_clearance_m` (a wide fairway), or
    /// closer than `overtake_follow_m` behind the other's stern (a fairway too narrow for both)
    /// (default: 30).
    pub overtaking: f64,
    /// The lateral gap an overtaker keeps while alongside, m (default: 1.5).
    pub overtake_clearance_m: f64,
    /// Where the fairway is narrower than both beams plus three times `overtake_clearance_m`,
    /// the follower stays this far behind the other's stern, m (default: 4).
    pub overtake_follow_m: f64,
    /// Per step and (m/s)² above the speed limit of the water (a map's `speed_limit_kmh`):
    /// a hard bound, not a preference (default: 1000).
    pub speed_limit: f64,
    /// Per step sailing less than `keep_starboard_offset_m` to starboard of a canal's centre line,
    /// as a fraction: 0 at the offset, 1 on the centre line, up to 2 on the port side
    /// (default: 0.3 — at 1 a vessel in a junction, turned across the canal it was leaving, would
    /// rather wait than sail through the other canal's port half).
    pub keep_starboard: f64,
    /// How far to starboard of the centre line a vessel keeps, m (default: 0 = beam + 2, the
    /// routes' lane).
    pub keep_starboard_offset_m: f64,
}

impl Default for InlandConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            give_way: 30.0,
            give_way_clearance_m: 3.0,
            give_way_ahead_s: 10.0,
            overtaking: 30.0,
            overtake_clearance_m: 1.5,
            overtake_follow_m: 4.0,
            speed_limit: 1000.0,
            keep_starboard: 0.3,
            keep_starboard_offset_m: 0.0,
        }
    }
}

impl InlandConfig {
    /// The defaults, switched on.
    pub fn on() -> Self {
        Self {
            enabled: true,
            ..Self::default()
        }
    }
    fn is_off_default(&self) -> bool {
        *self == Self::default()
    }
    /// A term's weight: 0 unless the rules are on.
    pub fn weight(&self, w: f64) -> f64 {
        if self.enabled { w } else { 0.0 }
    }
    fn validate(&self) -> Result<(), PlanError> {
        for (k, v, hi) in [
            ("give_way", self.give_way, 1e6),
            ("give_way_clearance_m", self.give_way_clearance_m, 100.0),
            ("give_way_ahead_s", self.give_way_ahead_s, 60.0),
            ("overtaking", self.overtaking, 1e6),
            ("overtake_clearance_m", self.overtake_clearance_m, 100.0),
            ("overtake_follow_m", self.overtake_follow_m, 100.0),
            ("speed_limit", self.speed_limit, 1e6),
            ("keep_starboard", self.keep_starboard, 1e6),
            (
                "keep_starboard_offset_m",
                self.keep_starboard_offset_m,
                100.0,
            ),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(bad(
                    &format!("cost.inland.{k}"),
                    format!("must be in [0, {hi}], got {v}"),
                ));
            }
        }
        Ok(())
    }
}

impl Default for CostConfig {
    fn default() -> Self {
        Self {
            tracking: 3.0,
            speed: 20.0,
            speed_margin_mps: 0.1,
            reversing: 10.0,
            reversing_narrow: None,
            lateral: 2.0,
            yaw_rate: 2.0,
            heading: 0.3,
            heading_min_distance_m: 3.0,
            course: 0.0,
            course_speed_mps: 0.3,
            static_collision: 1000.0,
            static_margin_m: 1.5,
            static_graded: 20.0,
            collision: 1000.0,
            collision_margin_m: 0.5,
            proximity: 10.0,
            proximity_m: 4.0,
            head_on: 20.0,
            head_on_radius_m: 15.0,
            head_on_angle_deg: 135.0,
            crossing: 20.0,
            crossing_radius_m: 15.0,
            crossing_ahead_m: 30.0,
            crossing_lane_m: 5.0,
            stand_on: 5.0,
            stand_on_react_s: 4.0,
            rule_min_speed_mps: 0.2,
            head_on_from_t0: false,
            inland: InlandConfig::default(),
        }
    }
}

impl CostConfig {
    pub fn validate(&self) -> Result<(), PlanError> {
        let fields = [
            ("tracking", self.tracking),
            ("speed", self.speed),
            ("speed_margin_mps", self.speed_margin_mps),
            ("reversing", self.reversing),
            (
                "reversing_narrow",
                self.reversing_narrow.unwrap_or(self.reversing),
            ),
            ("lateral", self.lateral),
            ("yaw_rate", self.yaw_rate),
            ("heading", self.heading),
            ("heading_min_distance_m", self.heading_min_distance_m),
            ("course", self.course),
            ("course_speed_mps", self.course_speed_mps),
            ("static_collision", self.static_collision),
            ("static_graded", self.static_graded),
            ("collision", self.collision),
            ("collision_margin_m", self.collision_margin_m),
            ("proximity", self.proximity),
            ("head_on", self.head_on),
            ("crossing", self.crossing),
            ("stand_on", self.stand_on),
            ("rule_min_speed_mps", self.rule_min_speed_mps),
            ("stand_on_react_s", self.stand_on_react_s),
        ];
        // Upper bounds keep the f32 sums of 100 steps and several terms finite (a weight of 1e30
        // would make every sample's cost infinite) and distances within a canal's scale.
        for (k, v) in fields {
            let hi = if k.ends_with("_m") || k.ends_with("_mps") || k.ends_with("_s") {
                100.0
            } else {
                1e6
            };
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(bad(
                    &format!("cost.{k}"),
                    format!("must be in [0, {hi}], got {v}"),
                ));
            }
        }
        for (k, v) in [
            ("static_margin_m", self.static_margin_m),
            ("proximity_m", self.proximity_m),
            ("head_on_radius_m", self.head_on_radius_m),
            ("crossing_radius_m", self.crossing_radius_m),
            ("crossing_ahead_m", self.crossing_ahead_m),
            ("crossing_lane_m", self.crossing_lane_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1000.0) {
                return Err(bad(
                    &format!("cost.{k}"),
                    format!("must be in (0, 1000] m, got {v}"),
                ));
            }
        }
        if !(90.0..=180.0).contains(&self.head_on_angle_deg) {
            return Err(bad(
                "cost.head_on_angle_deg",
                format!("must be in [90, 180], got {}", self.head_on_angle_deg),
            ));
        }
        self.inland.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::PlannerConfig;

    #[test]
    fn blocks_are_multiples_of_64_with_little_padding() {
        let cfg = |k: usize, cap: usize| PlannerConfig {
            n_samples: k,
            block_size: cap,
            ..PlannerConfig::default()
        };
        let lanes = |k: usize, cap: usize| cfg(k, cap).block_lanes();
        let all = |k: usize, cap: usize| cfg(k, cap).sample_lanes();
        // (K, cap) → lanes per block.
        for (k, cap, b) in [
            (4500, 384, 384), // 12 blocks, 4 608 lanes
            (4500, 256, 256), // 18 blocks, 4 608 lanes
            (1000, 384, 256), // 4 × 256 = 1 024 lanes, not 3 × 384 = 1 152
            (256, 384, 256),
            (96, 384, 128),
            (1, 384, 64),
            (4500, 100, 64),    // a cap that is no multiple of 64: its multiple below
            (4000, 4096, 4032), // one block: the 63 groups that hold K
            (4500, 4096, 2304), // two blocks, as few as the cap allows
            (300, 16, 16),      // under 64: taken as it is
        ] {
            assert_eq!(lanes(k, cap), b, "K = {k}, block_size = {cap}");
        }
        // K = 4500: 11 blocks of 384 and one of 320; under 64 lanes, whole blocks.
        assert_eq!(all(4500, 384), 4544);
        assert_eq!(all(4500, 256), 4544);
        assert_eq!(all(1000, 384), 1024);
        assert_eq!(all(300, 16), 304);
        let last = |k: usize, cap: usize| cfg(k, cap).last_block_lanes();
        assert_eq!(last(4500, 384), 320);
        assert_eq!(last(1000, 384), 256);
        assert_eq!(last(4500, 4096), 2240);
        assert_eq!(last(300, 16), 16);
        for k in 1..3000 {
            for cap in [64, 128, 200, 384, 512] {
                let b = lanes(k, cap);
                // The lanes of all blocks: K's groups, the last block no longer than the others.
                let n = all(k, cap);
                assert!(
                    n >= k && n < k + 64 && n % 64 == 0,
                    "K = {k}, cap {cap}: {n}"
                );
                assert!(
                    n > (k.div_ceil(b) - 1) * b && n <= k.div_ceil(b) * b,
                    "K = {k}"
                );
                let blocks = k.div_ceil(b);
                // The full blocks and the last one make up all the lanes.
                let l = last(k, cap);
                assert!(
                    l > 0 && l <= b && (blocks - 1) * b + l == n,
                    "K = {k}, cap {cap}"
                );
                assert!(b % 64 == 0 && b <= cap, "K = {k}, cap {cap}: {b}");
                // Never more padding than the cap's own blocks would have.
                let own = cap / 64 * 64;
                assert!(
                    blocks * b <= k.div_ceil(own) * own,
                    "K = {k}, cap {cap}: {b}"
                );
            }
        }
    }
}
