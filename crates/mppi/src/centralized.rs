//! Centralized mode: one planner for every active vessel with its true local goal (r_pg ahead along
//! its own route); each vessel applies its own first input. Used to generate the dataset and as the
//! main job of `gracht run`.

use crate::goals::route_goal;
use crate::optimizer::Planner;
use crate::plan::Plan;
use crate::system::PlanAgent;
use gracht_world::{Thrust, World};

/// Plans all active vessels of a world jointly.
#[derive(Debug)]
pub struct CentralizedController {
    pub planner: Planner,
}

impl CentralizedController {
    pub fn new(planner: Planner) -> Self {
        Self { planner }
    }

    /// The system handed to the planner: every active vessel with its local goal in sight.
    pub fn agents(&self, world: &World) -> Vec<PlanAgent> {
        world
            .vessels
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_active())
            .map(|(i, v)| PlanAgent {
                id: v.id,
                state: v.state,
                goal: route_goal(world, i, self.planner.config()),
                goal_estimated: false,
                class: v.params.vessel_class(),
                passing: false,
            })
            .collect()
    }

    /// Inputs for every vessel of `world` (zeros for those that are done) and the plan.
    pub fn control(&mut self, world: &World) -> (Vec<Thrust>, Plan) {
        let agents = self.agents(world);
        let plan = self.planner.plan(&agents);
        let inputs = world
            .vessels
            .iter()
            .map(|v| plan.command_for(v.id).unwrap_or([0.0; 4]))
            .collect();
        (inputs, plan)
    }
}
