//! `gracht suite high|low|decoupled|mixed`: the paper's experiment suites (and mixed traffic) — the same random experiments
//! for every method, in parallel, resumable — with `runs.csv`, `table.md` and box plots.

use crate::config::PlannerArgs;
use crate::dataset::override_from_file;
use crate::progress::{self, OutcomeCounts};
use anyhow::{Context, Result};
use clap::Args;
use gracht_experiments::suite::{self, RunRow, SuiteConfig};
use gracht_experiments::{Shard, method_label};
use gracht_viz::{BoxGroup, write_box_plot};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct SuiteArgs {
    /// high (HG, PG, BG × 20, Table I), low (five maps × 40, Table II), decoupled (100 low
    /// experiments over the five maps, Table IV) or mixed (five maps × 12: two autonomous vessels
    /// among two replayed, skipper or stubborn ones, the kinds in turn); `real`: the scenario
    /// files given after it (recorded traffic around autonomous vessels, e.g.
    /// scenarios/real/*.toml), every method on each, with each encounter's closest approach and
    /// time to collision; `dense`: the same for scenario files of many autonomous vessels in one
    /// junction, bridge or narrow canal (scenarios/dense/*.toml), every planning method by
    /// default, encounters between autonomous vessels included; or `merge`: join the shard
    /// folders given after it into --out; or `report`: tables, paired comparisons and box plots
    /// of the finished suite folders given after it, into --out.
    pub suite: String,
    /// With `merge`: the shard folders (from `--shard i/n`); with `report`: suite folders; with
    /// `real` and `dense`: scenario files.
    pub shards: Vec<PathBuf>,
    /// Run only the episodes (experiment × method, in plan order) whose number k has
    /// k mod n = i, or `slurm`: the shard of this Slurm array task (SLURM_ARRAY_TASK_ID of
    /// SLURM_ARRAY_TASK_COUNT). Join the shards with `gracht suite merge`.
    #[arg(long, default_value = "0/1", value_parser = Shard::parse_arg)]
    pub shard: Shard,
    /// Methods, comma-separated: ia-mppi-comm, ia-mppi-cvm, ia-mppi-lbm (recommended),
    /// ia-mppi-joint-comm, ia-mppi-joint-cvm, ia-mppi-joint-lbm (the paper's joint IA-MPPI, which
    /// the committed tables that say ia-mppi-* were sailed with), ca-mppi-* (cooperation-aware,
    /// no defence), mppi-cvm, mppi-lbm, centralized (default: the suite's).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Experiments per map (default: the suite's).
    #[arg(long)]
    pub experiments: Option<usize>,
    /// Maps, comma-separated (default: the suite's). An experiment is the same whichever maps are
    /// selected.
    #[arg(long, value_delimiter = ',')]
    pub maps: Option<Vec<String>>,
    /// Seed of the experiments.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// TOML overriding the suite's configuration: `vessel`, `n_vessels` and the `[sim]`,
    /// `[planner]`, `[cost]` keys of configs/default.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Episodes run in parallel (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder (created if missing; an interrupted suite resumes in it).
    #[arg(long)]
    pub out: PathBuf,
    /// Model folder of the learned predictor for the `-lbm` methods (default: the shipped model,
    /// models/lbm); recorded in the suite's config.toml.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Run no episodes: recount the rule violations of the finished rows from their trajectory
    /// logs (after a change to the rule definitions) and rewrite runs.csv, table.md and the plots.
    #[arg(long)]
    pub rescore: bool,
    /// Before running, take the finished episodes of a kept `runs.csv` (and the `timings.csv`
    /// next to it) into --out, so that a suite whose folder is gone resumes from the tables that
    /// were kept (e.g. `docs/suite-high-s1/runs.csv`) instead of sailing them again. The file must
    /// come from a suite of the same configuration; its experiment seeds are checked.
    #[arg(long, value_name = "RUNS_CSV")]
    pub import: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The suite's configuration with the user's choices.
pub fn resolve_config(a: &SuiteArgs) -> Result<SuiteConfig> {
    let mut cfg = SuiteConfig::preset(&a.suite)?;
    cfg.seed = a.seed;
    if let Some(p) = &a.config {
        cfg = override_from_file(&cfg, p, &["vessel", "n_vessels", "sim", "planner", "cost"])?;
    }
    if let Some(m) = &a.methods {
        cfg.methods = m.iter().map(|s| s.trim().to_string()).collect();
    }
    if let Some(n) = a.experiments {
        cfg.experiments = n;
    }
    if let Some(maps) = &a.maps {
        cfg.maps.clear();
        for m in maps.iter().map(|m| m.trim()) {
            if let Some(shipped) = gracht_world::shipped::find_shipped(m) {
                cfg.maps.push(shipped.name.to_string());
                continue;
            }
            // A map file of the user's: by its name, read from its absolute path.
            let map =
                gracht_world::resolve_map(m, None).with_context(|| format!("--maps: `{m}`"))?;
            if gracht_world::shipped::find_shipped(&map.name).is_some() {
                anyhow::bail!(
                    "--maps: `{m}` is named `{}`, as a shipped map: give it a name of its own (`name = …` in the file, or rename the file)",
                    map.name
                );
            }
            let path = std::fs::canonicalize(m).with_context(|| format!("--maps: `{m}`"))?;
            cfg.map_files
                .insert(map.name.clone(), path.display().to_string());
            cfg.maps.push(map.name);
        }
    }
    a.planner.apply(&mut cfg.planner);
    let methods: Vec<&str> = cfg.methods.iter().map(String::as_str).collect();
    cfg.predictors = crate::config::predictor_options(a.model.as_deref(), &methods)?;
    cfg.validate()?;
    Ok(cfg)
}

/// `--rescore`: the rule violations of the finished rows recounted from their logs.
fn rescore(a: &SuiteArgs, cfg: SuiteConfig) -> Result<()> {
    let old = suite::read_config(&a.out).with_context(|| {
        format!(
            "--rescore needs a suite folder; {} is not one",
            a.out.display()
        )
    })?;
    let cfg = SuiteConfig {
        methods: cfg.methods,
        maps: cfg.maps,
        map_files: cfg.map_files,
        experiments: cfg.experiments,
        ..old
    };
    let rows = suite::rescore(&a.out, &cfg)?;
    write_plots(&a.out, &cfg, &rows)?;
    print_table(&a.out)?;
    crate::say!("rescored {} rows in {}", rows.len(), a.out.display())?;
    Ok(())
}

/// `--import RUNS_CSV`: the finished episodes of a kept `runs.csv` taken into the folder.
fn import(a: &SuiteArgs, cfg: &SuiteConfig, csv: &Path) -> Result<()> {
    if !a.shard.is_all() {
        anyhow::bail!(
            "--import takes rows into a whole suite's folder, not a shard's: import, run, then shard what is left"
        );
    }
    let r = suite::import_csv(&a.out, cfg, csv)?;
    crate::say!(
        "imported {} finished episodes from {} into {} ({} already there, {} outside this selection; imported rows have no trajectory logs, so --rescore recounts only the episodes sailed here)",
        r.imported,
        csv.display(),
        a.out.display(),
        r.kept,
        r.outside
    )?;
    if r.other_weights > 0 {
        crate::say!(
            "left out {} rows of the -lbm methods: the config.toml next to {} does not record this suite's weights of the learned predictor ({}); they are sailed again",
            r.other_weights,
            csv.display(),
            cfg.predictors.lbm_weights.as_deref().unwrap_or("none")
        )?;
    }
    Ok(())
}

pub fn run(a: SuiteArgs) -> Result<()> {
    if a.suite == "merge" {
        return merge(&a);
    }
    if a.suite == "report" {
        return report(&a);
    }
    if a.suite == "real" || a.suite == "dense" {
        return real(&a);
    }
    if !a.shards.is_empty() {
        anyhow::bail!(
            "unexpected argument `{}`: only `gracht suite merge|report --out DIR FOLDER…` take folders",
            a.shards[0].display()
        );
    }
    let cfg = resolve_config(&a)?;
    if a.rescore {
        return rescore(&a, cfg);
    }
    if let Some(csv) = &a.import {
        import(&a, &cfg, csv)?;
    }
    let all = cfg.plan().len() * cfg.methods.len();
    let total = (0..all as u64).filter(|k| a.shard.contains(*k)).count();
    let done_before = if a.out.join("config.toml").exists() {
        suite::load_rows(&a.out, &cfg).map(|r| r.len()).unwrap_or(0)
    } else {
        0
    };
    let bar = progress::bar(total as u64, "episodes", a.quiet);
    bar.set_position(done_before as u64);
    bar.reset_eta();
    let counts = OutcomeCounts::default();
    let pool = progress::worker_pool(a.threads)?;
    let t0 = Instant::now();
    let progress = |row: &RunRow| {
        bar.set_message(counts.add(row.outcome));
        bar.println(format!(
            "{} {}: {} after {:.1} s, {} rule violations{} ({:.0} s wall)",
            row.experiment,
            row.method,
            row.outcome,
            row.sim_time_s,
            row.rule_violations(),
            row.goal_de_m
                .map(|g| format!(", goal DE {g:.2} m"))
                .unwrap_or_default(),
            row.wall_s
        ));
        bar.inc(1);
    };
    let report = pool.install(|| suite::run_suite_shard(&a.out, &cfg, a.shard, &progress))?;
    bar.finish_and_clear();
    let counts = format!(
        "{} episodes, {} already done, ran {} in {:.1} s",
        report.planned,
        report.skipped,
        report.ran,
        t0.elapsed().as_secs_f64()
    );
    if !a.shard.is_all() {
        crate::say!(
            "suite {} shard {} in {}: {counts}; wrote runs.csv, shard.json, config.toml; join the shards with `gracht suite merge --out DIR SHARD…`",
            cfg.suite,
            a.shard,
            a.out.display(),
        )?;
        return Ok(());
    }
    write_plots(&a.out, &cfg, &report.rows)?;
    print_table(&a.out)?;
    crate::say!(
        "suite {} in {}: {counts}; wrote runs.csv, table.md, distance.png, time.png, config.toml",
        cfg.suite,
        a.out.display(),
    )?;
    Ok(())
}

/// The methods of `gracht suite real` by default: the recommended ones, the paper's joint
/// IA-MPPI and decoupled MPPI.
pub const REAL_METHODS: [&str; 4] = [
    "ia-mppi-cvm",
    "ia-mppi-lbm",
    "ia-mppi-joint-cvm",
    "mppi-lbm",
];

/// The methods of `gracht suite dense` by default: every planning method there is — centralized
/// IA-MPPI, the recommended (cooperation-aware with the defence) and the paper's joint IA-MPPI
/// with each estimator, decoupled MPPI with each forecast.
pub const DENSE_METHODS: [&str; 8] = [
    "centralized",
    "ia-mppi-lbm",
    "ia-mppi-cvm",
    "ia-mppi-comm",
    "ia-mppi-joint-lbm",
    "ia-mppi-joint-cvm",
    "mppi-lbm",
    "mppi-cvm",
];

/// `gracht suite real|dense SCENARIO.toml… --out DIR`: recorded traffic replayed around
/// autonomous vessels (`real`), or many autonomous vessels in one junction, bridge or narrow
/// canal (`dense`), every method on every scenario file (`gracht_experiments::suite::real`).
fn real(a: &SuiteArgs) -> Result<()> {
    use gracht_experiments::suite::real::{self, RealRow, RealSuiteConfig};
    let dense = a.suite == real::DENSE;
    let suite = a.suite.as_str();
    if a.shards.is_empty() {
        let shipped = if dense { "dense" } else { "real" };
        anyhow::bail!(
            "gracht suite {suite} SCENARIO.toml… --out DIR: give the scenario files (the repository's are scenarios/{shipped}/*.toml)"
        );
    }
    for (what, given) in [
        ("--experiments", a.experiments.is_some()),
        ("--maps", a.maps.is_some()),
        ("--import", a.import.is_some()),
        ("--rescore", a.rescore),
        ("--shard", !a.shard.is_all()),
    ] {
        if given {
            anyhow::bail!(
                "{what} is not for `gracht suite {suite}`: its scenario files decide the episodes"
            );
        }
    }
    let run_cfg = crate::config::RunConfig::load(a.config.as_deref())?;
    let mut planner = run_cfg.planner.clone();
    a.planner.apply(&mut planner);
    planner.n_threads = 1;
    planner
        .validate()
        .map_err(anyhow::Error::msg)
        .context("command line")?;
    let methods: Vec<String> = match &a.methods {
        Some(m) => m.iter().map(|s| s.trim().to_string()).collect(),
        None if dense => DENSE_METHODS.iter().map(|s| s.to_string()).collect(),
        None => REAL_METHODS.iter().map(|s| s.to_string()).collect(),
    };
    let names: Vec<&str> = methods.iter().map(String::as_str).collect();
    let predictors = crate::config::predictor_options(a.model.as_deref(), &names)?;
    let mut scenarios = Vec::new();
    for p in &a.shards {
        scenarios.push(real::load_scenario(p, &run_cfg.vessel)?);
    }
    let mut seen = std::collections::BTreeSet::new();
    for s in &scenarios {
        if !seen.insert(s.name.clone()) {
            anyhow::bail!(
                "{}: another scenario file is also named `{}`; the rows are named by the file's stem",
                s.path.display(),
                s.name
            );
        }
    }
    let cfg = RealSuiteConfig {
        suite: suite.into(),
        scenarios: a.shards.clone(),
        methods,
        sim: run_cfg.sim.clone(),
        planner,
        cost: run_cfg.cost.clone(),
        predictors,
    };
    let total = real::episode_count(&cfg, &scenarios)?;
    let bar = progress::bar(total as u64, "episodes", a.quiet);
    let counts = OutcomeCounts::default();
    let progress = |row: &RealRow| {
        bar.set_message(counts.add(row.outcome));
        let (gap, ttc) = row.closest();
        bar.println(format!(
            "{} {}: {} after {:.1} s, {} / {} arrived, closest gap {}, min. TTC {} ({:.0} s wall)",
            row.scenario,
            row.method,
            row.outcome,
            row.sim_time_s,
            row.arrived,
            row.autonomous,
            gap.map(|g| format!("{g:.2} m")).unwrap_or("—".into()),
            ttc.map(|t| format!("{t:.1} s")).unwrap_or("—".into()),
            row.wall_s
        ));
        bar.inc(1);
    };
    let pool = progress::worker_pool(a.threads)?;
    let t0 = Instant::now();
    let rows = pool.install(|| real::run_real_suite(&a.out, &cfg, &scenarios, &progress))?;
    bar.finish_and_clear();
    print_table(&a.out)?;
    crate::say!(
        "suite {suite} in {}: {} episodes in {:.1} s; wrote runs.csv, encounters.csv, table.md, trajectories/, config.toml",
        a.out.display(),
        rows.len(),
        t0.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// `gracht suite merge --out DIR SHARD…`.
fn merge(a: &SuiteArgs) -> Result<()> {
    if a.shards.is_empty() {
        anyhow::bail!("gracht suite merge --out DIR SHARD…: give the shard folders to join");
    }
    let (cfg, rows) = suite::merge(&a.out, &a.shards)?;
    write_plots(&a.out, &cfg, &rows)?;
    print_table(&a.out)?;
    crate::say!(
        "merged {} shard(s) of suite {}: {} episodes in {}; wrote runs.csv, table.md, distance.png, time.png, config.toml",
        a.shards.len(),
        cfg.suite,
        rows.len(),
        a.out.display()
    )?;
    Ok(())
}

/// `gracht suite report --out DIR SUITE…`: `report.md` (per suite folder: its table, the paired
/// comparison of its methods, episodes and CPU time) and the box plots of each folder, rebuilt from
/// the rows — nobody copies numbers by hand.
/// `text` as inline Markdown code that no character of it can break out of: a newline is
/// shown as `\n`, and the fence is longer than any run of backticks in it.
fn markdown_code(text: &str) -> String {
    let text = text.replace('\r', "\\r").replace('\n', "\\n");
    let longest = text.split(|c| c != '`').map(str::len).max().unwrap_or(0);
    let fence = "`".repeat(longest + 1);
    let pad = if text.starts_with('`') || text.ends_with('`') {
        " "
    } else {
        ""
    };
    format!("{fence}{pad}{text}{pad}{fence}")
}

fn report(a: &SuiteArgs) -> Result<()> {
    if a.shards.is_empty() {
        anyhow::bail!("gracht suite report --out DIR SUITE…: give the suite folders to report on");
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut md = String::from(
        "# Suite report\n\nRebuilt by `gracht suite report` from the suite folders' rows.\n",
    );
    for (i, dir) in a.shards.iter().enumerate() {
        let cfg = suite::read_config(dir)
            .with_context(|| format!("{} is not a suite folder", dir.display()))?;
        let rows = suite::load_rows(dir, &cfg)?;
        let planned = cfg.plan().len() * cfg.methods.len();
        let cpu_s: f64 = rows.iter().map(|r| r.wall_s).sum();
        let sub = format!("{:02}-{}-seed{}", i + 1, cfg.suite, cfg.seed);
        let plots = a.out.join(&sub);
        std::fs::create_dir_all(&plots)
            .with_context(|| format!("cannot create {}", plots.display()))?;
        write_plots(&plots, &cfg, &rows)?;
        md += &format!(
            "\n## {} — {}\n\n{} of {} episodes finished; {:.2} CPU-hours of episodes ({:.0} s each on average, one core per episode). Box plots: `{sub}/distance.png`, `{sub}/time.png`.\n\n{}\n### Paired outcomes (the same experiments)\n\n{}",
            cfg.suite,
            markdown_code(&dir.display().to_string()),
            rows.len(),
            planned,
            cpu_s / 3600.0,
            cpu_s / rows.len().max(1) as f64,
            suite::table_markdown(&cfg, &rows),
            suite::paired_markdown(&cfg, &rows)
        );
    }
    gracht_world::files::write_atomic(&a.out.join("report.md"), md.as_bytes())?;
    crate::say_raw!("{md}")?;
    crate::say!("wrote {}", a.out.join("report.md").display())?;
    Ok(())
}

/// Box plots of distance and time per vessel, per map and method, over the experiments that
/// succeeded with every method (as the table's aggregates).
fn write_plots(dir: &Path, cfg: &SuiteConfig, rows: &[RunRow]) -> Result<()> {
    let labels: Vec<String> = cfg.methods.iter().map(|m| method_label(m)).collect();
    for (file, title, unit, pick) in [
        (
            "distance.png",
            "Travelled distance per vessel",
            "distance (m)",
            (|r: &RunRow| r.distance_m.clone()) as fn(&RunRow) -> Vec<f64>,
        ),
        (
            "time.png",
            "Travel time per vessel",
            "time (s)",
            |r: &RunRow| r.time_s.clone(),
        ),
    ] {
        let groups: Vec<BoxGroup> = cfg
            .maps
            .iter()
            .map(|map| {
                let common = suite::common_successes(cfg, rows, map);
                BoxGroup {
                    label: format!("{} ({})", suite::map_code(map), common.len()),
                    values: cfg
                        .methods
                        .iter()
                        .map(|m| {
                            rows.iter()
                                .filter(|r| &r.method == m && common.contains(&r.experiment))
                                .flat_map(pick)
                                .collect()
                        })
                        .collect(),
                }
            })
            .collect();
        let title = format!("{title}, suite {} (common successes)", cfg.suite);
        write_box_plot(&dir.join(file), &title, unit, &labels, &groups)?;
    }
    Ok(())
}

/// Prints a suite folder's `table.md` (what a finished suite command shows first).
fn print_table(dir: &Path) -> Result<()> {
    crate::say_raw!(
        "{}",
        std::fs::read_to_string(dir.join("table.md")).unwrap_or_default()
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_name_cannot_break_out_of_its_code_span() {
        assert_eq!(markdown_code("runs/high"), "`runs/high`");
        assert_eq!(markdown_code("a`b"), "``a`b``");
        let odd = markdown_code("x`\n## injected");
        assert!(
            !odd.contains('\n') && odd.starts_with("``") && odd.contains("\\n## injected"),
            "{odd}"
        );
    }
}
