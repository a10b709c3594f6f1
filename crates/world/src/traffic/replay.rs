//! Recorded tracks that replayed vessels sail, and where they come from.

use crate::error::WorldError;
use crate::geometry::wrap_angle;
use crate::vessel::{AgentId, VesselState};

/// A recorded track: states at increasing times from 0 (the first sample).
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayTrack {
    pub times: Vec<f64>,
    pub states: Vec<VesselState>,
    /// The file it was read from, when it was (scenario files write it back).
    pub source: Option<TrackRef>,
}

/// Where a replayed track comes from (kept so that `--save-scenario` writes it back).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackRef {
    /// The file as the scenario file names it.
    pub path: String,
    pub experiment: Option<u64>,
    pub vessel: Option<AgentId>,
    pub start_s: Option<f64>,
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
