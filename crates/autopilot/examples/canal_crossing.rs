//! A canal crossing planned without gracht's simulator: the boat's own loop integrates its
//! dynamics, a tracker "sees" one boat coming down the crossing canal that holds its course
//! whatever happens (it does not react), and the autopilot is told only what a boat would know.
//!
//! ```sh
//! cargo run --release -p gracht-autopilot --example canal_crossing            # K = 4500
//! cargo run --release -p gracht-autopilot --example canal_crossing -- 512     # a smaller K
//! ```

use gracht_autopilot::{Autopilot, AutopilotConfig, Command, Neighbour, Observation};
use gracht_world::{Vec2, VesselState, load_shipped};

/// How the crossing went.
#[derive(Debug)]
pub struct Crossing {
    pub arrived_s: Option<f64>,
    /// The smallest gap between the two hulls, m.
    pub min_gap_m: f64,
    pub steps: usize,
    /// Median and slowest step, ms.
    pub median_ms: f64,
    pub max_ms: f64,
    /// Steps at which the last line of defence fired.
    pub defence_steps: usize,
}

/// Sails the crossing with `samples` planner samples for at most `max_s` seconds.
pub fn sail(samples: usize, max_s: f64) -> Result<Crossing, Box<dyn std::error::Error>> {
    let map = load_shipped("prinsengracht", None)?;
    let mut config = AutopilotConfig::default();
    config.planner.n_samples = samples;
    let dt = config.planner.dt_s;
    let mut pilot = Autopilot::new(map, None, "ia-mppi-cvm", config)?;
    let params = pilot.vessel().clone();
    // West arm to east arm, through the junction.
    let mut own = VesselState::at_rest(Vec2::new(9.7, 38.6), -0.2);
    pilot.set_goal(own.position(), Vec2::new(66.1, 29.4))?;
    // Down the north arm at 1.2 m/s, through the bridge arch, across the ego's way.
    let speed = 1.2;
    let mut other = VesselState {
        vx: 0.0,
        vy: -speed,
        ..VesselState::at_rest(Vec2::new(38.0, 62.0), -std::f64::consts::FRAC_PI_2)
    };
    let mut out = Crossing {
        arrived_s: None,
        min_gap_m: f64::INFINITY,
        steps: 0,
        median_ms: 0.0,
        max_ms: 0.0,
        defence_steps: 0,
    };
    let mut times = Vec::new();
    let mut t = 0.0;
    // One observation and one command, kept: once warmed up, a step allocates nothing.
    let mut obs = Observation {
        time_s: t,
        own,
        neighbours: Vec::with_capacity(1),
    };
    let mut cmd = Command::empty();
    while t <= max_s {
        obs.time_s = t;
        obs.own = own;
        // The tracker sees the other boat while it is on the map.
        obs.neighbours.clear();
        if other.y > 0.0 {
            obs.neighbours.push(Neighbour::seen(1, other));
        }
        pilot.step_into(&obs, &mut cmd)?;
        if let Some(f) = &cmd.failure {
            return Err(format!("planner failed at {t:.1} s: {f}").into());
        }
        times.push(cmd.step_ms);
        out.defence_steps += usize::from(cmd.defence.is_some());
        if cmd.arrived {
            out.arrived_s = Some(t);
            break;
        }
        // The boat's own loop: apply the thrusts for one step.
        own = gracht_world::vessel::step(&params, &own, &cmd.thrust, dt);
        other.y += other.vy * dt;
        let gap = params
            .hull(own.position(), own.heading)
            .gap(&params.hull(other.position(), other.heading));
        out.min_gap_m = out.min_gap_m.min(gap);
        t += dt;
    }
    times.sort_by(f64::total_cmp);
    out.steps = times.len();
    out.median_ms = times.get(times.len() / 2).copied().unwrap_or(0.0);
    out.max_ms = times.last().copied().unwrap_or(0.0);
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let samples = match std::env::args().nth(1) {
        Some(k) => k
            .parse()
            .map_err(|e| format!("the sample count `{k}`: {e}"))?,
        None => 4500,
    };
    let c = sail(samples, 120.0)?;
    match c.arrived_s {
        Some(t) => println!("arrived after {t:.1} s"),
        None => println!("did not arrive within 120 s"),
    }
    println!(
        "closest gap between the hulls {:.2} m; {} steps, {:.1} ms median, {:.1} ms slowest; the last line of defence fired at {} steps",
        c.min_gap_m, c.steps, c.median_ms, c.max_ms, c.defence_steps
    );
    Ok(())
}
