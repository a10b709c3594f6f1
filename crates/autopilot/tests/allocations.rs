//! How much one `Autopilot::step_into` allocates once warmed up, counted by a global allocator
//! that counts (this test binary only): nothing, with constant-velocity forecasts and
//! communicated goals; with the learned predictor only its network's forward pass allocates.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(unsafe_code)]

use gracht_autopilot::{Autopilot, AutopilotConfig, Command, Neighbour, Observation};
use gracht_mppi::PlannerConfig;
use gracht_world::{Map, Vec2, VesselParams, VesselState, test_maps};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// This thread's allocations and bytes: the tests of this binary run side by side, and the
    /// planner runs on the calling thread (`n_threads = 1`).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn count(bytes: usize) {
    // `try_with`: nothing to count while the thread's locals are torn down.
    let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
    let _ = BYTES.try_with(|b| b.set(b.get() + bytes));
}

fn counted() -> (usize, usize) {
    (ALLOCATIONS.with(Cell::get), BYTES.with(Cell::get))
}

// SAFETY: every call is passed on to the system allocator unchanged; only counters are added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above, i.e. from the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations and bytes of `measured` calls of `step_into` after `warm` steps of warm-up:
/// the ego sailing east along the straight canal, a vessel coming the other way off its line.
fn allocations(method: &str, warm: usize, measured: usize) -> (usize, usize) {
    let map = Map::from_toml_str(test_maps::STRAIGHT_CANAL, "straight.toml", Some(0.2)).unwrap();
    let config = AutopilotConfig {
        planner: PlannerConfig {
            n_samples: 256,
            n_steps: 40,
            n_threads: 1,
            ..PlannerConfig::default()
        },
        ..AutopilotConfig::default()
    };
    let params = VesselParams::preset("roboat-full").unwrap();
    let mut pilot = Autopilot::new(map, Some(params), method, config).unwrap();
    pilot
        .set_goal(Vec2::new(12.0, 20.0), Vec2::new(100.0, 20.0))
        .unwrap();
    let mut own = VesselState::at_rest(Vec2::new(12.0, 20.0), 0.0);
    let mut other = VesselState {
        vx: -1.0,
        ..VesselState::at_rest(Vec2::new(60.0, 20.5), std::f64::consts::PI)
    };
    let mut obs = Observation {
        time_s: 0.0,
        own,
        neighbours: vec![Neighbour::seen(1, other)],
    };
    let mut command = Command::empty();
    let (mut n, mut bytes) = (0, 0);
    for k in 0..warm + measured {
        obs.time_s = k as f64 * 0.1;
        obs.own = own;
        obs.neighbours[0].state = other;
        let (a0, b0) = counted();
        pilot.step_into(&obs, &mut command).unwrap();
        let (a1, b1) = counted();
        if k >= warm {
            n += a1 - a0;
            bytes += b1 - b0;
        }
        assert!(command.failure.is_none(), "{:?}", command.failure);
        own = gracht_world::vessel::step(pilot.vessel(), &own, &command.thrust, 0.1);
        other.x += other.vx * 0.1;
    }
    (n, bytes)
}

#[test]
fn a_warmed_up_step_allocates_nothing() {
    // A step allocated 77 times (46 kB) when the count was first taken (K = 256, T = 40, one
    // neighbour, one thread), 54 once the planner kept its sample list, noise scales, start
    // states and warm starts between calls, and nothing since every buffer of the planner, the
    // navigator and the autopilot is kept (`Planner::plan_into`, `Navigator::step_scene_into`,
    // `Autopilot::step_into`).
    for method in [
        "ia-mppi-cvm",
        "ia-mppi-comm",
        "ia-mppi-joint-cvm",
        "mppi-cvm",
    ] {
        let (n, bytes) = allocations(method, 80, 40);
        println!("{method}: {n} allocations ({bytes} bytes) in 40 steps after warm-up");
        assert_eq!(
            n, 0,
            "{method}: {n} allocations ({bytes} bytes) in 40 steps"
        );
    }
}

#[test]
fn with_the_learned_predictor_only_its_embedding_cache_grows() {
    // The learned predictor embeds each map cell a vessel enters once (every 0.4–0.5 s here) and
    // keeps it: the cache's buffers grow by doubling, so a few allocations in many steps (a
    // forecast allocated 194 times per step before its buffers were kept, 42 on a cache miss
    // before the cache kept its embeddings in one buffer per map).
    let (n, bytes) = allocations("ia-mppi-lbm", 80, LBM_STEPS);
    println!("ia-mppi-lbm: {n} allocations ({bytes} bytes) in {LBM_STEPS} steps after warm-up");
    assert!(
        n <= LBM_ALLOCATIONS,
        "{n} allocations ({bytes} bytes) in {LBM_STEPS} steps"
    );
}

/// Steps of the learned predictor's count, and the most allocations in them (measured).
const LBM_STEPS: usize = 200;
const LBM_ALLOCATIONS: usize = 3;
