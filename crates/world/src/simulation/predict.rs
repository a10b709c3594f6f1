//! Trajectory prediction: the [`Predictor`] trait that every forecaster of other vessels'
//! motion implements (the constant-velocity model here; the learned model in `gracht-predict`), and the scene it
//! sees — the map and the recent history of every vessel.

use crate::error::WorldError;
use crate::geometry::Vec2;
use crate::map::Map;
use crate::sim::AgentId;
use crate::vessel::VesselState;

/// The recent history of one vessel, oldest first, ending with its current state.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentHistory {
    pub id: AgentId,
    /// `(time s, state)`.
    pub states: Vec<(f64, VesselState)>,
}

impl AgentHistory {
    pub fn current(&self) -> Option<&VesselState> {
        self.states.last().map(|(_, s)| s)
    }
}

/// What a predictor may look at.
#[derive(Clone, Copy, Debug)]
pub struct PredictionScene<'a> {
    pub map: &'a Map,
    pub agents: &'a [AgentHistory],
}

/// A forecast trajectory: positions at `dt_s, 2·dt_s, …` after the current state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Forecast {
    pub dt_s: f64,
    pub positions: Vec<Vec2>,
}

/// Forecasts a vessel's trajectory from the scene.
pub trait Predictor: Send + Sync + std::fmt::Debug {
    /// Short name (`cvm`, `lbm`, …).
    fn name(&self) -> &str;
    /// The forecast for `scene.agents[agent]` over `horizon_s` seconds.
    fn predict(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
    ) -> Result<Forecast, WorldError>;

    /// [`Predictor::predict`] into `out`, reusing its buffer. The default makes a new forecast; a
    /// model that can write in place (constant velocity) overrides it, so that a control loop
    /// forecasting every step allocates nothing.
    fn predict_into(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
        out: &mut Forecast,
    ) -> Result<(), WorldError> {
        *out = self.predict(scene, agent, horizon_s)?;
        Ok(())
    }

    /// Forecasts of several vessels of one scene (`agents` index `scene.agents`), one result per
    /// agent, in order. The default asks [`Predictor::predict`] for each; a batched model
    /// overrides it to forecast them all in one pass.
    fn predict_scene(
        &self,
        scene: &PredictionScene<'_>,
        agents: &[usize],
        horizon_s: f64,
    ) -> Vec<Result<Forecast, WorldError>> {
        agents
            .iter()
            .map(|&a| self.predict(scene, a, horizon_s))
            .collect()
    }
}

/// The constant-velocity model: the current world velocity held over the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantVelocity {
    /// Step of the forecast, s (default: 0.4, the learned model's ΔT).
    pub dt_s: f64,
}

impl Default for ConstantVelocity {
    fn default() -> Self {
        Self { dt_s: 0.4 }
    }
}

impl Predictor for ConstantVelocity {
    fn name(&self) -> &str {
        "cvm"
    }

    fn predict(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
    ) -> Result<Forecast, WorldError> {
        let mut out = Forecast {
            dt_s: self.dt_s,
            positions: Vec::new(),
        };
        self.predict_into(scene, agent, horizon_s, &mut out)?;
        Ok(out)
    }

    fn predict_into(
        &self,
        scene: &PredictionScene<'_>,
        agent: usize,
        horizon_s: f64,
        out: &mut Forecast,
    ) -> Result<(), WorldError> {
        let err = |m: String| WorldError::Simulation { message: m };
        let a = scene
            .agents
            .get(agent)
            .ok_or_else(|| err(format!("no agent {agent} in the scene")))?;
        let q = a
            .current()
            .ok_or_else(|| err(format!("vessel {} has no history", a.id)))?;
        if !(self.dt_s > 0.0 && horizon_s.is_finite() && horizon_s >= 0.0 && q.is_finite()) {
            return Err(err(format!(
                "cannot forecast vessel {}: bad step, horizon or state",
                a.id
            )));
        }
        let n = (horizon_s / self.dt_s).round() as usize;
        let (p, v) = (q.position(), q.velocity());
        out.dt_s = self.dt_s;
        out.positions.clear();
        out.positions
            .extend((1..=n).map(|k| p + v * (k as f64 * self.dt_s)));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::tests::straight;

    #[test]
    fn constant_velocity_extrapolates_the_current_velocity() {
        let map = straight();
        let q = VesselState {
            x: 10.0,
            y: 20.0,
            heading: 0.0,
            vx: 1.5,
            vy: -0.5,
            yaw_rate: 0.1,
        };
        let agents = [AgentHistory {
            id: 3,
            states: vec![(0.0, q)],
        }];
        let f = ConstantVelocity::default()
            .predict(
                &PredictionScene {
                    map: &map,
                    agents: &agents,
                },
                0,
                9.6,
            )
            .unwrap();
        assert_eq!(f.positions.len(), 24);
        assert!((f.positions[23].x - (10.0 + 1.5 * 9.6)).abs() < 1e-9);
        assert!((f.positions[23].y - (20.0 - 0.5 * 9.6)).abs() < 1e-9);
        assert!(
            ConstantVelocity::default()
                .predict(
                    &PredictionScene {
                        map: &map,
                        agents: &agents
                    },
                    1,
                    9.6
                )
                .is_err()
        );
    }
}
