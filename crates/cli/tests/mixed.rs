//! Mixed traffic (issue 17): a scenario file with two autonomous vessels among replayed and
//! stubborn traffic on a map_server map runs, scores (closest approach, kinds), replays (PNG,
//! GIF, HTML mark the traffic), and the replayed vessel sails its recorded track — read from a
//! 1 Hz Parquet file in the dataset schema — exactly; bad traffic entries are errors naming the
//! file and the key.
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

const TINY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");

/// A 120 m × 20 m map_server canal along x: water for 2 ≤ y ≤ 18 m.
fn canal(dir: &Path) {
    let img = image::GrayImage::from_fn(480, 80, |_, row| {
        let y = (79 - row) as f64 * 0.25;
        if (2.0..=18.0).contains(&y) {
            image::Luma([254])
        } else {
            image::Luma([0])
        }
    });
    img.save(dir.join("canal.pgm")).unwrap();
    std::fs::write(
        dir.join("canal.yaml"),
        "image: canal.pgm\nresolution: 0.25\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn two_autonomous_vessels_among_replayed_and_stubborn_traffic_on_a_map_server_map() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    canal(d);
    // The recorded traffic: a lone westbound run, kept at 1 Hz in a Parquet file.
    std::fs::write(
        d.join("lone.toml"),
        "map = \"canal.yaml\"\n[[vessels]]\nstart = [100.0, 12.0]\nheading_deg = 180.0\ngoal = [10.0, 12.0]\n",
    )
    .unwrap();
    let lone = d.join("lone");
    let o = gracht(&[
        "run",
        "--scenario",
        d.join("lone.toml").to_str().unwrap(),
        "--method",
        "ia-mppi-cvm",
        "--config",
        TINY,
        "--out",
        lone.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let recorded = gracht_world::log::read_csv(&lone.join("trajectory.csv")).unwrap();
    let one_hz: Vec<_> = recorded
        .into_iter()
        .filter(|r| ((r.timestamp * 10.0).round() as i64) % 10 == 0)
        .map(|mut r| {
            // Another experiment id and vessel id than the scenario's, and a clock offset.
            r.experiment_id = 7;
            r.vessel_id = 3;
            r.timestamp += 1000.0;
            r
        })
        .collect();
    assert!(one_hz.len() > 20);
    gracht_dataset::parquet::write(&d.join("traffic.parquet"), &one_hz).unwrap();

    std::fs::write(
        d.join("mixed.toml"),
        r#"map = "canal.yaml"

[[vessels]]
start = [8.0, 6.0]
heading_deg = 0.0
goal = [112.0, 6.0]

[[vessels]]
start = [114.0, 14.0]
heading_deg = 180.0
goal = [6.0, 14.0]

[[vessels]]
kind = "stubborn"
start = [30.0, 9.0]
heading_deg = 0.0
goal = [112.0, 9.0]
speed_mps = 0.5

[[vessels]]
kind = "replay"
track = "traffic.parquet"
"#,
    )
    .unwrap();
    let run = d.join("mixed");
    let saved = d.join("saved.toml");
    let o = gracht(&[
        "run",
        "--scenario",
        d.join("mixed.toml").to_str().unwrap(),
        "--method",
        "ia-mppi-cvm",
        "--config",
        TINY,
        "--out",
        run.to_str().unwrap(),
        "--save-scenario",
        saved.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    // Scores: the kinds, and each autonomous vessel's closest approach to both kinds of traffic.
    let s = json(&run.join("summary.json"));
    let v = s["vessels"].as_array().unwrap();
    let kinds: Vec<&str> = v
        .iter()
        .map(|x| x["kind"].as_str().unwrap_or("autonomous"))
        .collect();
    assert_eq!(kinds, ["autonomous", "autonomous", "stubborn", "replay"]);
    for a in &v[..2] {
        let ca = a["closest_approach_m"].as_array().unwrap();
        let others: Vec<u64> = ca.iter().map(|p| p[0].as_u64().unwrap()).collect();
        assert_eq!(others, [2, 3]);
        assert!(ca.iter().all(|p| p[1].as_f64().unwrap() > 0.0));
    }
    assert!(v[2].get("closest_approach_m").is_none());
    assert!(s["outcome"]["outcome"].is_string());

    // The replayed vessel sails its track: at every recorded second, where the track was.
    let log = gracht_world::log::read_csv(&run.join("trajectory.csv")).unwrap();
    let mut checked = 0;
    for r in one_hz.iter() {
        let t = r.timestamp - 1000.0;
        if let Some(q) = log
            .iter()
            .find(|q| q.vessel_id == 3 && (q.timestamp - t).abs() < 1e-6)
        {
            assert!(
                (q.x - r.x).abs() < 1e-9 && (q.y - r.y).abs() < 1e-9,
                "t = {t}: ({}, {}) vs ({}, {})",
                q.x,
                q.y,
                r.x,
                r.y
            );
            checked += 1;
        }
    }
    assert!(checked > 20, "{checked}");
    // The stubborn vessel at its set speed once under way.
    let st: Vec<_> = log.iter().filter(|q| q.vessel_id == 2).collect();
    let mid = st[st.len() / 2];
    assert!(((mid.vx * mid.vx + mid.vy * mid.vy).sqrt() - 0.5).abs() < 1e-6);

    // Replays: the picture, a GIF and the HTML viewer, which knows who is autonomous.
    assert!(run.join("run.png").metadata().unwrap().len() > 0);
    let html = std::fs::read_to_string(run.join("run.html")).unwrap();
    assert!(html.contains("\"autonomous\":false") && html.contains("vessel 3 · replay"));
    let gif = d.join("mixed.gif");
    let o = gracht(&[
        "animate",
        run.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--speed",
        "20",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(gif.metadata().unwrap().len() > 0);

    // The saved scenario names the kinds and the track (by its absolute path, so that the file
    // sails from anywhere), and sails the same episode again.
    let text = std::fs::read_to_string(&saved).unwrap();
    let track = d.join("traffic.parquet").canonicalize().unwrap();
    assert!(
        text.contains("kind = \"stubborn\"")
            && text.contains(&format!("track = \"{}\"", track.display())),
        "{text}"
    );
    let again = d.join("again");
    let o = gracht(&[
        "run",
        "--scenario",
        saved.to_str().unwrap(),
        "--method",
        "ia-mppi-cvm",
        "--config",
        TINY,
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(run.join("trajectory.csv")).unwrap(),
        std::fs::read(again.join("trajectory.csv")).unwrap()
    );
}

#[test]
fn bad_traffic_entries_name_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    canal(d);
    let out = d.join("r");
    let run = |vessel: &str, method: &str| {
        let sc = d.join("bad.toml");
        std::fs::write(
            &sc,
            format!(
                "map = \"canal.yaml\"\n[[vessels]]\nstart = [8.0, 6.0]\ngoal = [112.0, 6.0]\n[[vessels]]\n{vessel}\n"
            ),
        )
        .unwrap();
        let o = gracht(&[
            "run",
            "--scenario",
            sc.to_str().unwrap(),
            "--method",
            method,
            "--config",
            TINY,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(!out.exists());
        stderr(&o)
    };
    let e = run("kind = \"replay\"", "ia-mppi-cvm");
    assert!(
        e.contains("bad.toml") && e.contains("vessels[1].track"),
        "{e}"
    );
    let e = run("kind = \"replay\"\ntrack = \"nowhere.csv\"", "ia-mppi-cvm");
    assert!(
        e.contains("vessels[1].track") && e.contains("nowhere.csv"),
        "{e}"
    );
    let e = run(
        "kind = \"stubborn\"\nstart = [30.0, 9.0]\ngoal = [100.0, 9.0]\ntrack = \"x.csv\"",
        "ia-mppi-cvm",
    );
    assert!(
        e.contains("vessels[1].track") && e.contains("only a replay"),
        "{e}"
    );
    let e = run(
        "kind = \"stubborn\"\nstart = [30.0, 9.0]\ngoal = [100.0, 9.0]\nspeed_mps = -1.0",
        "ia-mppi-cvm",
    );
    assert!(e.contains("speed_mps") && e.contains("must be in"), "{e}");
    let e = run("kind = \"stubborn\"\ngoal = [100.0, 9.0]", "ia-mppi-cvm");
    assert!(
        e.contains("vessels[1].start") && e.contains("missing"),
        "{e}"
    );
    let e = run(
        "kind = \"pirate\"\nstart = [30.0, 9.0]\ngoal = [100.0, 9.0]",
        "ia-mppi-cvm",
    );
    assert!(e.contains("bad.toml") && e.contains("pirate"), "{e}");
    let e = run(
        "kind = \"skipper\"\nstart = [30.0, 9.0]\ngoal = [100.0, 9.0]",
        "centralized",
    );
    assert!(e.contains("decentralized"), "{e}");
    // A track file with two vessels and none named.
    let recs: Vec<gracht_world::log::TrajectoryRecord> = (0..2u32)
        .flat_map(|v| {
            (0..30).map(move |k| gracht_world::log::TrajectoryRecord {
                timestamp: k as f64,
                vessel_id: v,
                x: 20.0 + k as f64,
                y: 8.0 + 4.0 * v as f64,
                vx: 1.0,
                vy: 0.0,
                map: "canal".into(),
                experiment_id: 0,
                heading: 0.0,
                yaw_rate: 0.0,
                goal_x: 50.0,
                goal_y: 8.0,
            })
        })
        .collect();
    gracht_world::log::write_csv(&d.join("two.csv"), &recs).unwrap();
    let e = run("kind = \"replay\"\ntrack = \"two.csv\"", "ia-mppi-cvm");
    assert!(
        e.contains("two.csv") && e.contains("2 vessels") && e.contains("track_vessel"),
        "{e}"
    );
    let e = run(
        "kind = \"replay\"\ntrack = \"two.csv\"\ntrack_vessel = 5",
        "ia-mppi-cvm",
    );
    assert!(e.contains("has no vessel 5"), "{e}");
}

/// The shipped example (`scenarios/mixed-canal/`, named in the README) sails and scores.
#[test]
fn the_shipped_mixed_traffic_example_sails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ex");
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mixed-canal/mixed.toml"
    );
    let o = gracht(&[
        "run",
        "--scenario",
        example,
        "--method",
        "ia-mppi-cvm",
        "--config",
        TINY,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&out.join("summary.json"));
    assert!(
        s["caption"]
            .as_str()
            .unwrap()
            .contains("2 autonomous among 2 non-cooperative"),
        "{s}"
    );
}

/// Cooperation-aware planning writes every step's estimates into `plans.json` (each neighbour,
/// its estimate, joint or fixed) and the HTML replay carries them; other methods write none.
#[test]
fn cooperation_estimates_are_in_the_plans_and_the_replay() {
    let dir = tempfile::tempdir().unwrap();
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mixed-canal/mixed.toml"
    );
    let sail = |method: &str| {
        let out = dir.path().join(method);
        let o = gracht(&[
            "run",
            "--scenario",
            example,
            "--method",
            method,
            "--config",
            TINY,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        out
    };
    let ca = sail("ca-mppi-cvm");
    let plans = json(&ca.join("plans.json"));
    let mut estimates = 0;
    for f in plans["frames"].as_array().unwrap() {
        for v in f["vessels"].as_array().unwrap() {
            for c in v["cooperation"].as_array().into_iter().flatten() {
                let e = c["estimate"].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&e), "{c}");
                assert!(c["joint"].is_boolean() && c["of"].is_u64(), "{c}");
                estimates += 1;
            }
        }
    }
    assert!(estimates > 0, "no cooperation estimates in plans.json");
    let page = std::fs::read_to_string(ca.join("run.html")).unwrap();
    assert!(
        page.contains("\"cooperation\":[{"),
        "the replay has no estimates"
    );
    // The recommended method is cooperation-aware too, and counts its last line of defence in
    // the summary; the paper's joint IA-MPPI writes neither.
    let ia = sail("ia-mppi-cvm");
    let text = std::fs::read_to_string(ia.join("plans.json")).unwrap();
    assert!(
        text.contains("\"cooperation\""),
        "ia-mppi-cvm writes its estimates"
    );
    let summary = json(&ia.join("summary.json"));
    for v in summary["vessels"].as_array().unwrap() {
        let autonomous = v.get("kind").is_none();
        assert_eq!(v.get("defence").is_some(), autonomous, "{v}");
    }
    let joint = sail("ia-mppi-joint-cvm");
    let text = std::fs::read_to_string(joint.join("plans.json")).unwrap();
    assert!(
        !text.contains("cooperation"),
        "ia-mppi-joint writes no estimates"
    );
    let text = std::fs::read_to_string(joint.join("summary.json")).unwrap();
    assert!(!text.contains("defence"), "ia-mppi-joint has no defence");
}

/// The real-traffic suite: the repository's scenario files replay the recorded boats of the real
/// development data (read from `../shared/data`) around two autonomous vessels; every
/// encounter's closest approach and time to collision are in the tables, a second run resumes
/// without sailing again, and a missing scenario file is named.
#[test]
fn the_real_traffic_suite_sails_the_repository_scenarios_and_tabulates_the_encounters() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/real/t0150-east.toml"
    );
    let data = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/amsterdam-real-dev/trajectories.parquet"
    );
    assert!(
        Path::new(data).exists(),
        "{data} is missing: the real development data lives in shared/data (see its README)"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("real");
    let args = [
        "suite",
        "real",
        scenario,
        "--methods",
        "ia-mppi-cvm,mppi-cvm",
        "--config",
        TINY,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let lines: Vec<&str> = runs.lines().collect();
    assert!(lines[0].starts_with("scenario,method,outcome"), "{runs}");
    assert_eq!(lines.len(), 3, "{runs}");
    assert!(lines[1].starts_with("t0150-east,ia-mppi-cvm,"), "{runs}");
    assert!(lines[2].starts_with("t0150-east,mppi-cvm,"), "{runs}");
    let enc = std::fs::read_to_string(out.join("encounters.csv")).unwrap();
    // The recorded boats come within 20 m of the autonomous vessels.
    assert!(enc.lines().count() > 1, "{enc}");
    for l in enc.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let gap: f64 = f[4].parse().unwrap();
        assert!((0.0..=20.0).contains(&gap), "{l}");
        // The other vessel is a recorded boat, never an autonomous one.
        assert!(f[3].parse::<u32>().unwrap() >= 2, "{l}");
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("| t0150-east | IA-MPPI-CVM |"), "{table}");
    assert!(out.join("trajectories/t0150-east.ia-mppi-cvm.csv").exists());
    // Resumed: nothing sailed again, the same table.
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap(), runs);
    // A missing scenario file is named.
    let o = gracht(&[
        "suite",
        "real",
        "nowhere.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nowhere.toml"), "{}", stderr(&o));
}

/// The dense suite: scenario files of many autonomous vessels; its encounters include pairs of
/// autonomous vessels, centralized IA-MPPI sails the scenarios whose vessels are all autonomous
/// (and no row for one with a stubborn boat), and the per-method summary is in the table. The
/// real suite refuses centralized planning.
#[test]
fn the_dense_suite_counts_encounters_between_autonomous_vessels_and_sails_centralized_where_it_can()
{
    let dir = tempfile::tempdir().unwrap();
    let three = dir.path().join("three.toml");
    std::fs::write(
        &three,
        "map = \"open-crossing\"\n\
         [[vessels]]\nstart = [10.0, 30.0]\ngoal = [50.0, 30.0]\n\
         [[vessels]]\nstart = [30.0, 10.0]\ngoal = [30.0, 50.0]\n\
         [[vessels]]\nstart = [50.0, 34.0]\ngoal = [10.0, 34.0]\n",
    )
    .unwrap();
    let mixed = dir.path().join("mixed.toml");
    std::fs::write(
        &mixed,
        "map = \"open-crossing\"\n\
         [[vessels]]\nstart = [10.0, 30.0]\ngoal = [50.0, 30.0]\n\
         [[vessels]]\nkind = \"stubborn\"\nstart = [50.0, 30.0]\ngoal = [10.0, 30.0]\n",
    )
    .unwrap();
    let out = dir.path().join("dense");
    let o = gracht(&[
        "suite",
        "dense",
        three.to_str().unwrap(),
        mixed.to_str().unwrap(),
        "--methods",
        "centralized,mppi-cvm",
        "--config",
        TINY,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let rows: Vec<&str> = runs.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{runs}");
    assert!(rows[0].starts_with("three,centralized,"), "{runs}");
    assert!(rows[1].starts_with("three,mppi-cvm,"), "{runs}");
    assert!(rows[2].starts_with("mixed,mppi-cvm,"), "{runs}");
    let enc = std::fs::read_to_string(out.join("encounters.csv")).unwrap();
    // The three autonomous vessels of `three` meet each other: every pair once, lower id first.
    for method in ["centralized", "mppi-cvm"] {
        let pairs: Vec<(u32, u32)> = enc
            .lines()
            .filter(|l| l.starts_with(&format!("three,{method},")))
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[2].parse().unwrap(), f[3].parse().unwrap())
            })
            .collect();
        assert_eq!(pairs, vec![(0, 1), (0, 2), (1, 2)], "{enc}");
    }
    assert!(
        enc.lines().any(|l| l.starts_with("mixed,mppi-cvm,0,1,")),
        "{enc}"
    );
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("## Per method"), "{table}");
    let (_, per_method) = table.split_once("## Per method").unwrap();
    let line = per_method
        .lines()
        .find(|l| l.starts_with("| centralized IA-MPPI |"))
        .unwrap_or_else(|| panic!("{table}"));
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    // One scenario sailed (won, deadlocked or collided), its three vessels.
    let sdc: usize = cells[2]
        .split(" / ")
        .map(|n| n.parse::<usize>().unwrap())
        .sum();
    assert_eq!(sdc, 1, "{line}");
    assert!(cells[3].ends_with("/ 3"), "{line}");
    // The real suite's recorded boats cannot be steered.
    let o = gracht(&[
        "suite",
        "real",
        three.to_str().unwrap(),
        "--methods",
        "centralized",
        "--config",
        TINY,
        "--out",
        dir.path().join("real").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("centralized"), "{}", stderr(&o));
}

/// Sails `scenarios/arch/<file>` with `method` into `dir` (with `[cost] reversing_narrow = 2` when
/// `narrow`): its `summary.json` and trajectory log.
fn sail_arch(
    dir: &Path,
    file: &str,
    method: &str,
    narrow: bool,
) -> (serde_json::Value, Vec<gracht_world::log::TrajectoryRecord>) {
    let scenario = format!("{}/../../scenarios/arch/{file}", env!("CARGO_MANIFEST_DIR"));
    let out = dir.join(format!("{file}-{method}-{narrow}"));
    let config = dir.join("narrow.toml");
    std::fs::write(&config, "[cost]\nreversing_narrow = 2.0\n").unwrap();
    let mut args = vec![
        "run",
        "--scenario",
        &scenario,
        "--method",
        method,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    if narrow {
        args.extend(["--config", config.to_str().unwrap()]);
    }
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = gracht_world::log::read_csv(&out.join("trajectory.csv")).unwrap();
    (json(&out.join("summary.json")), log)
}

/// `scenarios/arch/astern.toml` keeps issue 29's last mixed-traffic collision to be sailed again
/// (RESULTS.md, "The arch crawl's cause"): with the default planner IA-MPPI-CVM is run down from
/// astern in the bridge arch (64.4 s when recorded), IA-MPPI-LBM arrives. A change that cures it
/// fails here on purpose: then say so in RESULTS.md and the scenario's comment.
#[test]
fn the_arch_scenario_sails_as_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let sail = |method: &str, narrow: bool| sail_arch(dir.path(), "astern.toml", method, narrow).0;
    let cvm = &sail("ia-mppi-cvm", false)["outcome"];
    assert_eq!(cvm["outcome"], "collision", "{cvm}");
    assert_eq!(cvm["contact"]["other"], 1, "{cvm}");
    let t = cvm["time_s"].as_f64().unwrap();
    assert!((60.0..70.0).contains(&t), "{cvm}");
    let lbm = &sail("ia-mppi-lbm", false)["outcome"];
    assert_eq!(lbm["outcome"], "success", "{lbm}");
    // Backing through the arch at `reversing_narrow = 2` (off by default), CVM arrives too.
    let cvm = &sail("ia-mppi-cvm", true)["outcome"];
    assert_eq!(cvm["outcome"], "success", "{cvm}");
}

/// `scenarios/arch/stern-first.toml` keeps Table II's PG-019 pathology to be sailed again
/// (RESULTS.md, "Why a crawl is that slow"): one vessel alone enters a bridge arch stern first and
/// creeps through it until the timeout; `reversing_narrow` cures it. A change to the default
/// that cures it fails here on purpose: then say so in RESULTS.md and the scenario's comment.
#[test]
fn the_stern_first_arch_scenario_sails_as_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let (s, log) = sail_arch(dir.path(), "stern-first.toml", "ia-mppi-lbm", false);
    assert_eq!(s["outcome"]["outcome"], "deadlock", "{s}");
    // Through the arch stern first: at the end the hull points south while the way is north.
    let last = log.last().unwrap();
    assert!(last.y > 52.0 && last.heading.sin() < -0.5, "{last:?}");
    // Astern where it cannot turn at `reversing_narrow = 2` (off by default), it backs through
    // and arrives.
    let (s, _) = sail_arch(dir.path(), "stern-first.toml", "ia-mppi-lbm", true);
    assert_eq!(s["outcome"]["outcome"], "success", "{s}");
}
