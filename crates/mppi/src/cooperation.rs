//! How much each neighbour reacts to the ego, estimated online from what the ego has seen of it.
//!
//! Two hypotheses about a neighbour j, both made by the ego at time t for time t + lag:
//! - **it cooperates**: it moves as the ego's *joint* plan (IA-MPPI over the ego and its
//!   neighbours) has it move — it takes its share of the avoidance;
//! - **it ignores us**: it moves as its own forecast without interaction says (the predictor's:
//!   constant velocity or the learned model).
//!
//! At t + lag the ego sees where j really is and updates the log-odds of "cooperates" by the log
//! likelihood ratio of the two predictions under an isotropic Gaussian of `sigma_m`
//! (`(d_ignore² − d_coop²) / 2σ²`, clamped per update). Where the two predictions are closer than
//! `min_separation_m` they say the same and the observation carries no evidence (a vessel far
//! from any encounter is neither trusted nor distrusted for it). Between encounters the log-odds
//! relax towards the prior with the time constant `memory_s`, so a skipper who gave way an hour
//! ago earns no trust now. Vessels that communicate their plans (known autonomous vessels of the
//! same fleet, [`CooperationEstimator::trust`]) are trusted outright.
//!
//! Why this estimator: it needs nothing the ego does not already have (its joint plan and the
//! neighbour's forecast), it measures exactly the assumption IA-MPPI makes — that the neighbour
//! follows the joint plan — and it stays neutral when that assumption does not matter. A
//! neighbour that holds its course while the joint plan expected it to turn away is caught within
//! a few lag periods; a neighbour that does turn away as expected earns trust at the same rate.

use gracht_world::{AgentId, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// Settings of the estimator (every number in metres and seconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CooperationConfig {
    /// How far ahead the two hypotheses are compared with what is then observed, s.
    pub lag_s: f64,
    /// Spread of a prediction's error over the lag, m.
    pub sigma_m: f64,
    /// Predictions closer than this carry no evidence, m.
    pub min_separation_m: f64,
    /// The largest change of the log-odds by one observation.
    pub max_evidence: f64,
    /// The log-odds stay within ± this.
    pub max_log_odds: f64,
    /// The probability of cooperation before any evidence.
    pub prior: f64,
    /// Time constant of the relaxation towards the prior, s.
    pub memory_s: f64,
    /// A neighbour is planned jointly (as reacting) from this probability on …
    pub react_above: f64,
    /// … until it falls below this one (hysteresis).
    pub ignore_below: f64,
}

impl Default for CooperationConfig {
    fn default() -> Self {
        Self {
            lag_s: 1.0,
            sigma_m: 0.3,
            min_separation_m: 0.15,
            max_evidence: 1.5,
            max_log_odds: 6.0,
            prior: 0.3,
            memory_s: 30.0,
            react_above: 0.7,
            ignore_below: 0.5,
        }
    }
}

impl CooperationConfig {
    /// Checks every number (a message naming the key).
    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [
            ("lag_s", self.lag_s),
            ("sigma_m", self.sigma_m),
            ("max_evidence", self.max_evidence),
            ("max_log_odds", self.max_log_odds),
            ("memory_s", self.memory_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("cooperation.{k} must be > 0, got {v}"));
            }
        }
        if !(self.min_separation_m.is_finite() && self.min_separation_m >= 0.0) {
            return Err(format!(
                "cooperation.min_separation_m must be ≥ 0, got {}",
                self.min_separation_m
            ));
        }
        for (k, v) in [
            ("prior", self.prior),
            ("react_above", self.react_above),
            ("ignore_below", self.ignore_below),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(format!("cooperation.{k} must be in (0, 1), got {v}"));
            }
        }
        if self.ignore_below > self.react_above {
            return Err("cooperation.ignore_below must not exceed cooperation.react_above".into());
        }
        Ok(())
    }
}

/// What the estimator keeps of one neighbour.
#[derive(Clone, Debug, PartialEq)]
struct Neighbour {
    log_odds: f64,
    /// Time of the last update, s.
    updated_s: f64,
    /// Planned jointly now (with hysteresis).
    reacting: bool,
    /// Communicates: trusted whatever it does.
    trusted: bool,
    /// Predictions waiting for their time: (due time, if it cooperates, if it ignores us).
    pending: VecDeque<(f64, Vec2, Vec2)>,
}

