//! The planner computes, bit for bit, what it computed before the speed work of issue 13: every
//! input, trajectory and cost of consecutive plans (warm starts included) on the Prinsengracht
//! junction fixture — centralized for one to four vessels and decoupled — hashes to the value
//! recorded when the test was written (with the code of f135560), which the code from before
//! issue 13 (f550182) also gives: this test, run on that commit, passes. A speed change that
//! alters one bit of one plan fails here.
//!
//! The block size only splits the work: plans are the same for any multiple of 64 lanes (tested
//! below), so it may be chosen for speed.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_mppi::{CostConfig, MovingObstacle, Plan, Planner, PlannerConfig, fixtures};
use gracht_world::{VesselParams, load_shipped};

/// FNV-1a over the bits of everything a plan says.
fn hash(plans: &[Plan]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in plans {
        assert!(p.failure.is_none(), "{:?}", p.failure);
        eat(p.total_cost.to_bits());
        eat(p.min_sample_cost.to_bits());
        eat(p.effective_samples.to_bits());
        for a in &p.agents {
            for u in &a.inputs {
                u.iter().for_each(|x| eat(x.to_bits()));
            }
            for s in &a.trajectory {
                [s.x, s.y, s.heading, s.vx, s.vy, s.yaw_rate]
                    .iter()
                    .for_each(|x| eat(x.to_bits()));
            }
        }
        p.costs.iter().for_each(|c| eat(c.value.to_bits()));
    }
    h
}

/// Four consecutive plans of the fixture with `n` vessels (decoupled: the first vessel among the
/// others held at their start states).
fn plans(n: usize, decoupled: bool, block_size: usize, n_steps: usize) -> Vec<Plan> {
    let map = load_shipped("prinsengracht", None).unwrap();
    let params = VesselParams::preset("roboat-full").unwrap();
    let cfg = PlannerConfig {
        n_samples: 700,
        n_steps,
        n_threads: 1,
        seed: 5,
        block_size,
        ..PlannerConfig::default()
    };
    // The bits were recorded before a stand-on vessel counted a fixed give-way vessel only 4 s
    // ahead (`stand_on_react_s`, 2026-12-24): the decoupled cases have such a pair.
    let cost = CostConfig {
        stand_on_react_s: 0.0,
        ..CostConfig::default()
    };
    let mut planner = Planner::for_map(cfg, cost, &params, &map).unwrap();
    let agents = fixtures::pg_junction(n);
    (0..4)
        .map(|_| {
            if decoupled {
                let obstacles: Vec<MovingObstacle> = agents[1..]
                    .iter()
                    .map(|a| MovingObstacle {
                        id: a.id,
                        states: vec![a.state; n_steps + 1],
                        class: Default::default(),
                        goal: a.goal,
                    })
                    .collect();
                planner.plan_among(&agents[0], &obstacles)
            } else {
                planner.plan(&agents)
            }
        })
        .collect()
}

#[test]
fn plans_are_the_bits_recorded_before_the_speed_work() {
    let cases = [
        (1, false, 60),
        (2, false, 60),
        (3, false, 60),
        (4, false, 60),
        (4, true, 60),
        (2, false, 100),
        (4, false, 100),
        (4, true, 100),
    ];
    let got: Vec<(usize, bool, usize, u64)> = cases
        .iter()
        .map(|&(n, d, t)| (n, d, t, hash(&plans(n, d, 64, t))))
        .collect();
    let want = [
        (1, false, 60, 0xc93482ac5c85eef5),
        (2, false, 60, 0x60cc6c123e376f2f),
        (3, false, 60, 0xdd973650ce754ac5),
        (4, false, 60, 0xb4be3aed0dbf91c7),
        (4, true, 60, 0xac413c95899b4d2a),
        (2, false, 100, 0x4084c7254850a0a8),
        (4, false, 100, 0x8c2ab71858c0fa6c),
        (4, true, 100, 0xaf962fa8d9bd768c),
    ];
    assert_eq!(
        got, want,
        "(vessels, decoupled, horizon, hash of the plans)"
    );
}

/// Block sizes from 64 up plan the same bits: the blocks are multiples of
/// [`gracht_mppi::costs::LANE_GROUP`] (`PlannerConfig::block_lanes`; the horizon of 100 steps is
/// where a block-wide gap decision would show).
#[test]
fn the_block_size_does_not_change_the_plans() {
    for (n, d) in [(2, false), (3, false), (4, true)] {
        let base = hash(&plans(n, d, 64, 100));
        for b in [100, 128, 192, 256, 384, 512] {
            assert_eq!(
                hash(&plans(n, d, b, 100)),
                base,
                "{n} vessels, decoupled {d}, block {b}"
            );
        }
    }
}
