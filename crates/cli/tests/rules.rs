//! The inland rules' scenarios (`scenarios/rules/`, `docs/rules.md`) sailed as a user would, with
//! the rules on and off: what each rule makes the planner do, asserted on the run's files.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::{Command, Output};

fn gracht(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(args)
        .output()
        .expect("the gracht binary runs")
}

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Sails a scenario of `scenarios/rules/` with the tiny planner of CI (256 samples) and the
/// config file's `[planner]` steps and the rest of it in `extra`: its summary and trajectory.
fn sail_with(
    dir: &Path,
    scenario: &str,
    n_steps: usize,
    extra: &str,
) -> (serde_json::Value, String) {
    let out = run_dir(dir, scenario, n_steps, extra);
    let cfg = out.with_extension("toml");
    std::fs::write(
        &cfg,
        format!("[planner]\nn_samples = 256\nn_steps = {n_steps}\n\n{extra}"),
    )
    .unwrap();
    let o = gracht(&[
        "run",
        "--scenario",
        &format!("{ROOT}/scenarios/rules/{scenario}"),
        "--method",
        "ia-mppi-cvm",
        "--config",
        &cfg.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    (summary, csv)
}

/// Where [`sail_with`] writes that run (one folder per scenario and settings).
fn run_dir(dir: &Path, scenario: &str, n_steps: usize, extra: &str) -> std::path::PathBuf {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (scenario, n_steps, extra).hash(&mut h);
    dir.join(format!(
        "run-{}-{:016x}",
        scenario.replace(".toml", ""),
        h.finish()
    ))
}

/// Sails a scenario with the inland rules on or off and a 6 s horizon.
fn sail(dir: &Path, scenario: &str, rules: bool) -> (serde_json::Value, String) {
    sail_steps(dir, scenario, rules, 60)
}

fn sail_steps(
    dir: &Path,
    scenario: &str,
    rules: bool,
    n_steps: usize,
) -> (serde_json::Value, String) {
    sail_with(
        dir,
        scenario,
        n_steps,
        &format!("[cost.inland]\nenabled = {rules}\n"),
    )
}

/// The fastest the vessel sailed with its centre inside x ∈ [lo, hi], m/s.
fn top_speed_between(csv: &str, lo: f64, hi: f64) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, vx, vy) = (col("x"), col("vx"), col("vy"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| {
            let p: f64 = f[x].parse().unwrap();
            (lo..=hi).contains(&p)
        })
        .map(|f| {
            let (a, b): (f64, f64) = (f[vx].parse().unwrap(), f[vy].parse().unwrap());
            a.hypot(b)
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_speed_zone_is_a_hard_bound_with_the_rules_on_and_a_violation_without() {
    let dir = tempfile::tempdir().unwrap();
    let (on, csv_on) = sail(dir.path(), "speed-zone.toml", true);
    let (off, csv_off) = sail(dir.path(), "speed-zone.toml", false);
    for s in [&on, &off] {
        assert_eq!(s["outcome"]["outcome"], "success", "{}", s["outcome"]);
    }
    // 3 km/h = 0.833 m/s from x = 60 to 90 m (the hull's centre inside it).
    let (v_on, v_off) = (
        top_speed_between(&csv_on, 62.0, 88.0),
        top_speed_between(&csv_off, 62.0, 88.0),
    );
    assert!(v_on <= 0.833 + 0.05, "rules on: {v_on:.3} m/s in the zone");
    assert!(v_off > 1.2, "rules off: {v_off:.3} m/s in the zone");
    assert!(
        on["rule_violations"]["inland"].get("speed").is_none(),
        "{}",
        on["rule_violations"]
    );
    assert!(
        off["rule_violations"]["inland"]["speed"].as_u64() >= Some(1),
        "{}",
        off["rule_violations"]
    );
}

/// The closest the centres of vessels 0 and 1 came, m.
fn closest_centres(csv: &str) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, id, x, y) = (col("timestamp"), col("vessel_id"), col("x"), col("y"));
    let mut at: std::collections::BTreeMap<String, [Option<[f64; 2]>; 2]> = Default::default();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let k: usize = f[id].parse().unwrap();
        if k < 2 {
            at.entry(f[t].to_string()).or_default()[k] =
                Some([f[x].parse().unwrap(), f[y].parse().unwrap()]);
        }
    }
    at.values()
        .filter_map(|p| Some((p[0]?, p[1]?)))
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(f64::INFINITY, f64::min)
}

fn inland(s: &serde_json::Value, rule: &str) -> u64 {
    s["rule_violations"]["inland"][rule].as_u64().unwrap_or(0)
}

fn outcome(s: &serde_json::Value) -> &str {
    s["outcome"]["outcome"].as_str().unwrap_or("")
}

#[test]
fn a_small_craft_gives_way_to_a_passenger_boat_and_a_side_canal_to_the_main_canal() {
    // The cruiser is 12 m long, and planned as 12 m: with the rules the give-way box keeps the
    // Roboat astern of it; without them the collision terms keep it clear of the whole hull
    // (planned with the Roboat's 4 m footprint, as before, it was run into). The default 10 s
    // horizon: with 6 s the Roboat, kept off the long hull, waits beside it until the
    // no-progress check calls a deadlock.
    let dir = tempfile::tempdir().unwrap();
    let (on, _) = sail(dir.path(), "passenger-boat.toml", true);
    // Without the rules the Roboat is COLREG's stand-on vessel; counting the cruiser over the
    // whole horizon (`stand_on_react_s = 0`) shows what the collision terms alone keep clear.
    let whole = "[cost]\nstand_on_react_s = 0.0\n\n[cost.inland]\nenabled = false\n";
    let (off, csv_off) = sail_with(dir.path(), "passenger-boat.toml", 100, whole);
    assert_eq!(outcome(&on), "success", "{}", on["outcome"]);
    assert_eq!(inland(&on, "give_way"), 0, "{}", on["rule_violations"]);
    assert_eq!(outcome(&off), "success", "{}", off["outcome"]);
    let closest = closest_centres(&csv_off);
    // Centre to centre at least half the cruiser's length and half the Roboat's: never alongside
    // its bow or stern as a 4 m boat would be.
    assert!(closest > 6.0 + 2.0, "closest centres {closest:.2} m");
    // With the default the stand-on Roboat keeps its course and speed until the cruiser, which
    // never gives way, is 4 s off, and passes closer (7.7 m between centres when written), still
    // more than a metre clear of the hull: the cruiser's half-beam and the Roboat's half-length.
    let (late, csv_late) = sail_steps(dir.path(), "passenger-boat.toml", false, 100);
    assert_eq!(outcome(&late), "success", "{}", late["outcome"]);
    let closest = closest_centres(&csv_late);
    assert!(closest > 1.75 + 2.0 + 1.0, "closest centres {closest:.2} m");
    // Two motor boats: only the fairway rule says who gives way.
    let dir = tempfile::tempdir().unwrap();
    let (on, _) = sail(dir.path(), "side-canal-exit.toml", true);
    let (off, _) = sail(dir.path(), "side-canal-exit.toml", false);
    assert_eq!(outcome(&on), "success", "{}", on["outcome"]);
    assert_eq!(inland(&on, "give_way"), 0, "{}", on["rule_violations"]);
    assert_eq!(outcome(&off), "success", "{}", off["outcome"]);
    assert!(inland(&off, "give_way") >= 1, "{}", off["rule_violations"]);
}

#[test]
fn a_motor_boat_keeps_clear_of_a_rower_and_overtakes_only_where_the_canal_is_wide_enough() {
    let dir = tempfile::tempdir().unwrap();
    let (on, _) = sail(dir.path(), "rowing-boat.toml", true);
    assert_eq!(outcome(&on), "success", "{}", on["outcome"]);
    assert_eq!(inland(&on, "give_way"), 0, "{}", on["rule_violations"]);
    // In the 9 m canal it never gets ahead of the slow boat while that is there, with
    // overtaking on or off.
    for overtake in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let (on, csv) = sail_overtaking(dir.path(), "overtaking-narrow.toml", overtake);
        assert_eq!(outcome(&on), "success", "{}", on["outcome"]);
        assert_eq!(inland(&on, "overtaking"), 0, "{}", on["rule_violations"]);
        let both = xs_of_both(&csv);
        assert!(both.len() > 100);
        assert!(
            both.iter().all(|p| p[0] < p[1]),
            "the Roboat got ahead of the slow boat in the narrow canal (overtaking {overtake})"
        );
    }
    // In the 24 m canal it follows without overtaking …
    let dir = tempfile::tempdir().unwrap();
    let (off, csv) = sail_overtaking(dir.path(), "overtaking-wide.toml", false);
    assert_eq!(outcome(&off), "success", "{}", off["outcome"]);
    assert!(xs_of_both(&csv).iter().all(|p| p[0] < p[1]));
    // … and with it, passes to port, keeps clear alongside, and is not counted for sailing to
    // port while it does; it arrives long before following would have brought it there.
    let (on, csv) = sail_overtaking(dir.path(), "overtaking-wide.toml", true);
    assert_eq!(outcome(&on), "success", "{}", on["outcome"]);
    assert!(
        inland(&on, "overtaking") == 0 && inland(&on, "keep_starboard") == 0,
        "{}",
        on["rule_violations"]
    );
    assert!(
        xs_of_both(&csv).iter().any(|p| p[0] > p[1] + 10.0),
        "the Roboat never got ahead of the slow boat in the wide canal"
    );
    // plans.json says when it was overtaking whom (the slow boat is vessel 1).
    let plans: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            run_dir(dir.path(), "overtaking-wide.toml", 60, &overtaking(true)).join("plans.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let passing = plans["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["vessels"][0]["overtaking"] == 1)
        .count();
    assert!(passing > 50, "{passing} frames overtaking");
    let (t_on, t_off) = (
        on["outcome"]["time_s"].as_f64().unwrap(),
        off["outcome"]["time_s"].as_f64().unwrap(),
    );
    assert!(t_on + 40.0 < t_off, "{t_on} s against {t_off} s");
}

/// The config of [`sail_overtaking`].
fn overtaking(overtake: bool) -> String {
    format!("[planner.overtake]\nenabled = {overtake}\n\n[cost.inland]\nenabled = true\n")
}

/// Sails a scenario with the rules on and overtaking (`[planner.overtake]`) on or off.
fn sail_overtaking(dir: &Path, scenario: &str, overtake: bool) -> (serde_json::Value, String) {
    sail_with(dir, scenario, 60, &overtaking(overtake))
}

/// The x of vessels 0 and 1 at every step both were there.
fn xs_of_both(csv: &str) -> Vec<[f64; 2]> {
    let mut at: std::collections::BTreeMap<String, [f64; 2]> = Default::default();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, id, x) = (col("timestamp"), col("vessel_id"), col("x"));
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let e = at.entry(f[t].to_string()).or_insert([f64::NAN; 2]);
        e[f[id].parse::<usize>().unwrap()] = f[x].parse().unwrap();
    }
    at.into_values().filter(|p| p[1].is_finite()).collect()
}