/// One ego's estimates of its neighbours' cooperation.
#[derive(Clone, Debug)]
pub struct CooperationEstimator {
    pub config: CooperationConfig,
    neighbours: BTreeMap<AgentId, Neighbour>,
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

fn sigmoid(l: f64) -> f64 {
    1.0 / (1.0 + (-l).exp())
}

impl CooperationEstimator {
    pub fn new(config: CooperationConfig) -> Self {
        Self {
            config,
            neighbours: BTreeMap::new(),
        }
    }

    fn entry(&mut self, id: AgentId, now_s: f64) -> &mut Neighbour {
        let l0 = logit(self.config.prior);
        let react = self.config.prior >= self.config.react_above;
        self.neighbours.entry(id).or_insert_with(|| Neighbour {
            log_odds: l0,
            updated_s: now_s,
            reacting: react,
            trusted: false,
            pending: VecDeque::new(),
        })
    }

    /// Marks `id` as a vessel that communicates its plans: it is trusted (cooperation 1).
    pub fn trust(&mut self, id: AgentId, now_s: f64) {
        let n = self.entry(id, now_s);
        n.trusted = true;
        n.reacting = true;
    }

    /// Records the two predictions the ego makes now (`now_s`) of where `id` will be `lag_s`
    /// later: if it cooperates (`cooperative`, from the joint plan; `None` when the ego has no
    /// joint plan for it) and if it ignores us (`ignoring`, its forecast without interaction).
    pub fn predict(&mut self, id: AgentId, now_s: f64, cooperative: Option<Vec2>, ignoring: Vec2) {
        let lag = self.config.lag_s;
        let n = self.entry(id, now_s);
        if let Some(c) = cooperative
            && c.is_finite()
            && ignoring.is_finite()
        {
            n.pending.push_back((now_s + lag, c, ignoring));
            // Bounded: at most the predictions of the last lag at any rate finer than 1 ms.
            while n.pending.len() > 100_000 {
                n.pending.pop_front();
            }
        }
    }

    /// What the ego sees of `id` now: its position, which settles every prediction due by now.
    pub fn observe(&mut self, id: AgentId, now_s: f64, position: Vec2) {
        let cfg = self.config.clone();
        let l0 = logit(cfg.prior);
        let n = self.entry(id, now_s);
        // Relax towards the prior for the time since the last update.
        let dt = (now_s - n.updated_s).max(0.0);
        n.log_odds = l0 + (n.log_odds - l0) * (-dt / cfg.memory_s).exp();
        n.updated_s = now_s;
        let eps = 1e-6;
        while let Some(&(due, coop, ignore)) = n.pending.front() {
            if due > now_s + eps {
                break;
            }
            n.pending.pop_front();
            if !position.is_finite() || coop.distance(ignore) < cfg.min_separation_m {
                continue;
            }
            let (dc, di) = (position.distance(coop), position.distance(ignore));
            let llr = (di * di - dc * dc) / (2.0 * cfg.sigma_m * cfg.sigma_m);
            n.log_odds = (n.log_odds + llr.clamp(-cfg.max_evidence, cfg.max_evidence))
                .clamp(-cfg.max_log_odds, cfg.max_log_odds);
        }
        let p = sigmoid(n.log_odds);
        if n.reacting && p < cfg.ignore_below {
            n.reacting = false;
        } else if !n.reacting && p >= cfg.react_above {
            n.reacting = true;
        }
        if n.trusted {
            n.reacting = true;
        }
    }

    /// The estimated probability that `id` cooperates (the prior for a vessel never seen; 1 for
    /// a trusted one).
    pub fn cooperation(&self, id: AgentId) -> f64 {
        match self.neighbours.get(&id) {
            Some(n) if n.trusted => 1.0,
            Some(n) => sigmoid(n.log_odds),
            None => self.config.prior,
        }
    }

