//! Any bytes as a run folder's files: `summary.json`, `plans.json` and `trajectory.csv`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = gracht_world::run_folder::RunSummary::from_json(text, "summary.json");
    }
    let dir = std::env::temp_dir().join(format!("gracht-fuzz-run-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let csv = dir.join("trajectory.csv");
    let plans = dir.join("plans.json");
    if std::fs::write(&csv, data).is_ok() {
        let _ = gracht_world::log::read_csv(&csv);
    }
    if std::fs::write(&plans, data).is_ok() {
        let _ = gracht_world::run_folder::PlansFile::read(&plans);
    }
});
