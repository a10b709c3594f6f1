//! Deciding the encounters at the start of a horizon: crossings (COLREG rule 15 as used by
//! IA-MPPI) and head-on encounters (rule 14).
//!
//! Ordered pair (i, j) is a crossing in which i gives way when, from the states at t0:
//! - j moves faster than `rule_min_speed_mps` (a vessel at rest has no course to stand on). i may
//!   be slow or at rest: it still has to keep out of j's way when it moves, and if slowing down
//!   below the threshold dissolved the encounter, stopping would be the cheapest escape from the
//!   rule and the vessel would start again into the same encounter (HG-000);
//! - they are within `2 · crossing_radius_m` and closing (`(p_j − p_i)·(v_j − v_i) < 0`);
//! - their headings are neither head-on (angle ≥ `head_on_angle_deg`) nor nearly parallel
//!   (angle < 22.5°, overtaking or sailing together);
//! - j is on i's starboard side (`ĥ_i × (p_j − p_i) < 0`) and forward of 22.5° abaft i's beam
//!   (`ĥ_i·(p_j − p_i) > −sin 22.5° · ‖p_j − p_i‖`).
//!
//! The relation is fixed for the whole horizon and the same for every sample: the reference
//! implementation's per-sample mixing of initial and current headings switched it off exactly when
//! the give-way vessel turned to starboard.
//!
//! Priority cycles are broken by vessel id: where a crossing is part of a cycle of give-way
//! relations (at a four-way junction each vessel can have the next on its starboard side, and two
//! vessels can have each other there), it is kept only if the stand-on vessel has the lower id. A
//! vessel is then never both give-way and stand-on around a cycle, which left every vessel
//! yielding to another and nobody keeping its course. The id is known to every planner, so the
//! decentralized planners agree on the order (a tie-break by anything they estimate might not).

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
            if i == j || speed(b) < vmin {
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
    break_cycles(agents, out)
}

/// Drops the crossings of priority cycles whose stand-on vessel has the higher id. What is left
/// has no cycle: a cycle of kept crossings would consist of crossings on cycles of the input, each
/// going to a lower id.
fn break_cycles(agents: &[AgentInfo], crossings: Vec<Crossing>) -> Vec<Crossing> {
    let n = agents.len();
    if crossings.len() < 2 {
        return crossings;
    }
    // reach[a · n + b]: a gives way to b, directly or through others (transitive closure).
    let mut reach = vec![false; n * n];
    for c in &crossings {
        reach[c.give_way * n + c.stand_on] = true;
    }
    for k in 0..n {
        for a in 0..n {
            if reach[a * n + k] {
                for b in 0..n {
                    reach[a * n + b] |= reach[k * n + b];
                }
            }
        }
    }
    crossings
        .into_iter()
        .filter(|c| {
            let on_cycle = reach[c.stand_on * n + c.give_way];
            !on_cycle || agents[c.stand_on].id < agents[c.give_way].id
        })
        .collect()
}

/// For every unordered pair of `pairs`: whether the two vessels are in a head-on encounter at t0 —
/// both faster than `rule_min_speed_mps`, headings at least `head_on_angle_deg` apart, within
/// `2 · head_on_radius_m` and not yet past each other (one ahead of the other). The head-on
/// term then holds them to the rule for the whole horizon, whatever their headings and speeds in
/// a sample: the violation metric judges an encounter when the other vessel comes abeam, however
/// the vessels turned or slowed by then, and a term that switched off when a sample turned
/// across the other's bow or slowed below the threshold made exactly those the cheapest escape.
/// All false unless `head_on_from_t0` is set (see its documentation for why it is off).
pub fn find_head_on(agents: &[AgentInfo], pairs: &[(usize, usize)], cfg: &CostConfig) -> Vec<bool> {
    let mut out = Vec::new();
    find_head_on_into(agents, pairs, cfg, &mut out);
    out
}

