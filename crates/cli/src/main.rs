//! `gracht`: the command-line front of the gracht libraries (interaction-aware MPPI for vessels in
//! urban canals). Each subcommand lives in its own module and returns `anyhow::Result`; `main`
//! prints an error once, with its cause chain, and exits with code 2.

mod bench;
mod config;
mod dataset;
mod maps;
mod output;
mod predictor;
mod progress;
mod replay;
mod ros2;
mod run;
mod suite;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;

/// Interaction-aware motion planning for autonomous surface vessels in urban canals.
#[derive(Debug, Parser)]
#[command(name = "gracht", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List and draw the canal maps.
    #[command(subcommand)]
    Maps(maps::MapsCommand),
    /// Run one episode (centralized IA-MPPI, or decentralized with --method); writes the log, a
    /// picture, a replay and a summary.
    Run(run::RunArgs),
    /// Animate a recorded run (a `gracht run` folder) as a GIF.
    Animate(replay::AnimateArgs),
    /// Write a self-contained HTML replay viewer of a recorded run.
    View(replay::ViewArgs),
    /// Generate, inspect, validate and merge the vessel trajectory dataset.
    #[command(subcommand)]
    Dataset(dataset::DatasetCommand),
    /// Run an experiment suite: the paper's (high, low, decoupled), mixed traffic (mixed),
    /// recorded real traffic (real) or dense traffic (dense); every method on the same
    /// experiments; writes runs.csv, table.md, box plots.
    Suite(suite::SuiteArgs),
    /// Train and evaluate the learned predictor (LBM).
    #[command(subcommand)]
    Predictor(predictor::PredictorCommand),
    /// Measure the planner's (or the predictor's) speed.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// The planner and the simulator as ROS 2 nodes (pure Rust DDS; no ROS installation needed).
    #[command(subcommand)]
    Ros2(ros2::Ros2Command),
    /// Export a run for other tools: MCAP for Foxglove and rosbag2.
    #[command(subcommand)]
    Export(ros2::ExportCommand),
}

/// Exit code for every failure, including command-line usage errors.
const EXIT_ERROR: u8 = 2;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are not failures.
            let code = if e.use_stderr() { EXIT_ERROR } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that closed the pipe early wants no more output, not an error.
        Err(e)
            if e.downcast_ref::<output::StdoutError>()
                .is_some_and(|s| s.is_closed_pipe()) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {}", error_chain(&e));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Maps(cmd) => maps::run(cmd),
        Command::Run(args) => run::run(args),
        Command::Suite(args) => suite::run(args),
        Command::Bench(cmd) => bench::run(cmd),
        Command::Predictor(cmd) => predictor::run(cmd),
        Command::Dataset(cmd) => dataset::run(cmd),
        Command::Animate(a) => replay::animate(a),
        Command::View(a) => replay::view(a),
        Command::Ros2(cmd) => ros2::run(cmd),
        Command::Export(cmd) => ros2::export(cmd),
    }
}

/// The error and its causes, `: `-separated (like anyhow's `{:#}`), leaving out a cause whose text
/// the message already contains: library errors that print their source themselves would
/// otherwise repeat it.
fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        let text = text.trim_end();
        if msg.contains(text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(text);
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_chain_skips_repeated_causes() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io).context("maps/x.toml: no such file");
        assert_eq!(error_chain(&e), "maps/x.toml: no such file");
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_chain(&e), "outer: inner");
    }
}
