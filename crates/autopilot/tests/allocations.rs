//! How much one `Autopilot::step` allocates once warmed up, counted by a global allocator that
//! counts (this test binary only). The bar of a step that allocates nothing is not met yet: the
//! count is printed and held to its last value, so that it can only go down.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(unsafe_code)]

use gracht_autopilot::{Autopilot, AutopilotConfig, Neighbour, Observation};
use gracht_mppi::PlannerConfig;
use gracht_world::{Map, Vec2, VesselParams, VesselState, test_maps};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to the system allocator unchanged; only counters are added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above, i.e. from the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size, Ordering::Relaxed);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn allocations_per_step_after_warm_up() {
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
    let mut pilot = Autopilot::new(map, Some(params), "ia-mppi-cvm", config).unwrap();
    pilot
        .set_goal(Vec2::new(12.0, 20.0), Vec2::new(100.0, 20.0))
        .unwrap();
    let mut own = VesselState::at_rest(Vec2::new(12.0, 20.0), 0.0);
    let mut other = VesselState {
        vx: -1.0,
        ..VesselState::at_rest(Vec2::new(60.0, 20.5), std::f64::consts::PI)
    };
    let (warm, measured) = (80, 40);
    let (mut count, mut bytes) = (0, 0);
    for k in 0..warm + measured {
        let obs = Observation {
            time_s: k as f64 * 0.1,
            own,
            neighbours: vec![Neighbour::seen(1, other)],
        };
        let (a0, b0) = (
            ALLOCATIONS.load(Ordering::Relaxed),
            BYTES.load(Ordering::Relaxed),
        );
        let cmd = pilot.step(&obs).unwrap();
        if k >= warm {
            count += ALLOCATIONS.load(Ordering::Relaxed) - a0;
            bytes += BYTES.load(Ordering::Relaxed) - b0;
        }
        own = gracht_world::vessel::step(pilot.vessel(), &own, &cmd.thrust, 0.1);
        other.x += other.vx * 0.1;
    }
    let (per_step, bytes_per_step) = (count / measured, bytes / measured);
    println!(
        "after {warm} steps of warm-up: {per_step} allocations, {bytes_per_step} bytes per step"
    );
    // A step allocated 77 times (46 kB) when this was written (K = 256, T = 40, one neighbour,
    // one thread), 54 (37 kB) once the planner kept its update's sample list, noise scales,
    // start states and warm-start sequences between calls. What is left: the plan's trajectories
    // and the command's copies of them, the scene and the histories the predictor reads, the
    // planner's per-call system (agents, pairs, encounters). The bar is zero.
    assert!(
        per_step <= 54,
        "{per_step} allocations per step (54 at the last count)"
    );
}
