//! Deciding the crossing encounters at the start of a horizon (COLREG rule 15 as used by IA-MPPI).
//!
//! Ordered pair (i, j) is a crossing in which i gives way when, from the states at t0:
//! - both move faster than `rule_min_speed_mps` (a vessel at rest has no course);
//! - they are within `2 · crossing_radius_m` and closing (`(p_j − p_i)·(v_j − v_i) < 0`);
//! - their headings are neither head-on (angle ≥ `head_on_angle_deg`) nor nearly parallel
//!   (angle < 22.5°, overtaking or sailing together);
//! - j is on i's starboard side (`ĥ_i × (p_j − p_i) < 0`) and forward of 22.5° abaft i's beam
//!   (`ĥ_i·(p_j − p_i) > −sin 22.5° · ‖p_j − p_i‖`).
//!
//! The relation is fixed for the whole horizon and the same for every sample: the reference
//! implementation's per-sample mixing of initial and current headings switched it off exactly when
//! the give-way vessel turned to starboard.

use crate::config::CostConfig;
use crate::system::{AgentInfo, Crossing};

pub fn find_crossings(agents: &[AgentInfo], cfg: &CostConfig) -> Vec<Crossing> {
    let vmin = cfg.rule_min_speed_mps as f32;
    let range = 2.0 * cfg.crossing_radius_m as f32;
    let cos_head_on = (cfg.head_on_angle_deg as f32).to_radians().cos();
    let cos_parallel = 22.5f32.to_radians().cos();
    let sin_abaft = 22.5f32.to_radians().sin();
    let speed = |a: &AgentInfo| a.start_velocity[0].hypot(a.start_velocity[1]);
    let mut out = Vec::new();
    for (i, a) in agents.iter().enumerate() {
        for (j, b) in agents.iter().enumerate() {
            if i == j || speed(a) < vmin || speed(b) < vmin {
                continue;
            }
            let (rx, ry) = (b.start[0] - a.start[0], b.start[1] - a.start[1]);
            let d = rx.hypot(ry);
            let closing = rx * (b.start_velocity[0] - a.start_velocity[0])
                + ry * (b.start_velocity[1] - a.start_velocity[1])
                < 0.0;
            if d > range || !closing {
                continue;
            }
            let [hx, hy] = a.start_heading;
            let cos_ij = hx * b.start_heading[0] + hy * b.start_heading[1];
            if cos_ij <= cos_head_on || cos_ij >= cos_parallel {
                continue;
            }
            let starboard = hx * ry - hy * rx < 0.0;
            let forward = hx * rx + hy * ry > -sin_abaft * d;
            if starboard && forward {
                out.push(Crossing {
                    give_way: i,
                    stand_on: j,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::test_support::{Fixture, moving};
    use std::f64::consts::PI;

    #[test]
    fn give_way_is_the_vessel_with_the_other_on_starboard() {
        // 0 heads north from (0, −10); 1 heads west from (10, 0): 1 is on 0's starboard bow.
        let f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 1.0),
                moving(10.0, 0.0, PI, 1.0),
            ],
            &[[0.0, 20.0], [-20.0, 0.0]],
        );
        let c = find_crossings(&f.system.agents, &CostConfig::default());
        assert_eq!(
            c,
            vec![Crossing {
                give_way: 0,
                stand_on: 1
            }]
        );
        // Heading south-west and north-west (the reference's unwrapped-angle blind spot).
        let f = Fixture::new(
            &[
                moving(0.0, 0.0, -3.0 * PI / 4.0, 1.0),
                moving(-14.0, 0.0, -PI / 4.0, 1.0),
            ],
            &[[-20.0, -20.0], [0.0, -20.0]],
        );
        let c = find_crossings(&f.system.agents, &CostConfig::default());
        assert_eq!(
            c,
            vec![Crossing {
                give_way: 0,
                stand_on: 1
            }]
        );
        // Head-on and at rest: no crossing.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 1.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 0.0]],
        );
        assert!(find_crossings(&f.system.agents, &CostConfig::default()).is_empty());
        let f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 0.0),
                moving(10.0, 0.0, PI, 1.0),
            ],
            &[[0.0, 20.0], [-20.0, 0.0]],
        );
        assert!(find_crossings(&f.system.agents, &CostConfig::default()).is_empty());
    }
}