/// [`find_head_on`] into `out` (its buffer reused).
pub fn find_head_on_into(
    agents: &[AgentInfo],
    pairs: &[(usize, usize)],
    cfg: &CostConfig,
    out: &mut Vec<bool>,
) {
    let vmin = cfg.rule_min_speed_mps as f32;
    let range = 2.0 * cfg.head_on_radius_m as f32;
    let cos_max = (cfg.head_on_angle_deg as f32).to_radians().cos();
    let speed = |a: &AgentInfo| a.start_velocity[0].hypot(a.start_velocity[1]);
    out.clear();
    out.extend(pairs.iter().map(|&(i, j)| {
        let (a, b) = (&agents[i], &agents[j]);
        let (rx, ry) = (b.start[0] - a.start[0], b.start[1] - a.start[1]);
        let [hx, hy] = a.start_heading;
        let [gx, gy] = b.start_heading;
        let ahead = hx * rx + hy * ry > 0.0 || gx * rx + gy * ry < 0.0;
        cfg.head_on_from_t0
            && speed(a) >= vmin
            && speed(b) >= vmin
            && hx * gx + hy * gy <= cos_max
            && rx.hypot(ry) < range
            && ahead
    }));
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
        // Head-on: no crossing.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 1.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 0.0]],
        );
        assert!(find_crossings(&f.system.agents, &CostConfig::default()).is_empty());
        // The stand-on vessel at rest has no course: no crossing.
        let f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 1.0),
                moving(10.0, 0.0, PI, 0.0),
            ],
            &[[0.0, 20.0], [-20.0, 0.0]],
        );
        assert!(find_crossings(&f.system.agents, &CostConfig::default()).is_empty());
        // The give-way vessel at rest still gives way (slowing down is no escape from the rule).
        let f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 0.0),
                moving(10.0, 0.0, PI, 1.0),
            ],
            &[[0.0, 20.0], [-20.0, 0.0]],
        );
        assert_eq!(
            find_crossings(&f.system.agents, &CostConfig::default()),
            vec![Crossing {
                give_way: 0,
                stand_on: 1
            }]
        );
    }

    #[test]
    fn a_four_way_priority_cycle_is_broken_by_id() {
        // Four vessels 10 m out on the arms of a junction, each heading for the centre: each has
        // the next (counter-clockwise) on its starboard bow, a cycle 0 → 3 → 2 → 1 → 0.
        let f = Fixture::new(
            &[
                moving(0.0, -10.0, PI / 2.0, 1.0),
                moving(-10.0, 0.0, 0.0, 1.0),
                moving(0.0, 10.0, -PI / 2.0, 1.0),
                moving(10.0, 0.0, PI, 1.0),
            ],
            &[[0.0, 20.0], [20.0, 0.0], [0.0, -20.0], [-20.0, 0.0]],
        );
        let c = find_crossings(&f.system.agents, &CostConfig::default());
        // Without the tie-break every vessel gives way to one and stands on for another.
        assert_eq!(c.len(), 3, "{c:?}");
        for x in &c {
            assert!(x.stand_on < x.give_way, "{x:?}");
        }
        // No vessel is both give-way and stand-on in a cycle: the relation is acyclic.
        let gives: Vec<usize> = c.iter().map(|x| x.give_way).collect();
        let stands: Vec<usize> = c.iter().map(|x| x.stand_on).collect();
        assert!(stands.contains(&0) && !gives.contains(&0), "{c:?}");
    }

    #[test]
    fn head_on_encounters_are_decided_at_t0() {
        let cfg = CostConfig {
            head_on_from_t0: true,
            ..CostConfig::default()
        };
        // Off by default.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 2.0]],
        );
        assert_eq!(
            find_head_on(&f.system.agents, &[(0, 1)], &CostConfig::default()),
            vec![false]
        );
        let pairs = [(0, 1)];
        // Oncoming, 20 m apart: an encounter.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 2.0]],
        );
        assert_eq!(find_head_on(&f.system.agents, &pairs, &cfg), vec![true]);
        // Already past each other, or one of them at rest, or crossing at 90°: none.
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(-5.0, 2.0, PI, 1.0)],
            &[[30.0, 0.0], [-20.0, 2.0]],
        );
        assert_eq!(find_head_on(&f.system.agents, &pairs, &cfg), vec![false]);
        let f = Fixture::new(
            &[moving(0.0, 0.0, 0.0, 1.0), moving(20.0, 2.0, PI, 0.1)],
            &[[30.0, 0.0], [-20.0, 2.0]],
        );
        assert_eq!(find_head_on(&f.system.agents, &pairs, &cfg), vec![false]);
        let f = Fixture::new(
            &[
                moving(0.0, 0.0, 0.0, 1.0),
                moving(10.0, -5.0, PI / 2.0, 1.0),
            ],
            &[[30.0, 0.0], [10.0, 20.0]],
        );
        assert_eq!(find_head_on(&f.system.agents, &pairs, &cfg), vec![false]);
    }
}
