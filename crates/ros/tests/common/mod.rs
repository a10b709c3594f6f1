//! What the interoperability tests share: the Python that has the independent ROS 2 tools
//! (rosbags, Cyclone DDS, mcap), and a network namespace of its own for DDS.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `.ci/run` installs the tools into this venv and sets `GRACHT_REQUIRE_ROS=1`: then a missing
/// tool fails the test instead of skipping it.
pub fn required() -> bool {
    std::env::var("GRACHT_REQUIRE_ROS").is_ok_and(|v| v == "1")
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A Python that imports every one of `modules`: `GRACHT_PYTHON`, else the venv of `.ci/run`.
/// `None` (the test says it skipped) unless the tools are required.
pub fn python_with(modules: &[&str]) -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = match std::env::var_os("GRACHT_PYTHON") {
        Some(p) => vec![PathBuf::from(p)],
        None => vec![workspace().join("target/python-venv/bin/python")],
    };
    let import = format!("import {}", modules.join(", "));
    for p in candidates {
        let ok = Command::new(&p)
            .args(["-c", &import])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Some(p);
        }
    }
    assert!(
        !required(),
        "GRACHT_REQUIRE_ROS=1 but no Python with {modules:?} (GRACHT_PYTHON or target/python-venv)"
    );
    eprintln!("skipped: no Python with {modules:?} (set GRACHT_PYTHON, or run .ci/run once)");
    None
}

/// A script of `tests/python`.
pub fn script(name: &str) -> PathBuf {
    workspace().join("crates/ros/tests/python").join(name)
}

/// Whether this process can make a network namespace with only a loopback interface
/// (`unshare --net` as root, with `ip`): every DDS packet of a test then stays inside it.
pub fn can_isolate() -> bool {
    let ok = Command::new("unshare")
        .args(["--net", "sh", "-c", "ip link set lo up"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            !required(),
            "GRACHT_REQUIRE_ROS=1 but `unshare --net` with `ip` is not available (run as root)"
        );
        eprintln!("skipped: cannot make a network namespace (unshare --net, ip; root)");
    }
    ok
}

/// `argv` run inside a fresh network namespace whose only interface is loopback, with a
/// multicast route on it (DDS discovery multicasts), bounded by `timeout_s`.
pub fn isolated(argv: &[String], timeout_s: u64) -> std::process::Output {
    let quoted: Vec<String> = argv
        .iter()
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let inner = format!(
        "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec timeout -k 5 {timeout_s} {}",
        quoted.join(" ")
    );
    Command::new("unshare")
        .args(["--net", "sh", "-c", &inner])
        .output()
        .expect("unshare runs")
}
