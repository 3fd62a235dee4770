//! `trifocal-servo study KIND … --out DIR` and `trifocal-servo study merge DIR… --out DIR`: the
//! robustness studies of §6.2 and the convergence-domain study (the engine is `sim::study`).
//!
//! Every run writes `DIR/episodes.json` (the raw episodes of its shard, what `merge` reads),
//! and from the episodes `DIR/study.json`, `DIR/study.md`, one SVG per figure and
//! `DIR/report.html`. A progress bar is drawn on stderr when it is a terminal.

mod files;
mod shard_files;

use crate::Failure;
use anyhow::anyhow;
use clap::{Args, Subcommand};
use sim::{
    run_study, shard_len, summarize, total_episodes, ArrayTask, EpisodeFile, Shard, StudyKind,
    StudyRequest,
};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Table 2 (§6.2.1): final errors under pixel noise, every method, same iterations.
    Noise(StudyFlags),
    /// §6.2.2: starts at 178° about z (with and without translation).
    Equilibrium(StudyFlags),
    /// §6.2.3: 5° per axis on dRi and 5 % per axis on dti fed to Algorithm 1.
    CoarsePose(StudyFlags),
    /// §6.2.4: principal point at the image centre and +10 % focal lengths in the controller.
    CoarseCalibration(StudyFlags),
    /// The convergence domain: success rate over sampled initial poses, per angle and distance.
    Basin(StudyFlags),
    /// Combine the outputs of `--shard K/N` runs into the files one run writes.
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
pub struct StudyFlags {
    /// Base scenario (file or built-in); noise and coarse studies: the shipped study-motion case, others: general-motion.
    #[arg(long, value_name = "SCENARIO")]
    scenario: Option<PathBuf>,
    /// Methods to compare, comma-separated (default: every registered method; equilibrium:
    /// trifocal,all-tensor; coarse-pose: trifocal; coarse-calibration: trifocal,2.5d).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    methods: Option<Vec<String>>,
    /// Seed of every random draw.
    #[arg(long, default_value_t = StudyRequest::default().seed, value_name = "N")]
    seed: u64,
    /// noise: number of runs.
    #[arg(long, value_name = "N")]
    runs: Option<usize>,
    /// basin: number of sampled initial poses.
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Standard deviation of the pixel noise (noise: 1; others: 0).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    noise_px: Option<f64>,
    /// Noise on the current images only (exact initial and desired images).
    #[arg(long)]
    noise_current_only: bool,
    /// Accuracy option: average K noisy frames of the static initial and desired views.
    #[arg(long, default_value_t = StudyRequest::default().average_frames, value_name = "K")]
    average_frames: usize,
    /// Accuracy option: first-order low-pass of time constant TAU seconds on the twist.
    #[arg(
        long,
        default_value_t = StudyRequest::default().twist_filter_s,
        value_name = "TAU",
        allow_negative_numbers = true
    )]
    twist_filter: f64,
    /// Iterations of each run (noise: exactly; others: at most).
    #[arg(long, value_name = "N")]
    iterations: Option<usize>,
    /// basin: largest initial translation (m).
    #[arg(
        long,
        default_value_t = StudyRequest::default().radius_m,
        value_name = "M",
        allow_negative_numbers = true
    )]
    radius: f64,
    /// basin: largest initial rotation angle (deg, at most 180).
    #[arg(
        long,
        default_value_t = StudyRequest::default().max_angle_deg,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    max_angle: f64,
    /// basin: success once within this distance of the desired pose (m).
    #[arg(
        long,
        default_value_t = StudyRequest::default().goal_m,
        value_name = "M",
        allow_negative_numbers = true
    )]
    goal_m: f64,
    /// basin: success once within this angle of the desired pose (deg).
    #[arg(
        long,
        default_value_t = StudyRequest::default().goal_deg,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    goal_deg: f64,
    /// basin: a camera farther than this from the desired pose has diverged (m).
    #[arg(
        long,
        default_value_t = StudyRequest::default().divergence_m,
        value_name = "M",
        allow_negative_numbers = true
    )]
    divergence_m: f64,
    /// Run only the K-th of N slices of the episodes (merge the shards with `study merge`);
    /// `slurm`: K/N of this Slurm array task (SLURM_ARRAY_TASK_ID, _MIN, _STEP, _COUNT).
    #[arg(long, value_parser = parse_shard, value_name = "K/N|slurm")]
    shard: Option<ShardArg>,
    /// Worker threads (default: all cores); the numbers do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The output directories of the shards.
    #[arg(required = true, value_name = "DIR")]
    shards: Vec<PathBuf>,
    /// Output directory of the merged study.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// `--shard`: a fixed slice, or the one of the Slurm array task this process runs in.
