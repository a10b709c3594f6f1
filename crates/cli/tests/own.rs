//! The README's sections "Your own map", "Your own boat" and "Your own tracks": every command of
//! their `sh` blocks runs as written (from the repository root, `out/` put in a temporary
//! folder) and succeeds; and what those commands rely on: a preset file of one's own (the hull
//! recorded for the viewers, unknown names naming the file), `--save-scenario` that sails again
//! from anywhere, errors that say what to do.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gracht_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gracht"))
        .current_dir(dir)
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

/// The lines of the `sh` blocks of README's section `title`.
fn section_commands(readme: &str, title: &str) -> Vec<String> {
    let start = readme
        .find(&format!("\n## {title}\n"))
        .unwrap_or_else(|| panic!("README has no section `{title}`"));
    let body = &readme[start + 1..];
    let end = body[3..].find("\n## ").map_or(body.len(), |e| e + 3);
    let mut out = Vec::new();
    let mut inside = false;
    for line in body[..end].lines() {
        match (inside, line.trim()) {
            (false, "```sh") => inside = true,
            (true, "```") => inside = false,
            (true, l) if !l.is_empty() => out.push(l.to_string()),
            _ => {}
        }
    }
    out
}

#[test]
fn the_readme_sections_on_a_users_own_map_boat_and_tracks_run_as_written() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = format!("{}/", tmp.path().join("out").display());
    for title in ["Your own map", "Your own boat", "Your own tracks"] {
        let commands = section_commands(&readme, title);
        assert!(!commands.is_empty(), "{title}: no commands");
        for c in commands {
            let line = c.replace("out/", &out);
            let line = match line.strip_prefix("gracht ") {
                Some(rest) => format!("\"$GRACHT\" {rest}"),
                None => line,
            };
            let o = Command::new("sh")
                .arg("-c")
                .arg(&line)
                .current_dir(root())
                .env("GRACHT", env!("CARGO_BIN_EXE_gracht"))
                .output()
                .unwrap();
            assert!(o.status.success(), "{title}: `{c}` failed:\n{}", text(&o));
        }
    }
    // What they made: the own boat's run records its preset, and its picture was drawn.
    let summary = std::fs::read_to_string(tmp.path().join("out/own/summary.json")).unwrap();
    assert!(
        summary.contains("\"vessel\": \"harbour-launch\""),
        "{summary}"
    );
    assert!(summary.contains("\"vessel_params\""), "{summary}");
    assert!(
        summary.contains("\"method\": \"ia-mppi-lbm\""),
        "the default with traffic"
    );
    assert!(tmp.path().join("out/launch/run.png").exists());
    // The HTML replay explains its symbols.
    let html = std::fs::read_to_string(tmp.path().join("out/own/run.html")).unwrap();
    assert!(
        html.contains("id=\"legend\"") && html.contains("traffic that does not cooperate"),
        "no legend in run.html"
    );
    assert!(tmp.path().join("out/eval/table.md").exists());
}

