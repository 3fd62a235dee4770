//! `trifocal-servo`: simulate 6-DOF eye-in-hand visual servoing with the trifocal-tensor law of
//! Zhang, Chaumette and Chen (IJRR 2019) on a scenario file or a built-in case of Table 1, and
//! write the trajectory (CSV) and a summary (JSON).
//!
//! Errors are printed as one line `error: …` on stderr; the exit code is 2 for bad input (the
//! scenario or the flags), 1 for an I/O error, 0 for a completed run, converged or not.

mod compare;
mod images;
mod inputs;
mod methods;
mod output;
mod replay;
mod study;
mod track;
mod track_tags;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use servo::Method;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(
    name = "trifocal-servo",
    version,
    about = "6-DOF visual servoing with the trifocal tensor (simulation)"
)]
#[command(after_help = "Without a command, runs `simulate` on the built-in general-motion case.")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate one servoing run and print its summary.
    Simulate(SimulateArgs),
    /// Run several methods on one scenario and write their comparison, figures and report.
    Compare(compare::CompareArgs),
    /// Drive a real robot: JSON lines in (init, frames of tracked points), twists out.
    Serve(trifocal_servo::ServeArgs),
    /// Run a robustness or convergence-domain study (§6.2), or merge the shards of one.
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Track blobs or corners through your own image sequence: pixels and statuses as CSV.
    Track(track::TrackArgs),
    /// A dry run of the controller on recorded footage: what it would command at every frame.
    Replay(replay::ReplayArgs),
}

#[derive(Debug, Args)]
struct SimulateArgs {
    /// A scenario file, or a built-in: general-motion (default), pure-translation, large-rotation.
    scenario: Option<PathBuf>,
    /// The control law.
    #[arg(long, value_parser = methods::parse_method, default_value = "trifocal")]
    method: Method,
    /// Standard deviation of the Gaussian pixel noise (overrides the scenario's [noise] pixel_sigma).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    noise_px: Option<f64>,
    /// Seed of the noise generator (overrides the scenario's [noise] seed).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Write DIR/trajectory.csv, DIR/summary.json, the figures (SVG, PNG) and DIR/report.html.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Close the loop through rendered images and a tracker instead of exact projections.
    #[arg(long, value_enum, value_name = "TRACKER")]
    images: Option<images::ImageTracker>,
    /// With --images: write every K-th frame (raw and annotated PNG) and run.gif into --out.
    #[arg(long, value_name = "K", requires = "images")]
    save_frames: Option<usize>,
}

impl Default for SimulateArgs {
    fn default() -> Self {
        SimulateArgs {
            scenario: None,
            method: Method::Trifocal,
            noise_px: None,
            seed: None,
            out: None,
            images: None,
            save_frames: None,
        }
    }
}

/// An error at the binary's edge, with the exit code it maps to.
pub enum Failure {
    /// Bad input: the scenario or the flags (exit code 2).
    Input(anyhow::Error),
    /// Reading or writing files or the terminal (exit code 1).
    Io(anyhow::Error),
}

impl Failure {
    fn exit_code(&self) -> u8 {
        match self {
            Failure::Input(_) => 2,
            Failure::Io(_) => 1,
        }
    }

    fn message(&self) -> String {
        let (Failure::Input(e) | Failure::Io(e)) = self;
        geometry::short_numbers(&trifocal_servo::one_line(e))
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    let result = match cli.command {
        Some(Command::Simulate(args)) => simulate(&args),
        Some(Command::Compare(args)) => compare::compare(&args),
        Some(Command::Serve(args)) => trifocal_servo::run_serve(&args).map_err(|e| match e {
            trifocal_servo::ServeFailure::Input(e) => Failure::Input(e),
            trifocal_servo::ServeFailure::Io(e) => Failure::Io(e),
        }),
        Some(Command::Study(command)) => study::run(&command),
        Some(Command::Track(args)) if args.tracker == track::TrackerKind::Apriltag => {
            track_tags::track_tags(&args)
        }
        Some(Command::Track(args)) => track::track(&args),
        Some(Command::Replay(args)) => replay::replay(&args),
        None => simulate(&SimulateArgs::default()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            let _ = writeln!(std::io::stderr(), "error: {}", failure.message());
            ExitCode::from(failure.exit_code())
        }
    }
}

/// Help and version go to stdout with exit code 0; a usage error is one line on stderr, code 2.
fn clap_exit(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = write!(std::io::stdout(), "{}", e.render());
            ExitCode::SUCCESS
        }
        _ => {
            // clap's message is its first paragraph (the error and its possible values or tip).
            let rendered = e.render().to_string();
            let first: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|l| !l.is_empty())
                .collect();
            let line = first.join(" ");
            let line = line.strip_prefix("error: ").unwrap_or(&line);
            let _ = writeln!(std::io::stderr(), "error: {line} (see --help)");
            ExitCode::from(2)
        }
    }
}

fn simulate(args: &SimulateArgs) -> Result<(), Failure> {
    let (scenario, opts) =
        inputs::scenario_and_options(args.scenario.as_deref(), args.noise_px, args.seed)?;

    // A corner run replaces the scene's points by the tracked corners: its report shows those.
    let (result, run_scenario) = images::run(
        &scenario,
        opts,
        args.method,
        args.images,
        args.save_frames,
        args.out.as_deref(),
    )?;

    if let Some(dir) = &args.out {
        output::write_outputs(dir, &result).map_err(Failure::Io)?;
        let shown = run_scenario.as_ref().unwrap_or(&scenario);
        report::write_run_report(dir, &shown.setup(), &result)
            .map_err(|e| Failure::Io(e.into()))?;
    }
    let stdout = &mut std::io::stdout().lock();
    output::print_summary(stdout, &result.summary, args.out.as_deref())
        .and_then(|()| images::print_tracker(stdout, &result.summary))
        .context("cannot write to stdout")
        .map_err(Failure::Io)
}
