//! Planning situations shared by tests, benchmarks and the CLI's `bench` command.

use crate::goals::forecast_states;
use crate::plan::MovingObstacle;
use crate::system::PlanAgent;
use gracht_world::predict::{AgentHistory, PredictionScene, Predictor};
use gracht_world::{
    ConstantVelocity, Map, RegionTag, RouteConfig, RoutePlanner, Vec2, VesselClass, VesselParams,
    VesselState, WorldError,
};

/// Up to four vessels converging on the Prinsengracht × Leidsegracht junction from its four arms,
/// 12–16 m out at 1.2 m/s, each with its local goal across the junction: every pair is within
/// range of the collision and rule terms. Coordinates fit `maps/prinsengracht.toml`.
pub fn pg_junction(n_vessels: usize) -> Vec<PlanAgent> {
    let mk = |id, x, y, h: f64, gx, gy| PlanAgent {
        id,
        state: VesselState {
            x,
            y,
            heading: h,
            vx: 1.2 * h.cos(),
            vy: 1.2 * h.sin(),
            yaw_rate: 0.0,
        },
        class: VesselClass::default(),
        goal: Vec2::new(gx, gy),
        goal_estimated: false,
        passing: false,
    };
    use std::f64::consts::{FRAC_PI_2, PI};
    [
        mk(0, 40.5, 23.0, FRAC_PI_2, 40.5, 38.0),
        mk(1, 52.0, 39.5, PI, 37.0, 39.5),
        mk(2, 23.0, 34.0, 0.0, 38.0, 34.0),
        mk(3, 33.5, 51.0, -FRAC_PI_2, 33.5, 36.0),
    ]
    .into_iter()
    .take(n_vessels.min(4))
    .collect()
}

/// A situation for any map: vessel i at the centre of the map's i-th `high` region (or `low`, if
/// it has none), at rest, heading along its route to the centre of its first goal region, with the
/// local goal `r_pg` ahead on that route. For `prinsengracht` this is [`pg_junction`].
pub fn encounter(
    map: &Map,
    params: &VesselParams,
    n_vessels: usize,
) -> Result<Vec<PlanAgent>, String> {
    if map.name == "prinsengracht" && n_vessels <= 4 {
        return Ok(pg_junction(n_vessels));
    }
    let tag = if map.region_count(RegionTag::High) > 0 {
        RegionTag::High
    } else {
        RegionTag::Low
    };
    let regions: Vec<_> = map.regions_tagged(tag).collect();
    if regions.len() < 2 {
        return Err(format!(
            "map {} has fewer than two `{}` regions to place vessels in",
            map.name,
            tag.as_str()
        ));
    }
    let rp = RoutePlanner::new(map, RouteConfig::for_beam(params.beam_m));
    let mut out = Vec::new();
    for i in 0..n_vessels {
        let (_, r) = regions[i % regions.len()];
        let start = r.bounds.center();
        let goal_region = r
            .goals
            .first()
            .map(|g| &map.regions[*g])
            .unwrap_or(regions[(i + 1) % regions.len()].1);
        let route = rp
            .plan(start, goal_region.bounds.center())
            .map_err(|e| e.to_string())?;
        let heading = (route.point_at(3.0) - start).angle();
        out.push(PlanAgent {
            id: i as u32,
            state: VesselState::at_rest(start, heading),
            goal: route.point_at(params.local_goal_radius_m),
            goal_estimated: false,
            class: params.vessel_class(),
            passing: false,
        });
    }
    Ok(out)
}

/// The decoupled planner's view of `agents[1..]`: each on its constant-velocity forecast over
/// `n_steps` planner steps of `dt_s` (as the navigator builds it with the `cvm` predictor).
pub fn cvm_obstacles(
    map: &Map,
    agents: &[PlanAgent],
    dt_s: f64,
    n_steps: usize,
) -> Result<Vec<MovingObstacle>, WorldError> {
    let histories: Vec<AgentHistory> = agents
        .iter()
        .map(|a| AgentHistory {
            id: a.id,
            states: vec![(0.0, a.state)],
        })
        .collect();
    let scene = PredictionScene {
        map,
        agents: &histories,
    };
    let cvm = ConstantVelocity { dt_s };
    (1..agents.len())
        .map(|i| {
            let f = cvm.predict(&scene, i, n_steps as f64 * dt_s)?;
            Ok(MovingObstacle {
                id: agents[i].id,
                goal: agents[i].goal,
                states: forecast_states(&agents[i].state, &f.positions, f.dt_s, dt_s, n_steps),
                class: agents[i].class,
            })
        })
        .collect()
}
