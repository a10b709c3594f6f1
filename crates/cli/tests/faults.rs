//! Fault injection (issue 14): a write that fails as on a full disk (`GRACHT_FAULT_WRITE`, see
//! `gracht_world::files::injected_fault`) at each output of `run`, `animate`, `view`, `dataset
//! generate`, `dataset merge`, `suite` and `predictor train` is an error (exit 2) that leaves the
//! earlier outputs as they were and no temporary file behind; the interrupted dataset, suite and
//! training resume to completion.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gracht(args: &[&str], fault: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gracht"));
    c.args(args);
    match fault {
        Some(f) => c.env("GRACHT_FAULT_WRITE", f),
        None => c.env_remove("GRACHT_FAULT_WRITE"),
    };
    c.output().expect("the gracht binary runs")
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.clone(), std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn no_temporaries(dir: &Path) {
    for p in snapshot(dir).keys() {
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(
            !name.ends_with(".tmp") && !name.contains(".partial"),
            "left behind: {}",
            p.display()
        );
    }
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".partial"), "left behind: {name}");
    }
}

fn failed(o: &Output, what: &str) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("no space left"), "{what}: {e}");
}

#[test]
fn a_failed_write_at_any_output_loses_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let run_dir = root.join("run");
    let run_args = |out: &Path| {
        vec![
            "run".to_string(),
            "--map".into(),
            "open-crossing".into(),
            "--vessels".into(),
            "2".into(),
            "--regions".into(),
            "low".into(),
            "--samples".into(),
            "48".into(),
            "--steps".into(),
            "20".into(),
            "--out".into(),
            out.display().to_string(),
            "--force".into(),
            "--quiet".into(),
        ]
    };
    let args = run_args(&run_dir);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = gracht(&argv, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(root);

    // run: each of its outputs fails in turn; the old run stays whole.
    for f in [
        "config.toml",
        "trajectory.csv",
        "plans.json",
        "summary.json",
        "run.png",
        "run.html",
    ] {
        failed(&gracht(&argv, Some(f)), f);
        assert_eq!(
            snapshot(root),
            before,
            "run with {f} failing changed the outputs"
        );
        no_temporaries(root);
    }

    // animate and view: the existing picture files stay as they were.
    let gif = root.join("keep.gif");
    let html = root.join("keep.html");
    let (g, h) = (gif.display().to_string(), html.display().to_string());
    let r = run_dir.display().to_string();
    let anim = ["animate", &r, "--out", &g, "--width", "200", "--speed", "8"];
    let view = ["view", &r, "--out", &h];
    assert!(gracht(&anim, None).status.success());
    assert!(gracht(&view, None).status.success());
    let before = snapshot(root);
    failed(&gracht(&anim, Some("keep.gif")), "animate");
    failed(&gracht(&view, Some("keep.html")), "view");
    assert_eq!(snapshot(root), before);
    no_temporaries(root);

    // dataset generate: a part that cannot be written stops the run with nothing half-written;
    // the resumed run completes.
    let ds = root.join("ds");
    let d = ds.display().to_string();
    let generate = [
        "dataset",
        "generate",
        "--preset",
        "tiny",
        "--maps",
        "open-crossing",
        "--out",
        &d,
        "--quiet",
    ];
    failed(&gracht(&generate, Some("00000003.parquet")), "dataset part");
    no_temporaries(&ds);
    failed(
        &gracht(&generate, Some("trajectories.parquet")),
        "dataset finalising",
    );
    no_temporaries(&ds);
    assert!(!ds.join("metadata.json").exists());
    let o = gracht(&generate, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(ds.join("metadata.json").exists());

    // dataset merge: the joined file cannot be written; merged again, it completes.
    let mut shards = Vec::new();
    for i in 0..2 {
        let sh = root.join(format!("shard{i}"));
        let (sd, spec) = (sh.display().to_string(), format!("{i}/2"));
        let o = gracht(
            &[
                "dataset",
                "generate",
                "--preset",
                "tiny",
                "--maps",
                "open-crossing",
                "--shard",
                &spec,
                "--out",
                &sd,
                "--quiet",
            ],
            None,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        shards.push(sd);
    }
    let merged = root.join("merged");
    let m = merged.display().to_string();
    let merge = ["dataset", "merge", "--out", &m, &shards[0], &shards[1]];
    failed(&gracht(&merge, Some("trajectories.parquet")), "merge");
    no_temporaries(&merged);
    assert!(!merged.join("metadata.json").exists());
    let o = gracht(&merge, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(merged.join("metadata.json").exists());

    // suite: runs.csv cannot be written; resumed, the suite completes.
    let cfg = root.join("small.toml");
    std::fs::write(
        &cfg,
        "n_vessels = 2\n[planner]\nn_samples = 48\nn_steps = 20\n",
    )
    .unwrap();
    let s = root.join("suite");
    let (sd, c) = (s.display().to_string(), cfg.display().to_string());
    let suite = [
        "suite",
        "decoupled",
        "--methods",
        "ia-mppi-cvm",
        "--maps",
        "open-crossing",
        "--experiments",
        "1",
        "--config",
        &c,
        "--out",
        &sd,
        "--quiet",
    ];
    failed(&gracht(&suite, Some("runs.csv")), "suite");
    no_temporaries(&s);
    let o = gracht(&suite, None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(s.join("table.md").exists());
}

/// `predictor train`: each of its outputs failing in turn is an error naming the full disk that
/// leaves no temporary file; the same command then resumes to a complete model whose files match
/// their checksums.
#[test]
fn a_failed_write_in_training_leaves_a_folder_that_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    let d = ds.display().to_string();
    let o = gracht(
        &[
            "dataset", "generate", "--preset", "tiny", "--quiet", "--out", &d,
        ],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "config.json",
        "normalisation.json",
        "encoder.safetensors",
        "model.safetensors",
        "SHA256SUMS",
        "curve.csv",
        "validation.csv",
        "state.json",
    ] {
        let model = tmp.path().join(format!("model-{f}"));
        let m = model.display().to_string();
        let train = [
            "predictor",
            "train",
            "--data",
            &d,
            "--out",
            &m,
            "--smoke",
            "--max-steps",
            "4",
            "--validation-split",
            "test",
            "--quiet",
        ];
        failed(&gracht(&train, Some(f)), f);
        if model.exists() {
            no_temporaries(&model);
        }
        let o = gracht(&train, None);
        assert!(
            o.status.success(),
            "{f}, resumed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        no_temporaries(&model);
        let o = gracht(
            &[
                "predictor",
                "eval",
                "--model",
                &m,
                "--data",
                &format!("{d}/trajectories.parquet"),
                "--map",
                "open-crossing",
                "--out",
                &format!("{m}-eval"),
            ],
            None,
        );
        assert!(
            o.status.success(),
            "{f}, the resumed model: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
