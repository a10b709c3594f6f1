//! Property test over the Parquet reader: a valid dataset file with bytes flipped, cut or
//! appended, or random bytes, is read as records or refused with an error — never a panic.
//! Bounded case count for CI; longer: `PROPTEST_CASES=5000 cargo test --test parquet_never_panics`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_world::log::TrajectoryRecord;
use proptest::prelude::*;

fn records() -> Vec<TrajectoryRecord> {
    (0..50)
        .map(|k| TrajectoryRecord {
            timestamp: k as f64 * 0.1,
            vessel_id: (k % 3) as u32,
            x: k as f64,
            y: 2.0,
            vx: 1.0,
            vy: 0.0,
            map: "prinsengracht".into(),
            experiment_id: 0,
            heading: 0.0,
            yaw_rate: 0.0,
            goal_x: 10.0,
            goal_y: 2.0,
        })
        .collect()
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn corrupted_parquet_is_an_error_not_a_panic(
        flips in proptest::collection::vec((any::<usize>(), 1u8..=255), 0..8),
        cut in proptest::option::of(any::<usize>()),
        tail in proptest::collection::vec(any::<u8>(), 0..16),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        gracht_dataset::parquet::write(&p, &records()).unwrap();
        let mut b = std::fs::read(&p).unwrap();
        for (i, x) in &flips {
            let n = b.len();
            b[i % n] ^= x;
        }
        if let Some(c) = cut {
            let n = b.len();
            b.truncate(c % n);
        }
        b.extend_from_slice(&tail);
        std::fs::write(&p, &b).unwrap();
        let _ = gracht_dataset::parquet::read(&p);
    }

    #[test]
    fn random_bytes_are_no_dataset(b in proptest::collection::vec(any::<u8>(), 0..600)) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        std::fs::write(&p, &b).unwrap();
        prop_assert!(gracht_dataset::parquet::read(&p).is_err());
    }
}
