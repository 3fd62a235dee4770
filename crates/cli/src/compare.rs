//! `trifocal-servo compare SCENARIO [--methods a,b,…] [--noise-px S] [--seed N] --out DIR`: runs
//! several control laws on one scenario, each from the same noise draws (one seed, one stream
//! per run), in parallel, and writes `comparison.json`, `comparison.md`, each method's
//! trajectory, summary and figures in `DIR/<method>/`, the combined figures and `report.html`.
//!
//! A method that cannot be set up gets an entry with its error; the others still run.

use crate::{inputs, methods, output, Failure};
use anyhow::Context;
use clap::Args;
use report::MethodOutcome;
use results::{NoiseLabel, RunResult};
use servo::Method;
use sim::{RunOptions, Scenario};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A scenario file, or a built-in: general-motion, pure-translation, large-rotation.
    scenario: PathBuf,
    /// The control laws to compare, comma-separated (default: every method).
    #[arg(long, value_name = "A,B,...", value_delimiter = ',', value_parser = methods::parse_method)]
    methods: Vec<Method>,
    /// Standard deviation of the Gaussian pixel noise (overrides the scenario's [noise] pixel_sigma).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    noise_px: Option<f64>,
    /// Seed of the noise generator (overrides the scenario's [noise] seed); every method gets
    /// the same draws.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Write DIR/comparison.json, DIR/comparison.md, DIR/report.html, the figures and
    /// DIR/<method>/{trajectory.csv,summary.json}.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

fn progress_bar(len: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} methods {msg}")
    {
        bar.set_style(style);
    }
    bar
}

pub fn compare(args: &CompareArgs) -> Result<(), Failure> {
    let (scenario, opts) =
        inputs::scenario_and_options(Some(&args.scenario), args.noise_px, args.seed)?;
    let methods = sim::compared_methods(&args.methods);

    let bar = progress_bar(methods.len());
    let runs = sim::compare_methods(&scenario, opts, &methods, &|| bar.inc(1));
    bar.finish_and_clear();

    let outcomes: Vec<MethodOutcome> = methods
        .iter()
        .zip(&runs)
        .map(|(m, run)| MethodOutcome::of_run(&scenario.name, m.name(), run))
        .collect();
    let results: Vec<Option<&RunResult>> = runs.iter().map(|r| r.as_ref().ok()).collect();
    write_comparison(&args.out, &scenario, opts, &outcomes, &results).map_err(Failure::Io)?;
    print_comparison(&args.out, &scenario, opts, &outcomes)
        .context("cannot write to stdout")
        .map_err(Failure::Io)
}

/// The noise of the runs, as the outputs write it.
fn noise_label(opts: RunOptions) -> NoiseLabel {
    NoiseLabel {
        sigma_px: opts.pixel_sigma().px(),
        seed: opts.seed(),
    }
}

fn write_comparison(
    dir: &Path,
    scenario: &Scenario,
    opts: RunOptions,
    outcomes: &[MethodOutcome],
    results: &[Option<&RunResult>],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for result in results.iter().flatten() {
        output::write_outputs(&dir.join(&result.summary.method), result)?;
    }
    let json = dir.join("comparison.json");
    let mut text = serde_json::to_string_pretty(outcomes)?;
    text.push('\n');
    std::fs::write(&json, text).with_context(|| format!("cannot write {}", json.display()))?;
    let md = dir.join("comparison.md");
    let table = report::comparison_table(outcomes).to_markdown();
    let text = format!(
        "# {}: comparison\n\n{}\n\nNoise: {}.\n\n{table}",
        scenario.name,
        scenario.description.trim(),
        noise_label(opts).sigma_and_seed()
    );
    std::fs::write(&md, text).with_context(|| format!("cannot write {}", md.display()))?;
    report::write_comparison_report(dir, &scenario.setup(), outcomes, results, noise_label(opts))?;
    Ok(())
}

fn print_comparison(
    dir: &Path,
    scenario: &Scenario,
    opts: RunOptions,
    outcomes: &[MethodOutcome],
) -> std::io::Result<()> {
    let mut w = std::io::stdout().lock();
    writeln!(
        w,
        "scenario: {} (noise: {})",
        scenario.name,
        noise_label(opts)
    )?;
    writeln!(w)?;
    write!(w, "{}", report::comparison_table(outcomes).to_markdown())?;
    writeln!(w)?;
    writeln!(
        w,
        "wrote: {}, {}, {} and {}/<method>/ (trajectory, summary, figures)",
        dir.join("comparison.json").display(),
        dir.join("comparison.md").display(),
        dir.join(report::REPORT_FILE).display(),
        dir.display()
    )
}
