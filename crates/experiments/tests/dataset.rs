//! The `tiny` dataset end to end: generation, schema, stats, splits, resume, shards + merge, check.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_dataset::{Splits, parquet as parquet_io};
use gracht_experiments::dataset::{self, DatasetConfig, Metadata, Shard};
use std::path::Path;

fn generate(dir: &Path, cfg: &DatasetConfig, shard: Shard) -> dataset::GenerateReport {
    dataset::generate(dir, cfg, shard, &|_| {}).unwrap()
}

fn read<T: serde::de::DeserializeOwned>(p: &Path) -> T {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn tiny_dataset_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = DatasetConfig::for_preset("tiny", 7).unwrap();
    let full = tmp.path().join("full");
    let report = generate(&full, &cfg, Shard::ALL);
    assert_eq!((report.planned, report.ran, report.skipped), (5, 5, 0));
    assert!(report.finalised);

    // Schema and records.
    let recs = parquet_io::read(&full.join("trajectories.parquet")).unwrap();
    assert!(!recs.is_empty());
    let meta: Metadata = read(&full.join("metadata.json"));
    assert_eq!(meta.experiments.len(), 5);
    let total_frames: usize = meta.maps.iter().map(|m| m.frames).sum();
    assert_eq!(total_frames, recs.len());
    // Timestamps and vessel ids are unique across experiments.
    let mut keys: Vec<(u32, u64)> = recs
        .iter()
        .map(|r| (r.vessel_id, r.timestamp.to_bits()))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), recs.len());
    for r in &recs {
        assert_eq!(
            r.vessel_id / dataset::VESSEL_ID_STRIDE,
            r.experiment_id as u32
        );
    }
    let n_vessels: usize = meta.maps.iter().map(|m| m.vessels).sum();
    let mut ids: Vec<u32> = recs.iter().map(|r| r.vessel_id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), n_vessels);

    // Stats: Table III has a row per map and the outcomes add up.
    let table = dataset::stats_table(&full).unwrap();
    for m in ["prinsengracht", "open-crossing", "amstel", "**Total**"] {
        assert!(table.contains(m), "{table}");
    }
    for m in &meta.maps {
        assert_eq!(m.success + m.collision + m.deadlock, m.generated);
        assert_eq!(m.experiments, m.generated - m.excluded);
    }

    // Splits: disjoint, cover the included experiments, amstel in test only.
    let splits: Splits = read(&full.join("splits.json"));
    let mut all: Vec<u64> = splits
        .train
        .iter()
        .chain(&splits.validation)
        .chain(&splits.test)
        .copied()
        .collect();
    all.sort_unstable();
    let included: Vec<u64> = meta
        .experiments
        .iter()
        .filter(|e| e.outcome != gracht_world::OutcomeKind::Collision)
        .map(|e| e.id)
        .collect();
    assert_eq!(all, included);
    for e in meta.experiments.iter().filter(|e| e.map == "amstel") {
        assert!(splits.test.contains(&e.id));
    }
    assert_eq!(dataset::check(&full).unwrap(), Vec::<String>::new());

    // Resuming a finished dataset runs nothing; a different config is refused.
    let again = generate(&full, &cfg, Shard::ALL);
    assert_eq!((again.ran, again.skipped), (0, 5));
    let other = DatasetConfig {
        seed: 8,
        ..cfg.clone()
    };
    let e = dataset::generate(&full, &other, Shard::ALL, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("config.json") && e.contains("different configuration"),
        "{e}"
    );

    // An interrupted run: remove one experiment's summary and resume.
    std::fs::remove_file(full.join("parts/00000002.json")).unwrap();
    let resumed = generate(&full, &cfg, Shard::ALL);
    assert_eq!((resumed.ran, resumed.skipped), (1, 4));

    // Two shards, merged, give the same files as the unsharded run.
    let (a, b, merged) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("merged"),
    );
    assert!(!generate(&a, &cfg, Shard { index: 0, count: 2 }).finalised);
    let e = dataset::merge(&merged, std::slice::from_ref(&a))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing ids"), "{e}");
    generate(&b, &cfg, Shard { index: 1, count: 2 });
    let merged2 = tmp.path().join("merged2");
    dataset::merge(&merged2, &[a, b]).unwrap();
    for f in [
        "trajectories.parquet",
        "metadata.json",
        "splits.json",
        "config.json",
    ] {
        assert_eq!(
            std::fs::read(merged2.join(f)).unwrap(),
            std::fs::read(full.join(f)).unwrap(),
            "{f}"
        );
    }

    // check notices tampering.
    let mut meta2 = meta.clone();
    meta2.experiments[0].frames += 1;
    std::fs::write(
        full.join("metadata.json"),
        serde_json::to_string(&meta2).unwrap(),
    )
    .unwrap();
    let problems = dataset::check(&full).unwrap();
    assert!(
        problems.iter().any(|p| p.contains("experiment 0")),
        "{problems:?}"
    );
    std::fs::write(
        full.join("metadata.json"),
        serde_json::to_string(&meta).unwrap(),
    )
    .unwrap();
    assert!(meta.trajectories_sha256.is_some());
    assert!(meta.experiments.iter().all(|e| e.parquet_sha256.is_some()));

    // One flipped byte in the data: check, stats and the predictor's reader all say so.
    let data = full.join("trajectories.parquet");
    let good = std::fs::read(&data).unwrap();
    let mut bad = good.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x20;
    std::fs::write(&data, &bad).unwrap();
    let problems = dataset::check(&full).unwrap();
    assert!(
        problems.iter().any(|p| p.contains("hash mismatch")),
        "{problems:?}"
    );
    let e = dataset::stats_table(&full).unwrap_err().to_string();
    assert!(
        e.contains("trajectories.parquet") && e.contains("mismatch"),
        "{e}"
    );
    let e = gracht_predict::data::read_dataset(&full)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mismatch"), "{e}");
    // Truncated or deleted: stats is an error, not a table.
    std::fs::write(&data, &good[..good.len() / 3]).unwrap();
    assert!(dataset::stats_table(&full).is_err());
    std::fs::remove_file(&data).unwrap();
    assert!(dataset::stats_table(&full).is_err());
    std::fs::write(&data, &good).unwrap();
    assert_eq!(dataset::check(&full).unwrap(), Vec::<String>::new());

    // A flipped byte in a shard's part: merge refuses it, naming the part; so does finalising.
    let part = tmp.path().join("b/parts/00000001.parquet");
    let mut p = std::fs::read(&part).unwrap();
    let mid = p.len() / 2;
    p[mid] ^= 0x20;
    std::fs::write(&part, &p).unwrap();
    let e = dataset::merge(
        &tmp.path().join("merged3"),
        &[tmp.path().join("a"), tmp.path().join("b")],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("00000001.parquet") && e.contains("mismatch"),
        "{e}"
    );
    let part = full.join("parts/00000001.parquet");
    std::fs::write(&part, &p).unwrap();
    std::fs::remove_file(full.join("metadata.json")).unwrap();
    let e = dataset::generate(&full, &cfg, Shard::ALL, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("00000001.parquet") && e.contains("mismatch"),
        "{e}"
    );
}

#[test]
fn bad_requests_are_clear_errors() {
    let e = DatasetConfig::for_preset("huge", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("huge") && e.contains("small"), "{e}");
    let mut cfg = DatasetConfig::for_preset("tiny", 1).unwrap();
    cfg.selected_maps = vec!["keizersgracht".into()];
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("keizersgracht"), "{e}");
    assert!("3/2".parse::<Shard>().is_err());
    assert!("x".parse::<Shard>().is_err());
    assert_eq!(
        "1/4".parse::<Shard>().unwrap(),
        Shard { index: 1, count: 4 }
    );
}
