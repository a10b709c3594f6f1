//! The ROS 2 side end to end, against independent tools: the node with Cyclone DDS (Python)
//! as its ROS 2 peer, the closed loop of `gracht ros2 sim` and `gracht ros2 node` as two
//! processes over DDS, and `gracht export mcap` read back with Python's `mcap` and `rosbags`.
//! Every DDS test runs in a network namespace of its own with only the loopback interface: no
//! packet leaves the machine. Without the Python tools or the namespace the tests say they
//! skipped (`.ci/run` installs the tools and requires them).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../../ros/tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::process::{Command, Output};

fn gracht(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(args)
        .output()
        .expect("the gracht binary runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const TINY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");

/// `roundtrip.py` against the node of `planner` settings; `late`: the deadline no plan meets.
fn roundtrip(planner: &str, late: bool) {
    let Some(python) = common::python_with(&["cyclonedds"]) else {
        return;
    };
    if !common::can_isolate() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("vessel0.toml");
    let deadline = if late { "deadline_ms = 0.5\n" } else { "" };
    std::fs::write(
        &config,
        format!(
            "name = \"vessel0\"\nmap = \"prinsengracht\"\nmethod = \"ia-mppi-cvm\"\n{deadline}\
             [[neighbours]]\nname = \"vessel1\"\n[planner]\n{planner}"
        ),
    )
    .unwrap();
    let log = dir.path().join("node.log");
    let mut argv: Vec<String> = vec![
        python.display().to_string(),
        common::script("roundtrip.py").display().to_string(),
        env!("CARGO_BIN_EXE_gracht").into(),
        config.display().to_string(),
        log.display().to_string(),
    ];
    if late {
        argv.push("late".into());
    }
    let o = common::isolated(&argv, 90);
    let node_log = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(o.status.success(), "{}\nnode:\n{node_log}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
    assert!(
        summary["moving_thrusts"].as_u64().unwrap() >= 15,
        "{summary}"
    );
    assert!(
        summary["zero_thrusts_after_stale"].as_u64().unwrap() >= 3,
        "{summary}"
    );
    // The node reports what it did when it is stopped (SIGTERM).
    assert!(node_log.contains(" ticks: "), "{node_log}");
    if late {
        assert!(
            summary["late_statuses"].as_u64().unwrap() >= 10,
            "{summary}"
        );
    }
}

#[test]
fn the_node_talks_to_cyclone_dds() {
    roundtrip("n_samples = 256\nn_steps = 60\n", false);
}

#[test]
fn a_late_plan_sends_the_previous_plans_continuation() {
    // K = 4500, T = 100 on one thread never meets a deadline of 0.5 ms.
    roundtrip("n_threads = 1\n", true);
}

#[test]
fn sim_and_node_sail_the_readme_encounter_as_two_processes() {
    if !common::can_isolate() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let configs = d.join("nodes");
    let out = d.join("sim");
    let mcap = d.join("sim.mcap");
    // The README's encounter (four vessels at the Prinsengracht crossing, seed 1), the tiny
    // planner: vessel 0 is a ROS node of its own, the simulator plans the other three.
    let common_args = format!(
        "--map prinsengracht --vessels 4 --regions high --seed 1 --method ia-mppi-lbm --config {TINY}"
    );
    let gracht_bin = env!("CARGO_BIN_EXE_gracht");
    let script = format!(
        "{gracht_bin} ros2 sim {common_args} --external 0 --write-node-configs {c} --out {o} --mcap {m} --connect 60 > {d}/sim.log 2>&1 & SIM=$!; \
         while [ ! -f {c}/vessel0.toml ]; do sleep 0.1; done; \
         {gracht_bin} ros2 node --config {c}/vessel0.toml > {d}/node.log 2>&1 & NODE=$!; \
         wait $SIM; RC=$?; kill $NODE; wait $NODE; exit $RC",
        c = configs.display(),
        o = out.display(),
        m = mcap.display(),
        d = d.display(),
    );
    let o = common::isolated(&["sh".into(), "-c".into(), script], 600);
    let sim_log = std::fs::read_to_string(d.join("sim.log")).unwrap_or_default();
    let node_log = std::fs::read_to_string(d.join("node.log")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\nsim:\n{sim_log}\nnode:\n{node_log}",
        text(&o)
    );
    let outcome: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("outcome.json")).unwrap()).unwrap();
    assert_eq!(
        outcome["outcome"], "success",
        "{outcome}\nnode:\n{node_log}"
    );
    assert_eq!(outcome["vessels"][0]["node"], true);
    assert!(
        outcome["vessels"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v["status"] == "arrived")
    );
    assert!(mcap.exists());
    // The in-process episode of the same encounter has the same outcome.
    let run = d.join("run");
    let args: Vec<String> = format!("run {common_args} --out {} --quiet", run.display())
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let r = Command::new(gracht_bin).args(&args).output().unwrap();
    assert!(r.status.success(), "{}", text(&r));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["outcome_label"], outcome["outcome"]);
}

#[test]
fn an_mcap_export_reads_back_as_the_trajectory() {
    let Some(python) = common::python_with(&["mcap", "rosbags"]) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let o = gracht(&[
        "run",
        "--map",
        "open-crossing",
        "--vessels",
        "2",
        "--regions",
        "low",
        "--seed",
        "3",
        "--method",
        "ia-mppi-cvm",
        "--out",
        run.to_str().unwrap(),
        "--config",
        TINY,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mcap = dir.path().join("run.mcap");
    let o = gracht(&[
        "export",
        "mcap",
        run.to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let check = Command::new(&python)
        .arg(common::script("check_mcap.py"))
        .arg(&mcap)
        .arg(run.join("trajectory.csv"))
        .output()
        .unwrap();
    assert!(check.status.success(), "{}", text(&check));
    let summary: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&check.stdout).trim()).unwrap();
    assert!(
        summary["odometry_checked"].as_u64().unwrap() > 100,
        "{summary}"
    );
    assert!(
        summary["topics"]["/vessel0/plan"].as_u64().unwrap() > 10,
        "{summary}"
    );
    // A pose changed in the trajectory is caught.
    let csv = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut cols: Vec<String> = lines[5].split(',').map(str::to_string).collect();
    cols[2] = format!("{}", cols[2].parse::<f64>().unwrap() + 0.01);
    lines[5] = cols.join(",");
    let tampered = dir.path().join("tampered.csv");
    std::fs::write(&tampered, lines.join("\n") + "\n").unwrap();
    let check = Command::new(&python)
        .arg(common::script("check_mcap.py"))
        .arg(&mcap)
        .arg(&tampered)
        .output()
        .unwrap();
    assert!(!check.status.success(), "{}", text(&check));
}

#[test]
fn bad_node_configs_and_runs_are_refused_with_their_names() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(
        &p,
        "name = \"vessel0\"\nmap = \"prinsengracht\"\nrate_hz = -1\n",
    )
    .unwrap();
    let o = gracht(&["ros2", "node", "--config", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("bad.toml") && text(&o).contains("rate_hz = -1"),
        "{}",
        text(&o)
    );
    let o = gracht(&[
        "export",
        "mcap",
        dir.path().to_str().unwrap(),
        "--out",
        "x.mcap",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("summary.json"), "{}", text(&o));
    assert!(!Path::new("x.mcap").exists());
}
