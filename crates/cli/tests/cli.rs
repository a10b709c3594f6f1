//! End-to-end tests of the `gracht` binary.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::{Command, Output};

fn gracht(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(args)
        .output()
        .expect("the gracht binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failed run: exit code 2 and `error: …` on stderr, nothing on stdout.
fn assert_error(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let e = stderr(o);
    assert!(e.starts_with("error: "), "{e}");
    assert!(stdout(o).is_empty(), "{}", stdout(o));
    e
}

#[test]
fn maps_list_shows_every_shipped_map() {
    let o = gracht(&["maps", "list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for code in ["HG", "PG", "BG", "OC", "AM"] {
        assert!(
            out.lines().any(|l| l.starts_with(code)),
            "{code} missing:\n{out}"
        );
    }
    assert!(
        out.contains("323 × 204") && out.contains("dataset"),
        "{out}"
    );
}

#[test]
fn maps_show_writes_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    // A folder that does not exist yet.
    let png = dir.path().join("pictures").join("pg.png");
    let o = gracht(&[
        "maps",
        "show",
        "prinsengracht",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).trim(), png.display().to_string());
    let img = image::open(&png).unwrap();
    assert_eq!(img.width(), 1600);
    assert!(img.height() > 1000);

    let svg = dir.path().join("hg.svg");
    let o = gracht(&[
        "maps",
        "show",
        "HG",
        "--out",
        svg.to_str().unwrap(),
        "--no-regions",
        "--width",
        "800",
        "--resolution",
        "0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg width=\"800\""), "{}", &text[..60]);
    assert!(text.contains("Herengracht"));
    assert!(
        !text.contains("hg-high-east"),
        "regions drawn despite --no-regions"
    );
}

#[test]
fn unknown_map_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = gracht(&[
        "maps",
        "show",
        "keizersgracht",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = assert_error(&o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(
        e.contains("keizersgracht") && e.contains("prinsengracht"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn malformed_map_file_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("broken.toml");
    // The water ring is not closed (its last point does not repeat the first), on line 8.
    std::fs::write(
        &map,
        "code = \"BR\"\nname = \"broken\"\ndescription = \"approximate test map\"\n\
         width_m = 50.0\nheight_m = 20.0\n\n[[water]]\nname = \"canal\"\n\
         points = [[0.0, 5.0], [50.0, 5.0], [50.0, 15.0], [0.0, 15.0]]\n",
    )
    .unwrap();
    let out = dir.path().join("broken.png");
    let o = gracht(&[
        "maps",
        "show",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = assert_error(&o);
    assert!(e.contains("broken.toml") && e.contains("line 9"), "{e}");

    // A TOML syntax error names the file and the line too.
    std::fs::write(&map, "code = \"BR\"\nname = broken\n").unwrap();
    let e = assert_error(&gracht(&[
        "maps",
        "show",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("broken.toml") && e.contains("line 2"), "{e}");
}

#[test]
fn map_server_yaml_with_missing_image_names_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("harbour.yaml");
    std::fs::write(
        &yaml,
        "image: harbour.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let out = dir.path().join("harbour.png");
    let e = assert_error(&gracht(&[
        "maps",
        "show",
        yaml.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        e.contains("harbour.yaml") && e.contains("harbour.pgm"),
        "{e}"
    );
}

#[test]
fn map_server_map_renders() {
    let dir = tempfile::tempdir().unwrap();
    let img = image::GrayImage::from_fn(200, 80, |_, y| {
        if (20..60).contains(&y) {
            image::Luma([254])
        } else {
            image::Luma([0])
        }
    });
    img.save(dir.path().join("canal.pgm")).unwrap();
    let yaml = dir.path().join("canal.yaml");
    std::fs::write(
        &yaml,
        "image: canal.pgm\nresolution: 0.25\norigin: [-5.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let out = dir.path().join("canal.png");
    let o = gracht(&[
        "maps",
        "show",
        yaml.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--width",
        "600",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(image::open(&out).unwrap().width(), 600);
}

#[test]
fn bad_command_lines_exit_2() {
    // clap's own usage errors.
    let o = gracht(&["maps", "show", "pg"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    let o = gracht(&["maps", "show", "pg", "--out", "x.png", "--width", "10"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--width"), "{}", stderr(&o));
    let o = gracht(&["fly"]);
    assert_eq!(o.status.code(), Some(2));
    // --help is not an error.
    let o = gracht(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("maps"));

    // An output format we cannot write.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pg.jpg");
    let e = assert_error(&gracht(&[
        "maps",
        "show",
        "pg",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("pg.jpg") && e.contains(".png"), "{e}");
    assert!(!Path::new(&out).exists());
}

#[test]
fn run_writes_log_picture_summary_and_config() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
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
        "--out",
        out.to_str().unwrap(),
        "--config",
        cfg,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = stdout(&o);
    assert!(
        line.contains("open-crossing") && line.contains("seed 3"),
        "{line}"
    );
    for f in ["trajectory.csv", "run.png", "summary.json", "config.toml"] {
        assert!(out.join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["n_vessels"], 2);
    assert_eq!(summary["vessels"].as_array().unwrap().len(), 2);
    assert!(summary["planner_ms_per_step"]["median"].as_f64().unwrap() > 0.0);
    let label = summary["outcome_label"].as_str().unwrap();
    assert!(line.contains(label), "{line}");
    // The log reads back and holds both vessels from t = 0.
    let log = gracht_world::log::read_csv(&out.join("trajectory.csv")).unwrap();
    assert!(log.iter().any(|r| r.vessel_id == 1 && r.timestamp == 0.0));
    let resolved = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        resolved.contains("n_samples = 256") && resolved.contains("seed = 3"),
        "{resolved}"
    );
}

#[test]
fn run_rejects_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let e = assert_error(&gracht(&[
        "run",
        "--map",
        "pg",
        "--vessels",
        "4",
        "--regions",
        "middle",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("middle"), "{e}");
    let bad = dir.path().join("bad.toml");
    // An unknown key names the file and the key; a bad value of the cooperation estimator's or
    // overtaking's settings (checked like the others') names its key.
    for (text, names) in [
        ("[planner]\nlamda = 1.0\n", &["bad.toml", "lamda"][..]),
        (
            "[planner.cooperation]\nprior = 1.5\n",
            &["cooperation.prior"][..],
        ),
        (
            "[planner.cooperation]\npriors = 0.5\n",
            &["bad.toml", "priors"][..],
        ),
        (
            "[planner.overtake]\nenabled = true\nmax_course_deg = 95.0\n",
            &["overtake.max_course_deg"][..],
        ),
        (
            "[planner.overtake]\novertake = true\n",
            &["bad.toml", "overtake"][..],
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let e = assert_error(&gracht(&[
            "run",
            "--map",
            "pg",
            "--out",
            out.to_str().unwrap(),
            "--config",
            bad.to_str().unwrap(),
        ]));
        assert!(names.iter().all(|n| e.contains(n)), "{text}: {e}");
    }
    // Open crossing has no high regions.
    let e = assert_error(&gracht(&[
        "run",
        "--map",
        "oc",
        "--regions",
        "high",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    assert!(e.contains("open-crossing") && e.contains("high"), "{e}");
}

#[test]
fn bench_planner_prints_ms_per_iteration() {
    let o = gracht(&[
        "bench",
        "planner",
        "--samples",
        "64",
        "--steps",
        "20",
        "--vessels",
        "2",
        "--iterations",
        "3",
        "--warmup",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.contains("ms per iteration") && s.contains("K = 64") && s.contains("N = 2"),
        "{s}"
    );
    let o = gracht(&[
        "bench",
        "planner",
        "--samples",
        "64",
        "--steps",
        "20",
        "--iterations",
        "2",
        "--decoupled",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).starts_with("decoupled MPPI planner"),
        "{}",
        stdout(&o)
    );
    // The whole decentralized step: every vessel's planner and the forecasts.
    let o = gracht(&[
        "bench",
        "step",
        "--samples",
        "64",
        "--steps",
        "3",
        "--simd",
        "avx2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).starts_with("ia-mppi-cvm step on prinsengracht")
            && stdout(&o).contains("median of 3;")
            && stdout(&o).contains("avx2"),
        "{}",
        stdout(&o)
    );
    let o = gracht(&["bench", "step", "--simd", "sse"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("expected auto, avx2 or avx512"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn dataset_generate_stats_check_show() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let o = gracht(&[
        "dataset",
        "generate",
        "--preset",
        "tiny",
        "--maps",
        "open-crossing",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("complete"), "{}", stdout(&o));
    let o = gracht(&["dataset", "stats", out.to_str().unwrap()]);
    assert!(
        o.status.success() && stdout(&o).contains("| open-crossing | 2 |"),
        "{}",
        stdout(&o)
    );
    let o = gracht(&["dataset", "check", out.to_str().unwrap()]);
    assert!(
        o.status.success() && stdout(&o).contains("valid"),
        "{}",
        stderr(&o)
    );
    let pics = dir.path().join("pics");
    let o = gracht(&[
        "dataset",
        "show",
        out.to_str().unwrap(),
        "--out",
        pics.to_str().unwrap(),
        "--width",
        "400",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(pics.join("open-crossing.png").metadata().unwrap().len() > 0);
    // Chosen experiments (the open crossing's are 2 and 3 in the tiny preset); an id the
    // dataset does not have is an error naming it.
    let chosen = dir.path().join("chosen");
    let show = |ids: &str| {
        gracht(&[
            "dataset",
            "show",
            out.to_str().unwrap(),
            "--out",
            chosen.to_str().unwrap(),
            "--experiments",
            ids,
            "--width",
            "400",
        ])
    };
    let o = show("3");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(chosen.join("open-crossing.png").metadata().unwrap().len() > 0);
    let e = assert_error(&show("3,77"));
    assert!(e.contains("77"), "{e}");
    // Bad input: unknown preset, malformed shard, a folder that is no dataset.
    let e = assert_error(&gracht(&[
        "dataset",
        "generate",
        "--preset",
        "huge",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("huge"), "{e}");
    let e = assert_error(&gracht(&[
        "dataset",
        "generate",
        "--shard",
        "2/2",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("2/2"), "{e}");
    let e = assert_error(&gracht(&["dataset", "check", dir.path().to_str().unwrap()]));
    assert!(e.contains("metadata.json"), "{e}");
}

/// A tiny recorded run (2 vessels on the open crossing, the tiny planner).
fn tiny_run(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("run");
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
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
        "--out",
        out.to_str().unwrap(),
        "--config",
        cfg,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

/// `dataset generate --preset tiny --quiet --out OUT` with `extra` arguments.
fn generate_tiny(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "dataset",
        "generate",
        "--preset",
        "tiny",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    gracht(&args)
}

fn find_browser() -> Option<std::path::PathBuf> {
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|b| std::env::split_paths(&path).map(move |d| d.join(b)))
        .find(|p| p.is_file())
}

#[test]
fn html_replay_plays_in_a_real_browser() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    // `gracht run` writes the viewer next to the picture; `gracht view` writes it anywhere.
    assert!(run.join("run.html").metadata().unwrap().len() > 0);
    let html = dir.path().join("view/replay.html");
    let o = gracht(&[
        "view",
        run.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "the page must not load anything"
    );
    let Some(browser) = find_browser() else {
        assert!(
            std::env::var_os("GRACHT_REQUIRE_BROWSER").is_none(),
            "GRACHT_REQUIRE_BROWSER is set but no chromium is on PATH"
        );
        eprintln!(
            "SKIPPED html_replay_plays_in_a_real_browser: no chromium on PATH (Debian: apt-get install chromium)"
        );
        return;
    };
    let url = format!("file://{}#selftest", html.display());
    let out = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=10000",
            "--dump-dom",
            &url,
        ])
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom
        .find("<pre id=\"selftest\">")
        .expect("selftest block in the DOM")
        + "<pre id=\"selftest\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end]
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    let r: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(r["done"], true, "{r}");
    assert_eq!(r["errors"], serde_json::json!([]), "JavaScript errors: {r}");
    // Play: the clock advanced and vessel 0 moved; pause; the slider jumps; step ±1.
    assert_eq!(r["playing"], true, "{r}");
    assert!(r["frame1"].as_u64().unwrap() > 0, "{r}");
    assert_ne!(r["clock1"], r["clock0"], "{r}");
    assert_ne!(r["pos1"], r["pos0"], "{r}");
    assert_eq!(r["paused"], true, "{r}");
    let frames = r["frames"].as_u64().unwrap();
    let f2 = r["frame2"].as_u64().unwrap();
    assert_eq!(f2, (frames - 1) * 3 / 4, "{r}");
    assert_eq!(r["clock2"], format!("t = {:.1} s", f2 as f64 * 0.1), "{r}");
    assert_eq!(r["frame3"].as_u64().unwrap(), f2 + 1);
    assert_eq!(r["frame4"].as_u64().unwrap(), f2 - 1);
    assert!(r["info"].as_str().unwrap().starts_with("vessel 0"), "{r}");
    // A screenshot, kept as a test artifact.
    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let o = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=4000",
            "--window-size=1280,800",
        ])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(
        shot.metadata().map(|m| m.len() > 10_000).unwrap_or(false),
        "no screenshot: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("screenshot kept at {}", shot.display());
}

#[test]
fn animate_writes_a_gif_whose_frames_differ() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    let gif_path = dir.path().join("anim/run.gif");
    let o = gracht(&[
        "animate",
        run.to_str().unwrap(),
        "--out",
        gif_path.to_str().unwrap(),
        "--width",
        "400",
        "--fps",
        "5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let expected = (summary["sim_time_s"].as_f64().unwrap() * 5.0).floor() as usize + 1;
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let (w, h) = (dec.width(), dec.height());
    assert_eq!(w, 400);
    let mut frames = 0;
    let mut changed_later = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        if frames == 0 {
            assert_eq!((f.width, f.height), (w, h), "the first frame is whole");
        } else if f.buffer.iter().any(|i| Some(*i) != f.transparent) {
            changed_later += 1;
        }
        frames += 1;
    }
    assert_eq!(frames, expected);
    // Every later frame changes something (the clock at least, and the vessels while they move).
    assert!(
        changed_later >= frames - 1,
        "{changed_later} of {} later frames changed",
        frames - 1
    );
    // A run without recorded plans still animates.
    std::fs::remove_file(run.join("plans.json")).unwrap();
    let o = gracht(&[
        "animate",
        run.to_str().unwrap(),
        "--out",
        gif_path.to_str().unwrap(),
        "--width",
        "300",
        "--fps",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = assert_error(&gracht(&[
        "animate",
        dir.path().to_str().unwrap(),
        "--out",
        gif_path.to_str().unwrap(),
    ]));
    assert!(e.contains("summary.json"), "{e}");
}

#[test]
fn run_decentralized_methods_record_estimated_goals() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dec");
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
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
        out.to_str().unwrap(),
        "--config",
        cfg,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let plans: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plans.json")).unwrap()).unwrap();
    let first = &plans["frames"][0]["vessels"][0];
    assert_eq!(first["estimated"].as_array().unwrap().len(), 1, "{first}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["method"], "ia-mppi-cvm");
    let e = assert_error(&gracht(&[
        "run",
        "--map",
        "oc",
        "--regions",
        "low",
        "--method",
        "ia-mppi-nope",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    // An unknown estimator is refused, naming the known ones.
    assert!(e.contains("nope") && e.contains("lbm"), "{e}");
}

#[test]
fn suite_writes_rows_table_plots_and_config_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("two.toml");
    std::fs::write(
        &cfg,
        "n_vessels = 2\n[planner]\nn_samples = 64\nn_steps = 30\n",
    )
    .unwrap();
    let out = dir.path().join("suite");
    let args = [
        "suite",
        "decoupled",
        "--maps",
        "OC",
        "--experiments",
        "1",
        "--methods",
        "mppi-cvm,ia-mppi-comm",
        "--config",
        cfg.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("| OC | MPPI-CVM |"), "{}", stdout(&o));
    for f in [
        "runs.csv",
        "table.md",
        "distance.png",
        "time.png",
        "config.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let resolved = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(resolved.contains("n_samples = 64") && resolved.contains("open-crossing"));
    // Run again: nothing left to do.
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("2 already done, ran 0"),
        "{}",
        stdout(&o)
    );

    // Bad input names what is wrong.
    let e = assert_error(&gracht(&[
        "suite",
        "medium",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("medium"), "{e}");
    let e = assert_error(&gracht(&[
        "suite",
        "high",
        "--methods",
        "mppi-comm",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("mppi-comm"), "{e}");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "n_vesels = 2\n").unwrap();
    let e = assert_error(&gracht(&[
        "suite",
        "high",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("bad.toml") && e.contains("n_vesels"), "{e}");
}

#[test]
fn players_refuse_damaged_logs_and_their_own_inputs_as_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    let log = run.join("trajectory.csv");
    let original = std::fs::read_to_string(&log).unwrap();
    // The run's own files are never outputs.
    for own in ["trajectory.csv", "summary.json"] {
        let target = run.join(own);
        let before = std::fs::read(&target).unwrap();
        for cmd in ["view", "animate"] {
            let e = assert_error(&gracht(&[
                cmd,
                run.to_str().unwrap(),
                "--out",
                target.to_str().unwrap(),
            ]));
            assert!(e.contains("own") && e.contains(own), "{e}");
            assert_eq!(
                std::fs::read(&target).unwrap(),
                before,
                "{cmd} touched {own}"
            );
        }
    }
    // Truncated at a row boundary (the last 20 rows gone) and shuffled: both players refuse, and
    // an existing output stays as it was.
    let lines: Vec<&str> = original.lines().collect();
    let truncated = lines[..lines.len() - 20].join("\n") + "\n";
    let mut shuffled = lines.clone();
    shuffled.swap(3, 9);
    let shuffled = shuffled.join("\n") + "\n";
    let keep = dir.path().join("keep.html");
    std::fs::write(&keep, "old").unwrap();
    for (what, text) in [("truncated", truncated), ("shuffled", shuffled)] {
        std::fs::write(&log, text).unwrap();
        for cmd in ["view", "animate"] {
            let e = assert_error(&gracht(&[
                cmd,
                run.to_str().unwrap(),
                "--out",
                keep.to_str().unwrap(),
            ]));
            assert!(e.contains("trajectory.csv"), "{what} {cmd}: {e}");
        }
        assert_eq!(std::fs::read_to_string(&keep).unwrap(), "old");
    }
    std::fs::write(&log, &original).unwrap();
    let o = gracht(&[
        "view",
        run.to_str().unwrap(),
        "--out",
        keep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_config_files_planner_seed_is_used_unless_seed_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("seeded.toml");
    let tiny = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../configs/tiny.toml"
    ))
    .unwrap();
    std::fs::write(&cfg, &tiny).unwrap();
    let with_seed = |extra: &[&str], name: &str| -> toml::Value {
        let out = dir.path().join(name);
        let mut args = vec![
            "run",
            "--map",
            "open-crossing",
            "--vessels",
            "1",
            "--regions",
            "low",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = gracht(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap()
    };
    // The file does not set planner.seed: the run's seed (default 1) seeds the planner.
    assert_eq!(with_seed(&[], "a")["planner"]["seed"].as_integer(), Some(1));
    // The file sets it: used, unless --seed is given.
    let mut v: toml::Value = toml::from_str(&tiny).unwrap();
    v["planner"]
        .as_table_mut()
        .unwrap()
        .insert("seed".into(), toml::Value::Integer(7));
    std::fs::write(&cfg, toml::to_string(&v).unwrap()).unwrap();
    assert_eq!(with_seed(&[], "b")["planner"]["seed"].as_integer(), Some(7));
    assert_eq!(
        with_seed(&["--seed", "3"], "c")["planner"]["seed"].as_integer(),
        Some(3)
    );
}

#[test]
fn run_never_mixes_two_runs_in_one_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "old run").unwrap();
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
    let args = |force: bool| {
        let mut a = vec![
            "run",
            "--map",
            "open-crossing",
            "--vessels",
            "2",
            "--regions",
            "low",
            "--config",
            cfg,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        if force {
            a.push("--force");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    // A non-empty folder needs --force.
    let e = assert_error(
        &Command::new(env!("CARGO_BIN_EXE_gracht"))
            .args(args(false))
            .output()
            .unwrap(),
    );
    assert!(e.contains("not empty") && e.contains("--force"), "{e}");
    // Killed mid-episode (four vessels across Bloemgracht at the paper's K and T: a minute or
    // more of planning, killed after 1.5 s): the old run is intact.
    let slow: Vec<String> = [
        "run",
        "--map",
        "bloemgracht",
        "--vessels",
        "4",
        "--regions",
        "low",
        "--samples",
        "4500",
        "--steps",
        "100",
        "--force",
        "--quiet",
        "--out",
    ]
    .iter()
    .map(|a| a.to_string())
    .chain([out.to_str().unwrap().to_string()])
    .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(&slow)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "old run"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    // With --force to the end: the new run replaces it whole, and no staging folder is left.
    let o = Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(args(true))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(s.contains("format_version"), "{s}");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["r".to_string()], "{names:?}");
}

#[test]
fn closed_or_full_stdout_is_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("pg.png");
    let cmds: [&[&str]; 2] = [
        &["maps", "list"],
        &["maps", "show", "PG", "--out", png.to_str().unwrap()],
    ];
    for args in cmds {
        // A reader that has gone: the command ends quietly.
        let mut child = Command::new(env!("CARGO_BIN_EXE_gracht"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        // A full device: an error message and exit code 2.
        if Path::new("/dev/full").exists() {
            let full = std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap();
            let o = Command::new(env!("CARGO_BIN_EXE_gracht"))
                .args(args)
                .stdout(full)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(2), "{args:?}");
            let e = stderr(&o);
            assert!(
                e.contains("standard output") && !e.contains("panicked"),
                "{e}"
            );
        }
    }
}

#[test]
fn animate_bounds_its_frames_and_keeps_the_old_file_on_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    let keep = dir.path().join("keep.gif");
    std::fs::write(&keep, "old gif").unwrap();
    for bad in [
        &["--speed", "1e-9"][..],
        &["--width", "0"][..],
        &["--fps", "0"][..],
    ] {
        let mut args = vec![
            "animate",
            run.to_str().unwrap(),
            "--out",
            keep.to_str().unwrap(),
        ];
        args.extend_from_slice(bad);
        let e = assert_error(&gracht(&args));
        assert!(e.contains("keep.gif"), "{bad:?}: {e}");
        assert_eq!(
            std::fs::read_to_string(&keep).unwrap(),
            "old gif",
            "{bad:?}"
        );
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            2,
            "{bad:?}: leftovers"
        );
    }
}

#[test]
fn a_summarys_map_source_is_never_echoed_and_is_relative_to_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    let sp = run.join("summary.json");
    let original = std::fs::read_to_string(&sp).unwrap();
    let with_source = |src: &str| {
        let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
        v["map_source"] = src.into();
        std::fs::write(&sp, v.to_string()).unwrap();
    };
    // A secret-looking file outside the run: refused without quoting it.
    let secret = dir.path().join("passwd");
    std::fs::write(&secret, "root:x:0:0:TOPSECRET\n").unwrap();
    with_source(secret.to_str().unwrap());
    let out = dir.path().join("v.html");
    let e = assert_error(&gracht(&[
        "view",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        !e.contains("TOPSECRET") && e.contains("not a map file"),
        "{e}"
    );
    // A relative map file is looked up beside the run, not in the working directory.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../maps/open-crossing.toml"
    ))
    .unwrap();
    std::fs::write(run.join("oc.toml"), text).unwrap();
    with_source("oc.toml");
    let o = gracht(&[
        "view",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn thread_counts_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("threads.toml");
    std::fs::write(&cfg, "[planner]\nn_threads = 100000\n").unwrap();
    let out = dir.path().join("r");
    let e = assert_error(&gracht(&[
        "run",
        "--map",
        "OC",
        "--regions",
        "low",
        "--vessels",
        "1",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("planner.n_threads") && e.contains("256"), "{e}");
    let e = assert_error(&gracht(&[
        "run",
        "--map",
        "OC",
        "--regions",
        "low",
        "--vessels",
        "1",
        "--threads",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("planner.n_threads"), "{e}");
    // Parallel commands use at most the machine's cores, and say so.
    let ds = dir.path().join("tiny");
    let o = gracht(&[
        "dataset",
        "generate",
        "--preset",
        "tiny",
        "--threads",
        "100000",
        "--quiet",
        "--out",
        ds.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("more than this machine's"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn predictor_train_eval_and_bench_on_the_tiny_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("ds");
    let o = gracht(&[
        "dataset",
        "generate",
        "--preset",
        "tiny",
        "--out",
        ds.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let model = dir.path().join("model");
    // The tiny preset has no validation split: refused with a hint.
    let e = assert_error(&gracht(&[
        "predictor",
        "train",
        "--data",
        ds.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--smoke",
        "--quiet",
    ]));
    assert!(
        e.contains("splits.json") && e.contains("--validation-split test"),
        "{e}"
    );
    let o = gracht(&[
        "predictor",
        "train",
        "--data",
        ds.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--smoke",
        "--max-steps",
        "30",
        "--validation-split",
        "test",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("trained 30 steps"), "{}", stdout(&o));
    for f in [
        "config.json",
        "normalisation.json",
        "encoder.safetensors",
        "model.safetensors",
        "curve.csv",
    ] {
        assert!(model.join(f).exists(), "{f}");
    }
    let eval = dir.path().join("eval");
    // Its empty validation split is named as such, not as tracks too short.
    let e = assert_error(&gracht(&[
        "predictor",
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--data",
        ds.to_str().unwrap(),
        "--split",
        "validation",
        "--out",
        eval.to_str().unwrap(),
    ]));
    assert!(
        e.contains("validation split") && e.contains("is empty") && e.contains("splits.json"),
        "{e}"
    );
    let o = gracht(&[
        "predictor",
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--data",
        ds.to_str().unwrap(),
        "--split",
        "all",
        "--out",
        eval.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(eval.join("table.md")).unwrap();
    for m in ["prinsengracht", "open-crossing", "amstel"] {
        assert!(table.contains(m), "{table}");
        assert!(eval.join(format!("fig4-{m}.png")).metadata().unwrap().len() > 1000);
    }
    // A trajectory file with another map works too.
    let o = gracht(&[
        "predictor",
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--data",
        ds.join("trajectories.parquet").to_str().unwrap(),
        "--map",
        "open-crossing",
        "--out",
        eval.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let windows = std::fs::read_to_string(eval.join("windows.csv")).unwrap();
    assert!(
        windows.starts_with("map,experiment_id,vessel_id,t_s,speed_mps"),
        "{windows}"
    );
    assert!(windows.lines().count() > 1);
    // The model's files are checked against its SHA256SUMS: a changed file is refused; `predictor
    // seal` records the files as they are (for a folder you vouch for), after loading them.
    let eval_model = || {
        gracht(&[
            "predictor",
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--data",
            ds.join("trajectories.parquet").to_str().unwrap(),
            "--map",
            "open-crossing",
            "--out",
            eval.to_str().unwrap(),
        ])
    };
    let norm = model.join("normalisation.json");
    let text = std::fs::read_to_string(&norm).unwrap();
    std::fs::write(&norm, text.replace(':', ": ")).unwrap();
    let e = assert_error(&eval_model());
    assert!(
        e.contains("normalisation.json") && e.contains("changed or damaged"),
        "{e}"
    );
    let o = gracht(&["predictor", "seal", model.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = eval_model();
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&norm, r#"{"velocity_scale_mps": 1e308}"#).unwrap();
    let e = assert_error(&gracht(&["predictor", "seal", model.to_str().unwrap()]));
    assert!(e.contains("velocity_scale_mps"), "{e}");
    std::fs::write(&norm, &text).unwrap();
    let o = gracht(&["predictor", "seal", model.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A map that does not exist is named as the option it came from; a time range with no
    // records is refused naming the file; the shipped model needs --out.
    let data = ds.join("trajectories.parquet");
    let e = assert_error(&gracht(&[
        "predictor",
        "eval",
        "--data",
        data.to_str().unwrap(),
        "--map",
        "nowhere",
        "--out",
        eval.to_str().unwrap(),
    ]));
    assert!(
        e.contains("--map nowhere") && e.contains("unknown map"),
        "{e}"
    );
    let e = assert_error(&gracht(&[
        "predictor",
        "eval",
        "--data",
        data.to_str().unwrap(),
        "--time-s",
        "1e9..",
        "--out",
        eval.to_str().unwrap(),
    ]));
    assert!(
        e.contains("--time-s") && e.contains("trajectories.parquet"),
        "{e}"
    );
    let e = assert_error(&gracht(&[
        "predictor",
        "eval",
        "--data",
        data.to_str().unwrap(),
    ]));
    assert!(e.contains("--out"), "{e}");
    // One decentralized episode with the model just trained (and its refusal for a method that
    // uses no model).
    let run = dir.path().join("run");
    let run_args = |method: &str| {
        vec![
            "run".to_string(),
            "--map".into(),
            "open-crossing".into(),
            "--vessels".into(),
            "2".into(),
            "--regions".into(),
            "low".into(),
            "--method".into(),
            method.into(),
            "--model".into(),
            model.display().to_string(),
            "--samples".into(),
            "64".into(),
            "--steps".into(),
            "20".into(),
            "--out".into(),
            run.display().to_string(),
            "--quiet".into(),
        ]
    };
    let args = run_args("ia-mppi-lbm");
    let o = gracht(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(run.join("summary.json")).unwrap();
    assert!(summary.contains("ia-mppi-lbm"), "{summary}");
    let args = run_args("ia-mppi-cvm");
    let e = assert_error(&gracht(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    ));
    assert!(e.contains("--model") && e.contains("-lbm"), "{e}");
    // A broken model folder names the missing file.
    std::fs::remove_file(model.join("encoder.safetensors")).unwrap();
    let e = assert_error(&gracht(&[
        "predictor",
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--data",
        ds.to_str().unwrap(),
    ]));
    assert!(e.contains("encoder.safetensors"), "{e}");
    let args = run_args("mppi-lbm");
    let e = assert_error(&gracht(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    ));
    assert!(e.contains("encoder.safetensors"), "{e}");
    let o = gracht(&["bench", "predictor", "--calls", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("ms per ego forecast"), "{}", stdout(&o));
}

#[test]
fn suite_shards_from_slurm_merge_into_the_unsharded_suite() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("two.toml");
    std::fs::write(
        &cfg,
        "n_vessels = 2\n[planner]\nn_samples = 64\nn_steps = 20\n",
    )
    .unwrap();
    let common = |out: &Path| -> Vec<String> {
        [
            "suite",
            "decoupled",
            "--maps",
            "OC",
            "--experiments",
            "1",
            "--methods",
            "mppi-cvm,ia-mppi-comm",
            "--config",
            cfg.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let whole = dir.path().join("whole");
    let o = gracht(
        &common(&whole)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Two Slurm array tasks (--array=1-2): SLURM_ARRAY_TASK_ID − MIN of COUNT.
    let mut shards = Vec::new();
    for id in ["1", "2"] {
        let out = dir.path().join(format!("task-{id}"));
        let mut args = common(&out);
        args.extend(["--shard".to_string(), "slurm".to_string()]);
        let o = Command::new(env!("CARGO_BIN_EXE_gracht"))
            .args(&args)
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("gracht suite merge"), "{}", stdout(&o));
        shards.push(out.to_str().unwrap().to_string());
    }
    // Without the array's environment, --shard slurm says what is missing.
    let mut args = common(&dir.path().join("none"));
    args.extend(["--shard".to_string(), "slurm".to_string()]);
    let o = Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args(&args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("SLURM_ARRAY_TASK_ID is not set"),
        "{}",
        stderr(&o)
    );

    let merged = dir.path().join("merged");
    let mut args = vec!["suite", "merge", "--out", merged.to_str().unwrap()];
    args.extend(shards.iter().map(String::as_str));
    let o = gracht(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["runs.csv", "table.md"] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(merged.join("distance.png").exists());
    // The report rebuilds the table and the paired comparison from the rows.
    let rep = dir.path().join("report");
    let o = gracht(&[
        "suite",
        "report",
        "--out",
        rep.to_str().unwrap(),
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    let table = std::fs::read_to_string(whole.join("table.md")).unwrap();
    assert!(md.contains(&table), "{md}");
    assert!(
        md.contains("| OC | MPPI-CVM | IA-MPPI-w/comm. | 1 |"),
        "{md}"
    );
    assert!(rep.join("01-decoupled-seed1").join("time.png").exists());
    let o = gracht(&[
        "suite",
        "report",
        "--out",
        rep.to_str().unwrap(),
        "/nonexistent/suite",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not a suite folder"), "{}", stderr(&o));
    // One shard alone: the other is named as missing.
    let o = gracht(&[
        "suite",
        "merge",
        "--out",
        dir.path().join("m").to_str().unwrap(),
        &shards[0],
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("shards 1/2 not given"),
        "{}",
        stderr(&o)
    );
}

/// `run --force` never deletes what it did not write: not the current folder or one above it,
/// not a folder holding the run's inputs, not a folder that is not a gracht run folder; and a
/// folder another gracht process is writing is refused.
#[test]
fn run_out_never_destroys_a_folder_it_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let cfg_src = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
    // A first run, then run again from inside it.
    let first = dir.path().join("first");
    let run_in = |cwd: &Path, out: &str, extra: &[&str]| {
        let mut a = vec![
            "run",
            "--map",
            "open-crossing",
            "--vessels",
            "2",
            "--regions",
            "low",
            "--config",
            cfg_src,
            "--quiet",
            "--out",
            out,
        ];
        a.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_gracht"))
            .current_dir(cwd)
            .args(a)
            .output()
            .unwrap()
    };
    let o = run_in(dir.path(), "first", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let keep = dir.path().join("keep.txt");
    std::fs::write(&keep, "precious").unwrap();
    let listing = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let before_parent = listing(dir.path());
    let before_run = listing(&first);
    for out in ["..", ".", "./.", "../first/..", "/"] {
        let e = assert_error(&run_in(&first, out, &["--force"]));
        assert!(
            e.contains("current folder") || e.contains("root folder") || e.contains("home"),
            "{out}: {e}"
        );
        assert_eq!(listing(dir.path()), before_parent, "{out}");
        assert_eq!(listing(&first), before_run, "{out}");
    }
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "precious");
    // A folder that holds an input of the run (here its config).
    let inputs = dir.path().join("inputs");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::copy(cfg_src, inputs.join("tiny.toml")).unwrap();
    std::fs::write(inputs.join("summary.json"), "{}").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_gracht"))
        .args([
            "run",
            "--map",
            "open-crossing",
            "--vessels",
            "2",
            "--regions",
            "low",
            "--config",
            inputs.join("tiny.toml").to_str().unwrap(),
            "--quiet",
            "--force",
            "--out",
            inputs.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let e = assert_error(&o);
    assert!(e.contains("an input of this run"), "{e}");
    assert!(inputs.join("tiny.toml").is_file());
    // Not a gracht run folder: refused even with --force, and kept.
    let other = dir.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let e = assert_error(&run_in(dir.path(), "other", &["--force"]));
    assert!(e.contains("not a gracht run folder"), "{e}");
    assert_eq!(
        std::fs::read_to_string(other.join("notes.txt")).unwrap(),
        "mine"
    );
    // `DIR/.` names DIR: an earlier run there is replaced with --force.
    let o = run_in(dir.path(), "first/.", &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(first.join("summary.json").is_file());
    // Another process holds the folder's lock: refused, the folder untouched.
    let lock = std::fs::File::create(dir.path().join(".first.lock")).unwrap();
    lock.lock().unwrap();
    let e = assert_error(&run_in(dir.path(), "first", &["--force"]));
    assert!(e.contains("another gracht process"), "{e}");
    assert!(first.join("summary.json").is_file());
    drop(lock);
    // Nothing left behind: no staging folder, no lock file of gracht's.
    let o = run_in(dir.path(), "first", &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names = listing(dir.path());
    assert!(names.iter().all(|n| !n.contains(".partial")), "{names:?}");
}

/// `dataset check FILE`: a single trajectory file (the real recording's Parquet, or a CSV) is
/// read, summarised and checked; two rows of one vessel at one instant are a problem.
#[test]
fn dataset_check_takes_a_single_trajectory_file() {
    let real = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/amsterdam-real-dev/trajectories.parquet"
    );
    assert!(
        Path::new(real).exists(),
        "{real} is missing (see shared/data)"
    );
    let o = gracht(&["dataset", "check", real]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("15116 rows") && out.contains("55 vessel tracks") && out.contains("valid"),
        "{out}"
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("twice.csv");
    let header = "timestamp,vessel_id,x,y,vx,vy,map,experiment_id,heading,yaw_rate,goal_x,goal_y";
    std::fs::write(
        &csv,
        format!(
            "{header}\n0.0,1,0,0,1,0,m,0,0,0,5,0\n1.0,1,1,0,1,0,m,0,0,0,5,0\n1.0,1,1,0,1,0,m,0,0,0,5,0\n"
        ),
    )
    .unwrap();
    let e = assert_error(&gracht(&["dataset", "check", csv.to_str().unwrap()]));
    assert!(
        e.contains("two rows at t = 1") && e.contains("twice.csv"),
        "{e}"
    );
    let txt = dir.path().join("tracks.txt");
    std::fs::write(&txt, "x").unwrap();
    let e = assert_error(&gracht(&["dataset", "check", txt.to_str().unwrap()]));
    assert!(e.contains(".parquet or .csv"), "{e}");
}

/// A folder another gracht process is writing (its lock held, here by the test) is refused by
/// `suite`, `dataset generate` (the whole dataset, and a shard another process runs) and
/// `predictor train`, before anything is written; the lock's holder gone, they run.
#[test]
fn folders_that_another_process_writes_are_refused() {
    use gracht_world::files::{FileLock, LockKind};
    let dir = tempfile::tempdir().unwrap();
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/tiny.toml");
    let hold = |folder: &Path, name: &str, kind| {
        std::fs::create_dir_all(folder).unwrap();
        FileLock::try_acquire(&folder.join(name), kind)
            .unwrap()
            .unwrap()
    };
    let suite = dir.path().join("suite");
    let held = hold(&suite, ".lock", LockKind::Exclusive);
    let suite_args = [
        "suite",
        "decoupled",
        "--maps",
        "OC",
        "--experiments",
        "1",
        "--methods",
        "mppi-cvm",
        "--config",
        cfg,
        "--quiet",
        "--out",
        suite.to_str().unwrap(),
    ];
    let e = assert_error(&gracht(&suite_args));
    assert!(e.contains("another gracht process"), "{e}");
    assert!(!suite.join("config.toml").exists());
    drop(held);
    let o = gracht(&suite_args);
    assert!(o.status.success(), "{}", stderr(&o));

    let ds = dir.path().join("ds");
    let generate = |extra: &[&str]| generate_tiny(&ds, extra);
    // A whole generation holds the folder: a second one (another seed, say) is refused.
    let held = hold(&ds, ".lock", LockKind::Exclusive);
    let e = assert_error(&generate(&["--seed", "5"]));
    assert!(e.contains("another gracht process"), "{e}");
    assert!(!ds.join("config.json").exists());
    let e = assert_error(&generate(&["--shard", "0/2"]));
    assert!(e.contains("another gracht process"), "{e}");
    drop(held);
    // Shards run beside each other, but not the same shard twice nor the whole dataset.
    let shard = hold(&ds, ".shard-0-of-2.lock", LockKind::Exclusive);
    let others = hold(&ds, ".lock", LockKind::Shared);
    let e = assert_error(&generate(&["--shard", "0/2"]));
    assert!(e.contains(".shard-0-of-2.lock"), "{e}");
    let e = assert_error(&generate(&[]));
    assert!(e.contains("another gracht process"), "{e}");
    let o = generate(&["--shard", "1/2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    drop((shard, others));
    let o = generate(&["--shard", "0/2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gracht(&["dataset", "check", ds.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));

    let model = dir.path().join("model");
    let held = hold(&model, ".lock", LockKind::Exclusive);
    let train = || {
        gracht(&[
            "predictor",
            "train",
            "--data",
            ds.to_str().unwrap(),
            "--out",
            model.to_str().unwrap(),
            "--smoke",
            "--max-steps",
            "2",
            "--validation-split",
            "test",
            "--quiet",
        ])
    };
    let e = assert_error(&train());
    assert!(e.contains("another gracht process"), "{e}");
    assert!(!model.join("config.json").exists());
    drop(held);
    let o = train();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A generated dataset whose files disagree (here `config.json` rewritten with another seed, as
/// two generations into one folder used to leave it) is refused by every reader, naming the
/// problem, as `dataset check` refuses it.
#[test]
fn every_reader_refuses_a_dataset_that_check_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("ds");
    let o = generate_tiny(&ds, &["--maps", "open-crossing"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cfg_path = ds.join("config.json");
    let mut cfg: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cfg_path).unwrap()).unwrap();
    cfg["seed"] = serde_json::json!(cfg["seed"].as_u64().unwrap() + 1);
    std::fs::write(&cfg_path, serde_json::to_string_pretty(&cfg).unwrap()).unwrap();
    let d = ds.to_str().unwrap();
    let pics = dir.path().join("pics");
    let model = dir.path().join("model");
    let o = gracht(&["dataset", "check", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("config.json and metadata.json disagree"));
    for args in [
        vec!["dataset", "stats", d],
        vec!["dataset", "show", d, "--out", pics.to_str().unwrap()],
        vec![
            "predictor",
            "train",
            "--data",
            d,
            "--out",
            model.to_str().unwrap(),
            "--smoke",
            "--validation-split",
            "test",
            "--quiet",
        ],
        vec!["predictor", "eval", "--data", d, "--split", "all"],
    ] {
        let e = assert_error(&gracht(&args));
        assert!(
            e.contains("config.json and metadata.json disagree"),
            "{args:?}: {e}"
        );
    }
    assert!(!pics.exists() && !model.exists());
}

/// `view` and `animate` read only the map a run folder names: a link in the folder to another
/// file (`m.toml → /etc/passwd`), a relative path out of the folder, or an absolute path to
/// something that is not a map file are refused without reading them.
#[test]
fn view_reads_no_file_a_run_folder_links_to() {
    let dir = tempfile::tempdir().unwrap();
    let run = tiny_run(dir.path());
    let summary_path = run.join("summary.json");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_path).unwrap()).unwrap();
    std::os::unix::fs::symlink("/etc/passwd", run.join("m.toml")).unwrap();
    std::os::unix::fs::symlink("/etc/passwd", dir.path().join("passwd.toml")).unwrap();
    std::fs::write(dir.path().join("outside.toml"), "not = 'a map'\n").unwrap();
    let outside_link = dir.path().join("passwd.toml");
    for (source, says) in [
        ("m.toml", "leads out of the run folder"),
        ("../outside.toml", "leads out of the run folder"),
        (outside_link.to_str().unwrap(), "not a map file"),
    ] {
        let mut s = summary.clone();
        s["map_source"] = serde_json::json!(source);
        std::fs::write(&summary_path, serde_json::to_string_pretty(&s).unwrap()).unwrap();
        for cmd in ["view", "animate"] {
            let out = dir.path().join(format!("out-{cmd}"));
            let e = assert_error(&gracht(&[
                cmd,
                run.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]));
            assert!(
                e.contains(says) && !e.contains("root:"),
                "{cmd} {source}: {e}"
            );
            assert!(!out.exists());
        }
    }
}

/// `predictor train --smoke --config F` is refused (it used to drop --smoke silently and train
/// for minutes), and so is `--max-steps 0` (it used to save an untrained model with exit 0).
#[test]
fn training_options_that_contradict_each_other_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("train.toml");
    std::fs::write(&cfg, "max_steps = 5\n").unwrap();
    let (d, m) = (dir.path().join("ds"), dir.path().join("model"));
    let (d, m) = (d.to_str().unwrap(), m.to_str().unwrap());
    let base = ["predictor", "train", "--data", d, "--out", m];
    let mut smoke_and_config = base.to_vec();
    smoke_and_config.extend(["--smoke", "--config", cfg.to_str().unwrap()]);
    let e = assert_error(&gracht(&smoke_and_config));
    assert!(e.contains("--smoke") && e.contains("--config"), "{e}");
    let mut zero = base.to_vec();
    zero.extend(["--smoke", "--max-steps", "0"]);
    let e = assert_error(&gracht(&zero));
    assert!(e.contains("--max-steps"), "{e}");
    assert!(!Path::new(m).exists());
}