    /// Whether the ego plans `id` jointly (it reacts) or as a fixed obstacle on its forecast.
    pub fn reacts(&self, id: AgentId) -> bool {
        match self.neighbours.get(&id) {
            Some(n) => n.trusted || n.reacting,
            None => self.config.prior >= self.config.react_above,
        }
    }

    /// Forgets the vessels not in `alive` (they left).
    pub fn retain(&mut self, alive: &[AgentId]) {
        self.neighbours.retain(|id, _| alive.contains(id));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    /// A neighbour observed `steps` times at 0.1 s: the cooperative prediction `coop_off` m to
    /// its side of the one that ignores us, and it goes where `follows` says.
    fn run(est: &mut CooperationEstimator, follows_coop: bool, steps: usize) {
        for k in 0..steps {
            let t = k as f64 * 0.1;
            // Where it is now: the prediction made a lag ago that it follows.
            if t >= est.config.lag_s {
                let p = if follows_coop { v(t, 1.0) } else { v(t, 0.0) };
                est.observe(7, t, p);
            } else {
                est.observe(7, t, v(t, 0.0));
            }
            est.predict(7, t, Some(v(t + 1.0, 1.0)), v(t + 1.0, 0.0));
        }
    }

    #[test]
    fn a_vessel_that_follows_the_joint_plan_earns_trust_one_that_holds_its_course_loses_it() {
        let mut a = CooperationEstimator::new(CooperationConfig::default());
        assert!(!a.reacts(7));
        assert!((a.cooperation(7) - 0.3).abs() < 1e-12);
        run(&mut a, true, 40);
        assert!(a.cooperation(7) > 0.99, "{}", a.cooperation(7));
        assert!(a.reacts(7));
        let mut b = CooperationEstimator::new(CooperationConfig::default());
        run(&mut b, false, 40);
        assert!(b.cooperation(7) < 0.01, "{}", b.cooperation(7));
        assert!(!b.reacts(7));
        // Having reacted once, a vessel that then ignores us is dropped within a second or two.
        let mut c = CooperationEstimator::new(CooperationConfig::default());
        run(&mut c, true, 40);
        for k in 40..60 {
            let t = k as f64 * 0.1;
            c.observe(7, t, v(t, 0.0));
            c.predict(7, t, Some(v(t + 1.0, 1.0)), v(t + 1.0, 0.0));
        }
        assert!(!c.reacts(7), "{}", c.cooperation(7));
    }

    #[test]
    fn agreeing_hypotheses_carry_no_evidence_and_trust_fades_to_the_prior() {
        let mut e = CooperationEstimator::new(CooperationConfig::default());
        for k in 0..50 {
            let t = k as f64 * 0.1;
            e.observe(3, t, v(t, 5.0));
            e.predict(3, t, Some(v(t + 1.0, 0.05)), v(t + 1.0, 0.0));
        }
        // Far from both, but they agree: no evidence.
        assert!(
            (e.cooperation(3) - 0.3).abs() < 1e-9,
            "{}",
            e.cooperation(3)
        );
        // Evidence, then a long quiet time: back near the prior.
        run(&mut e, true, 40);
        // The predictions still due settle as it keeps following the joint plan.
        for k in 40..50 {
            let t = k as f64 * 0.1;
            e.observe(7, t, v(t, 1.0));
        }
        let high = e.cooperation(7);
        e.observe(7, 300.0, v(0.0, 0.0));
        assert!(high > 0.99 && (e.cooperation(7) - 0.3).abs() < 0.01);
    }

    #[test]
    fn trusted_vessels_are_planned_jointly_whatever_they_do() {
        let mut e = CooperationEstimator::new(CooperationConfig::default());
        e.trust(7, 0.0);
        run(&mut e, false, 40);
        assert_eq!(e.cooperation(7), 1.0);
        assert!(e.reacts(7));
        e.retain(&[]);
        assert!(!e.reacts(7));
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = CooperationConfig {
            prior: 1.0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("cooperation.prior"));
        let bad = CooperationConfig {
            ignore_below: 0.9,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("ignore_below"));
        assert!(CooperationConfig::default().validate().is_ok());
    }
}
