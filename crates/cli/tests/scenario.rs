//! `gracht run --scenario FILE.toml`: explicit vessels on a map_server map without regions; a
//! saved scenario sails again exactly; bad scenario files are errors naming the file and vessel.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::{Command, Output};

fn gracht(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(args)
        .output()
        .expect("the gracht binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A 50 m × 20 m map_server map: a 10 m wide canal along x (water for 5 ≤ y ≤ 15).
fn canal(dir: &Path) -> String {
    let img = image::GrayImage::from_fn(200, 80, |_, y| {
        if (20..60).contains(&y) {
            image::Luma([254])
        } else {
            image::Luma([0])
        }
    });
    img.save(dir.join("canal.pgm")).unwrap();
    let yaml = dir.join("canal.yaml");
    std::fs::write(
        &yaml,
        "image: canal.pgm\nresolution: 0.25\norigin: [-5.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    yaml.to_str().unwrap().to_string()
}

const TINY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");

#[test]
fn a_scenario_file_sails_on_a_map_server_map_and_saves_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = canal(dir.path());
    // Two vessels meeting head-on, keeping to starboard; the map is named in the file,
    // relative to it.
    let sc = dir.path().join("meet.toml");
    std::fs::write(
        &sc,
        "map = \"canal.yaml\"\n\n[[vessels]]\nstart = [2.0, 8.5]\nheading_deg = 0.0\ngoal = [36.0, 8.5]\n\n\
         [[vessels]]\nstart = [36.0, 11.5]\ngoal = [2.0, 11.5]\n",
    )
    .unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let saved = dir.path().join("saved.toml");
    let o = gracht(&[
        "run",
        "--scenario",
        sc.to_str().unwrap(),
        "--method",
        "ia-mppi-cvm",
        "--seed",
        "2",
        "--config",
        TINY,
        "--out",
        a.to_str().unwrap(),
        "--save-scenario",
        saved.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        line.contains("2 vessels") && line.contains("meet.toml"),
        "{line}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    let vessels = summary["vessels"].as_array().unwrap();
    assert_eq!(vessels.len(), 2);
    assert_eq!(vessels[0]["start"], serde_json::json!([2.0, 8.5]));
    assert_eq!(vessels[1]["goal"], serde_json::json!([2.0, 11.5]));
    assert_eq!(vessels[0]["start_region"], "file");
    for f in ["trajectory.csv", "run.png", "run.html"] {
        assert!(a.join(f).metadata().unwrap().len() > 0, "{f}");
    }
    // The saved file (with --map on the command line this time) sails the same episode.
    let o = gracht(&[
        "run",
        "--map",
        &yaml,
        "--scenario",
        saved.to_str().unwrap(),
        "--method",
        "ia-mppi-cvm",
        "--seed",
        "2",
        "--config",
        TINY,
        "--out",
        b.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap()
    );
}

#[test]
fn bad_scenario_files_name_the_file_and_the_vessel() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = canal(dir.path());
    let out = dir.path().join("r");
    let run = |text: &str, extra: &[&str]| {
        let sc = dir.path().join("bad.toml");
        std::fs::write(&sc, text).unwrap();
        let mut args = vec![
            "run",
            "--map",
            &yaml,
            "--scenario",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = gracht(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(!out.exists());
        stderr(&o)
    };
    // A start on land.
    let e = run(
        "[[vessels]]\nstart = [2.0, 8.5]\ngoal = [36.0, 8.5]\n[[vessels]]\nstart = [20.0, 1.0]\ngoal = [2.0, 11.5]\n",
        &[],
    );
    assert!(e.contains("bad.toml") && e.contains("vessels[1]"), "{e}");
    // A goal off the water.
    let e = run(
        "[[vessels]]\nstart = [2.0, 8.5]\ngoal = [20.0, 18.0]\n",
        &[],
    );
    assert!(e.contains("vessels[0].goal"), "{e}");
    // An unknown key, with its line.
    let e = run(
        "[[vessels]]\nstart = [2.0, 8.5]\ngoal = [36.0, 8.5]\nspeed = 2.0\n",
        &[],
    );
    assert!(e.contains("bad.toml") && e.contains("speed"), "{e}");
    // --vessels and a scenario file.
    let e = run(
        "[[vessels]]\nstart = [2.0, 8.5]\ngoal = [36.0, 8.5]\n",
        &["--vessels", "3"],
    );
    assert!(e.contains("--vessels"), "{e}");
    // No map anywhere.
    let sc = dir.path().join("nomap.toml");
    std::fs::write(&sc, "[[vessels]]\nstart = [2.0, 8.5]\ngoal = [36.0, 8.5]\n").unwrap();
    let o = gracht(&[
        "run",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no map"), "{}", stderr(&o));
}

/// A replayed track that is not a regular file of bounded size — a link to `/dev/zero`, a FIFO,
/// a 3 GiB (sparse) file — is refused at once, naming the file, instead of exhausting memory or
/// blocking forever.
#[test]
fn tracks_that_are_no_regular_file_of_bounded_size_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let repo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let own = std::fs::read_to_string(format!("{repo}/own/own.toml")).unwrap();
    let scenario = |name: &str, track: &Path| {
        let text = own
            .replace(
                "map = \"../mixed-canal/canal.yaml\"",
                &format!("map = \"{repo}/mixed-canal/canal.yaml\""),
            )
            .replace(
                "vessel_presets = \"boat.toml\"",
                &format!("vessel_presets = \"{repo}/own/boat.toml\""),
            )
            .replace(
                "track = \"../mixed-canal/traffic.csv\"",
                &format!("track = \"{}\"", track.display()),
            );
        assert!(text.contains(&track.display().to_string()));
        let p = dir.path().join(format!("{name}.toml"));
        std::fs::write(&p, text).unwrap();
        p
    };
    let zero = dir.path().join("zero.csv");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let fifo = dir.path().join("fifo.csv");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let big = dir.path().join("big.csv");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    for (name, track, says) in [
        ("zero", &zero, "a device, not a regular file"),
        ("fifo", &fifo, "a FIFO, not a regular file"),
        ("big", &big, "larger than this file may be"),
    ] {
        let file = scenario(name, track);
        let out = dir.path().join(format!("out-{name}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_gracht"))
            .args([
                "run",
                "--scenario",
                file.to_str().unwrap(),
                "--config",
                TINY,
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while child.try_wait().unwrap().is_none() {
            if std::time::Instant::now() > deadline {
                child.kill().unwrap();
                panic!("{name}: still reading after 60 s");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(
            e.contains(says) && e.contains(&track.display().to_string()),
            "{name}: {e}"
        );
        assert!(!out.exists(), "{name}");
    }
}
