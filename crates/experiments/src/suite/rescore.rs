//! Recounting rule violations of finished rows from their trajectory logs.

use super::*;
use crate::error::ExperimentError;
use crate::metrics::RuleMonitor;
use gracht_world::files::write_atomic;
use gracht_world::log::TrajectoryRecord;
use gracht_world::{AgentId, VesselState};

/// Rule violations of a recorded episode, from its trajectory log: the records of every instant
/// after the start (what [`run_method`] observes), fed to a fresh [`RuleMonitor`].
pub fn rescore_rules(records: &[TrajectoryRecord]) -> RuleMonitor {
    let mut m = RuleMonitor::default();
    let t0 = records.first().map(|r| r.timestamp);
    let mut frame: Vec<(AgentId, VesselState)> = Vec::new();
    let mut t = None;
    for r in records {
        if Some(r.timestamp) == t0 {
            continue;
        }
        if t != Some(r.timestamp) && !frame.is_empty() {
            m.observe(&frame);
            frame.clear();
        }
        t = Some(r.timestamp);
        frame.push((r.vessel_id, r.state()));
    }
    if !frame.is_empty() {
        m.observe(&frame);
    }
    m.finish();
    m
}

/// Recounts the rule violations of every finished row of the selection from its trajectory log
/// (after a change to the definitions in [`crate::metrics`]), rewrites the rows, `runs.csv` and
/// `table.md`, and returns the rows.
pub fn rescore(dir: &Path, cfg: &SuiteConfig) -> Result<Vec<RunRow>, ExperimentError> {
    let plan = cfg.plan();
    for e in &plan {
        for m in &cfg.methods {
            let path = row_path(dir, e, m);
            if !path.exists() {
                continue;
            }
            let text =
                std::fs::read_to_string(&path).map_err(|err| ExperimentError::io(&path, err))?;
            let mut row: RunRow = serde_json::from_str(&text)
                .map_err(|err| ExperimentError::dataset(&path, err.to_string()))?;
            let log = trajectory_path(dir, e, m);
            let records = gracht_world::log::read_csv(&log)?;
            let rules = rescore_rules(&records);
            row.head_on_violations = rules.head_on_count();
            row.crossing_violations = rules.crossing_count();
            let json = serde_json::to_string_pretty(&row).unwrap_or_default();
            write_atomic(&path, json.as_bytes())?;
        }
    }
    let rows = load_rows(dir, cfg)?;
    write_csv(dir, &rows)?;
    write_atomic(&dir.join("table.md"), table_markdown(cfg, &rows).as_bytes())?;
    Ok(rows)
}