#[test]
fn a_preset_file_of_ones_own_is_drawn_by_the_viewers_and_unknown_names_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let boat = root().join("scenarios/own/boat.toml");
    let cfg = tmp.path().join("c.toml");
    std::fs::write(
        &cfg,
        "vessel = \"harbour-launch\"\n[planner]\nn_samples = 128\nn_steps = 30\n",
    )
    .unwrap();
    let o = gracht_in(
        tmp.path(),
        &[
            "run",
            "--map",
            "prinsengracht",
            "--vessels",
            "2",
            "--vessel-presets",
            boat.to_str().unwrap(),
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("vessel = \"harbour-launch\""), "{config}");
    let frame = tmp.path().join("f.png");
    let o = gracht_in(
        tmp.path(),
        &[
            "animate",
            run.to_str().unwrap(),
            "--at",
            "5",
            "--out",
            frame.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    // Without the preset file, the name is unknown: the error says where presets come from.
    let o = gracht_in(
        tmp.path(),
        &[
            "run",
            "--map",
            "PG",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            "x",
            "--quiet",
        ],
    );
    assert!(!o.status.success());
    let e = text(&o);
    assert!(
        e.contains("harbour-launch") && e.contains("--vessel-presets"),
        "{e}"
    );
    // A preset file that lacks it, or has a bad value: the file (and preset and key) named.
    let other = tmp.path().join("boats.toml");
    let refused = |edit: (&str, &str)| -> String {
        let edited = std::fs::read_to_string(&boat)
            .unwrap()
            .replace(edit.0, edit.1);
        std::fs::write(&other, edited).unwrap();
        let o = gracht_in(
            tmp.path(),
            &[
                "run",
                "--map",
                "PG",
                "--vessel-presets",
                other.to_str().unwrap(),
                "--config",
                cfg.to_str().unwrap(),
                "--out",
                "x",
                "--quiet",
            ],
        );
        assert!(!o.status.success(), "{}", text(&o));
        text(&o)
    };
    let e = refused(("[harbour-launch]", "[tug]"));
    assert!(e.contains("boats.toml") && e.contains("tug"), "{e}");
    let e = refused(("beam_m = 2.2", "beam_m = -2.2"));
    assert!(
        e.contains("boats.toml") && e.contains("harbour-launch") && e.contains("beam_m"),
        "{e}"
    );
}

#[test]
fn a_saved_scenario_sails_again_exactly_from_another_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    // Saved into a folder that does not exist yet, from a scenario with relative paths (map,
    // preset file and track), with a seed of its own.
    let saved = tmp.path().join("new/folder/saved.toml");
    let o = gracht_in(
        &root(),
        &[
            "run",
            "--scenario",
            "scenarios/own/own.toml",
            "--seed",
            "5",
            "--samples",
            "128",
            "--steps",
            "30",
            "--save-scenario",
            saved.to_str().unwrap(),
            "--out",
            a.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let file = std::fs::read_to_string(&saved).unwrap();
    assert!(file.contains("seed = 5"), "{file}");
    // From another folder, without --seed: the same run.
    let o = gracht_in(
        tmp.path(),
        &[
            "run",
            "--scenario",
            saved.to_str().unwrap(),
            "--samples",
            "128",
            "--steps",
            "30",
            "--out",
            b.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}\n{file}", text(&o));
    let (ta, tb) = (
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap(),
    );
    assert!(ta == tb, "the saved scenario sailed differently");
}

#[test]
fn defaults_that_would_trap_say_what_to_do() {
    let tmp = tempfile::tempdir().unwrap();
    // A map without `high` regions: which it has, and the flag to use.
    let o = gracht_in(
        tmp.path(),
        &["run", "--map", "amstel", "--out", "x", "--quiet"],
    );
    let e = text(&o);
    assert!(
        !o.status.success() && e.contains("`low`") && e.contains("--regions low"),
        "{e}"
    );
    // A map without any regions: a scenario file.
    let yaml = root().join("scenarios/mixed-canal/canal.yaml");
    let o = gracht_in(
        tmp.path(),
        &[
            "run",
            "--map",
            yaml.to_str().unwrap(),
            "--out",
            "x",
            "--quiet",
        ],
    );
    let e = text(&o);
    assert!(!o.status.success() && e.contains("--scenario"), "{e}");
    // `--model shipped` names the shipped model.
    let o = gracht_in(
        tmp.path(),
        &["bench", "predictor", "--model", "shipped", "--calls", "2"],
    );
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_suite_sails_on_a_users_own_map() {
    let tmp = tempfile::tempdir().unwrap();
    let pg = std::fs::read_to_string(root().join("maps/prinsengracht.toml")).unwrap();
    let mine = tmp.path().join("my.toml");
    std::fs::write(
        &mine,
        pg.replace("code = \"PG\"", "code = \"MY\"")
            .replace("name = \"prinsengracht\"", "name = \"my-crossing\""),
    )
    .unwrap();
    let out = tmp.path().join("suite");
    let args = |maps: &str, out: &Path| -> Vec<String> {
        [
            "suite",
            "high",
            "--maps",
            maps,
            "--experiments",
            "1",
            "--methods",
            "ia-mppi-cvm",
            "--samples",
            "64",
            "--steps",
            "20",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]
        .map(String::from)
        .to_vec()
    };
    let maps = format!("{},PG", mine.display());
    let a = args(&maps, &out);
    let o = gracht_in(
        tmp.path(),
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(runs.contains("\nmy-crossing-000,my-crossing,0,"), "{runs}");
    assert!(runs.contains("\nprinsengracht-000,"), "{runs}");
    // A file named as a shipped map is refused, naming both.
    let clash = tmp.path().join("pg.toml");
    std::fs::write(&clash, &pg).unwrap();
    let b = args(clash.to_str().unwrap(), &tmp.path().join("s2"));
    let o = gracht_in(
        tmp.path(),
        &b.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let e = text(&o);
    assert!(
        !o.status.success() && e.contains("pg.toml") && e.contains("prinsengracht"),
        "{e}"
    );
}

/// The real development recording (tests may read it where it lies).
const REAL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/amsterdam-real-dev"
);

#[test]
fn the_predictor_trains_on_a_recording_beside_a_dataset() {
    assert!(
        Path::new(REAL).exists(),
        "{REAL} is missing: the real development data lives in shared/data (see its README)"
    );
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    let o = gracht_in(
        tmp.path(),
        &[
            "dataset",
            "generate",
            "--preset",
            "tiny",
            "--out",
            ds.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let (data, map) = (
        format!("{REAL}/trajectories.parquet"),
        format!("{REAL}/map.yaml"),
    );
    let train = |out: &str, validation: &str| {
        gracht_in(
            tmp.path(),
            &[
                "predictor",
                "train",
                "--data",
                ds.to_str().unwrap(),
                "--out",
                out,
                "--smoke",
                "--max-steps",
                "3",
                "--validation-split",
                "test",
                "--real",
                &data,
                "--real-map",
                &map,
                "--real-train-s",
                "0..300",
                "--real-validation-s",
                validation,
                "--quiet",
            ],
        )
    };
    let alone = gracht_in(
        tmp.path(),
        &[
            "predictor",
            "train",
            "--data",
            ds.to_str().unwrap(),
            "--out",
            "alone",
            "--smoke",
            "--max-steps",
            "3",
            "--validation-split",
            "test",
            "--quiet",
        ],
    );
    assert!(alone.status.success(), "{}", text(&alone));
    let o = train("with-real", "300..400");
    assert!(o.status.success(), "{}", text(&o));
    // The recording's windows are added to the dataset's.
    let windows = |o: &Output| -> usize {
        let t = text(o);
        let w = t
            .split(" training / ")
            .next()
            .and_then(|s| s.rsplit(' ').next())
            .unwrap_or_default()
            .to_string();
        w.parse()
            .unwrap_or_else(|_| panic!("no window count in {t}"))
    };
    assert!(
        windows(&o) > windows(&alone) + 1000,
        "{} vs {}",
        text(&o),
        text(&alone)
    );
    // Overlapping time ranges are refused, naming both.
    let o = train("overlap", "200..400");
    let e = text(&o);
    assert!(
        !o.status.success() && e.contains("--real-train-s 0..300") && e.contains("overlap"),
        "{e}"
    );
}
