//! The real Slurm test (scripts/slurm/test.sh): the tiny dataset and a tiny suite as Slurm job
//! arrays with their merge jobs on a one-node Slurm started for the test, the merged results
//! byte-identical to unsharded runs. Runs where Slurm is installed and we are root (.ci/run
//! installs it and sets GRACHT_REQUIRE_SLURM=1: then missing binaries, or daemons that cannot
//! start, fail the test); elsewhere, or where the daemons cannot start at all (the script's exit
//! status 3, with its reason) and the test is not required, it says it was skipped.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::Command;

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {cmd}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

#[test]
fn dataset_and_suite_as_slurm_job_arrays() {
    let required = std::env::var("GRACHT_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let ready = ["slurmctld", "slurmd", "sbatch", "munged"]
        .iter()
        .all(|c| have(c))
        && is_root();
    if !ready {
        assert!(
            !required,
            "GRACHT_REQUIRE_SLURM=1 but Slurm (slurmctld, slurmd, sbatch, munged) is not installed or we are not root"
        );
        eprintln!(
            "skipped: Slurm is not installed (or not root); .ci/run installs slurm-wlm and munge"
        );
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/slurm/test.sh");
    let out = Command::new("bash")
        .arg(&script)
        .env("GRACHT", env!("CARGO_BIN_EXE_gracht"))
        .output()
        .expect("bash runs the Slurm test");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    match out.status.code() {
        Some(0) => assert!(text.contains("slurm test passed"), "{text}"),
        // Installed, but the daemons cannot run on this machine (no munged, no ports…): the
        // script says why; that is the machine's limit, not a failure of the job arrays.
        // Required means it runs: CI installs Slurm and must see the job arrays pass.
        Some(3) if required => {
            panic!("GRACHT_REQUIRE_SLURM=1 but the Slurm daemons could not start here:\n{text}")
        }
        Some(3) => eprintln!("skipped: Slurm is installed but could not start here:\n{text}"),
        _ => panic!("the Slurm test failed:\n{text}"),
    }
}
