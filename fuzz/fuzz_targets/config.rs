//! Any bytes as a `--config` file's `[sim]`, `[planner]` and `[cost]` sections, validated.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[derive(serde::Deserialize)]
#[allow(dead_code)]
struct Sections {
    #[serde(default)]
    sim: gracht_world::SimConfig,
    #[serde(default)]
    planner: gracht_mppi::PlannerConfig,
    #[serde(default)]
    cost: gracht_mppi::CostConfig,
}

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(s) = toml::from_str::<Sections>(text)
    {
        let _ = s.sim.validate("fuzz.toml");
        let _ = s.planner.validate();
        let _ = s.cost.validate();
    }
});
