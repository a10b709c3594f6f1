//! The mixed-traffic suite (`gracht suite mixed`) on a tiny configuration: every kind of traffic
//! takes its turn, the methods sail the same experiments, the rows score the autonomous vessels
//! only, and the table has a section per kind.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_experiments::suite::{SuiteConfig, run_suite, trajectory_path};
use gracht_world::log::read_csv;
use gracht_world::traffic::VesselKind;

fn tiny() -> SuiteConfig {
    let mut c = SuiteConfig::preset("mixed").unwrap();
    c.maps = vec!["open-crossing".into()];
    c.experiments = 3;
    c.methods = vec!["ia-mppi-cvm".into(), "ia-mppi-comm".into()];
    c.planner.n_samples = 64;
    c.planner.n_steps = 30;
    c
}

#[test]
fn the_mixed_suite_sails_every_kind_of_traffic_with_every_method() {
    let cfg = tiny();
    let dir = tempfile::tempdir().unwrap();
    let report = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| run_suite(dir.path(), &cfg, &|_| {}))
        .unwrap();
    assert_eq!(report.ran, 6);
    let kinds: Vec<Option<VesselKind>> = report.rows.iter().map(|r| r.traffic).collect();
    use VesselKind::*;
    assert_eq!(
        kinds,
        [Replay, Replay, Skipper, Skipper, Stubborn, Stubborn].map(Some)
    );
    for r in &report.rows {
        // The two autonomous vessels' distances and times; four vessels sailed.
        assert_eq!((r.n_vessels, r.distance_m.len(), r.time_s.len()), (4, 2, 2));
        assert!(r.min_approach_m.is_some_and(|d| d > 0.0), "{r:?}");
    }
    // The same experiment for both methods: the same starts, the traffic sailing the same way
    // where it does not react (replayed and stubborn vessels).
    let plan = cfg.plan();
    for e in &plan {
        let log = |m: &str| read_csv(&trajectory_path(dir.path(), e, m)).unwrap();
        let (a, b) = (log("ia-mppi-cvm"), log("ia-mppi-comm"));
        let at = |l: &[gracht_world::log::TrajectoryRecord], id: u32, t: f64| {
            l.iter()
                .find(|r| r.vessel_id == id && (r.timestamp - t).abs() < 1e-9)
                .map(|r| (r.x, r.y))
        };
        assert_eq!(at(&a, 0, 0.0), at(&b, 0, 0.0));
        if cfg.traffic_kind(e.index) != Some(Skipper) {
            for t in [1.0, 5.0] {
                if let (Some(p), Some(q)) = (at(&a, 2, t), at(&b, 2, t)) {
                    assert_eq!(p, q, "{} at {t} s", e.key());
                }
            }
        }
    }
    let csv = std::fs::read_to_string(dir.path().join("runs.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",traffic,min_approach_m")
    );
    assert!(csv.contains(",replay,") && csv.contains(",stubborn,"));
    let table = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    for k in ["replay", "skipper", "stubborn"] {
        assert!(table.contains(&format!("### Among {k} traffic")), "{table}");
    }
    assert!(table.contains("| OC | IA-MPPI-CVM |"), "{table}");

    // The centralized planner cannot sail mixed traffic.
    let mut bad = cfg.clone();
    bad.methods.push("centralized".into());
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("centralized"), "{e}");
}