#[derive(Debug, Clone, Copy)]
enum ShardArg {
    Fixed(Shard),
    SlurmArray,
}

fn parse_shard(s: &str) -> Result<ShardArg, String> {
    if s.trim().eq_ignore_ascii_case("slurm") {
        return Ok(ShardArg::SlurmArray);
    }
    if !s.contains('/') {
        return Err(format!("expected K/N (e.g. 3/10) or slurm, got {s:?}"));
    }
    Shard::parse(s)
        .map(ShardArg::Fixed)
        .map_err(|e| e.to_string())
}

/// The shard to run, and the array task it comes from (read from the environment).
fn resolve_shard(arg: Option<ShardArg>) -> anyhow::Result<(Shard, Option<ArrayTask>)> {
    match arg {
        None => Ok((Shard::WHOLE, None)),
        Some(ShardArg::Fixed(shard)) => Ok((shard, None)),
        Some(ShardArg::SlurmArray) => {
            let task = ArrayTask::from_slurm_env(|name| std::env::var(name).ok())
                .map_err(|e| anyhow!("--shard slurm: {e}"))?;
            Ok((task.shard(), Some(task)))
        }
    }
}

pub fn run(command: &StudyCommand) -> Result<(), Failure> {
    let (kind, flags) = match command {
        StudyCommand::Noise(f) => (StudyKind::Noise, f),
        StudyCommand::Equilibrium(f) => (StudyKind::Equilibrium, f),
        StudyCommand::CoarsePose(f) => (StudyKind::CoarsePose, f),
        StudyCommand::CoarseCalibration(f) => (StudyKind::CoarseCalibration, f),
        StudyCommand::Basin(f) => (StudyKind::Basin, f),
        StudyCommand::Merge(m) => return merge(m),
    };
    let input = |e: anyhow::Error| Failure::Input(e);
    let scenario = kind
        .scenario(flags.scenario.as_deref())
        .map_err(|e| input(e.into()))?;
    let config = flags
        .request()
        .config(kind, &scenario)
        .and_then(|config| config.validate().map(|()| config))
        .map_err(|e| input(e.into()))?;
    let (shard, array_task) = resolve_shard(flags.shard).map_err(input)?;
    if flags.threads == Some(0) {
        return Err(Failure::Input(anyhow!("--threads: must be at least 1")));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(flags.threads.unwrap_or(0))
        .build()
        .map_err(|e| Failure::Io(anyhow!("cannot start the worker threads: {e}")))?;

    let total = shard_len(total_episodes(&config), shard);
    let bar = progress_bar(total as u64, kind);
    let started = Instant::now();
    let tick = || bar.inc(1);
    let mut file = pool
        .install(|| run_study(&config, &scenario, shard, &tick))
        .map_err(|e| Failure::Input(anyhow!("{e}")))?;
    file.array_task = array_task;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();

    let report = summarize(&file);
    files::write_all(&flags.out, &file, &report).map_err(Failure::Io)?;
    files::print_summary(
        &report,
        &flags.out,
        file.episodes.len(),
        elapsed,
        pool.current_num_threads(),
    )
    .map_err(Failure::Io)
}

fn merge(args: &MergeArgs) -> Result<(), Failure> {
    let files = shard_files::read_shards(&args.shards).map_err(Failure::Input)?;
    let merged = EpisodeFile::merge(files).map_err(|e| Failure::Input(anyhow!("{e}")))?;
    let report = summarize(&merged);
    files::write_all(&args.out, &merged, &report).map_err(Failure::Io)?;
    files::print_summary(&report, &args.out, merged.episodes.len(), f64::NAN, 0)
        .map_err(Failure::Io)
}

impl StudyFlags {
    /// The flags as the study engine takes them.
    fn request(&self) -> StudyRequest {
        StudyRequest {
            methods: self.methods.clone(),
            seed: self.seed,
            runs: self.runs,
            samples: self.samples,
            noise_px: self.noise_px,
            noise_current_only: self.noise_current_only,
            average_frames: self.average_frames,
            twist_filter_s: self.twist_filter,
            iterations: self.iterations,
            radius_m: self.radius,
            max_angle_deg: self.max_angle,
            goal_m: self.goal_m,
            goal_deg: self.goal_deg,
            divergence_m: self.divergence_m,
        }
    }
}

/// A bar on stderr when it is a terminal, hidden otherwise (pipes, files, CI logs).
fn progress_bar(len: u64, kind: StudyKind) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} episodes ({elapsed}, eta {eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("study {kind}"));
    bar
}
