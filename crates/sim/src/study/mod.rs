//! The robustness studies of §6.2 of the paper (image noise, unstable equilibria, coarse pose
//! signals, coarse calibration) and a convergence-domain study (`basin`) that §5.2's "almost
//! global" claim calls for.
//!
//! A study is a list of independent *episodes* (a noise realization, a sampled initial pose, a
//! study case), each run by every *arm* (a registered [`Method`], or a variant such as the
//! trifocal law on real reference points). Episodes run in parallel (rayon) and draw their
//! randomness from a seed derived from `(seed, episode index)` only, so the results do not
//! depend on the thread count nor on how the episodes are split into shards
//! ([`Shard`]): a shard's [`EpisodeFile`] holds the raw outcome of each of its episodes, and
//! [`summarize`] turns the episodes of one or many shards into the same [`StudyReport`].
//!
//! This module knows nothing of terminals or plotting: it reports progress through a callback
//! and hands tables and figure *data* to the caller.

pub mod basin;
pub mod calibration;
pub mod cases;
pub mod controllers;
pub mod equilibrium;
pub mod noise;
pub mod pose_bias;
mod shards;
pub mod stats;

pub use shards::{describe_gaps, gaps, ArrayTask, ArrayTaskError, Gap};

use crate::run::{RunOptions, RunResult, Session};
use crate::scenario::Scenario;
use geometry::Pose;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use servo::Method;
use std::collections::BTreeMap;
use thiserror::Error;

/// Version of the episode-file format (bumped when [`EpisodeFile`] changes).
pub const EPISODE_FORMAT: u32 = 1;

/// The studies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyKind {
    /// Table 2 (§6.2.1): final errors under 1 px image noise.
    Noise,
    /// §6.2.2: starts near the unstable equilibrium Ω2 (178° about z).
    Equilibrium,
    /// §6.2.3: biased dRi and dti fed to Algorithm 1.
    CoarsePose,
    /// §6.2.4: principal point at the image centre and +10 % focal lengths in the controller.
    CoarseCalibration,
    /// The convergence domain: success rate over sampled initial poses.
    Basin,
}

impl StudyKind {
    pub const ALL: [StudyKind; 5] = [
        StudyKind::Noise,
        StudyKind::Equilibrium,
        StudyKind::CoarsePose,
        StudyKind::CoarseCalibration,
        StudyKind::Basin,
    ];

    pub fn name(self) -> &'static str {
        match self {
            StudyKind::Noise => "noise",
            StudyKind::Equilibrium => "equilibrium",
            StudyKind::CoarsePose => "coarse-pose",
            StudyKind::CoarseCalibration => "coarse-calibration",
            StudyKind::Basin => "basin",
        }
    }
}

impl std::fmt::Display for StudyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a study could not run or its shards could not be merged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StudyError {
    #[error("{0}")]
    Config(String),
    #[error("{0}")]
    Merge(String),
    /// The shards do not hold every episode: which shards (and array tasks) are missing.
    #[error("{} (a shard not given, or its task failed or has not finished)", describe_gaps(.0))]
    MissingEpisodes(Vec<Gap>),
}

/// `--shard K/N`: the K-th (1-based) of N interleaved slices of the episodes (episode i belongs
/// to shard (i mod N) + 1, so every shard gets a fair mix of a study's episodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("expected K/N (e.g. 3/10), got {s:?}"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("K in K/N must be a positive integer, got {k:?}"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("N in K/N must be a positive integer, got {n:?}"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!("K/N needs 1 <= K <= N, got {k}/{n}"));
        }
        Ok(Shard { index: k, count: n })
    }

    pub fn contains(&self, episode: usize) -> bool {
        episode % self.count == self.index - 1
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Everything that fixes a study's numbers (the flags of `trifocal-servo study KIND`). Two
/// shards merge only if their configurations are equal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyConfig {
    pub kind: StudyKind,
    /// The methods compared (registry names), in the order the tables list them.
    pub methods: Vec<Method>,
    /// Names of the requested methods that are not registered (skipped, with a note).
    pub missing_methods: Vec<String>,
    /// The scenario's name (the base set-up: camera, scene, timing, gains).
    pub scenario: String,
    pub seed: u64,
    /// Episodes: noise runs, basin samples (the case studies have a fixed number).
    pub episodes: usize,
    /// Standard deviation of the pixel noise.
    pub noise_px: f64,
    /// Noise on the current images only (not on the initial and desired ones).
    pub noise_current_only: bool,
    /// Frames of the static initial and desired views averaged (1 = the paper).
    pub average_frames: usize,
    /// Time constant (s) of the first-order low-pass on the commanded twist (0 = off).
    pub twist_filter_s: f64,
    /// Iterations of each run (noise: fixed; others: the most).
    pub iterations: usize,
    /// basin: largest initial translation (m) and rotation (deg).
    pub radius_m: f64,
    pub max_angle_deg: f64,
    /// basin: success once within these of the desired pose.
    pub goal_m: f64,
    pub goal_deg: f64,
    /// basin: a camera farther than this from the desired pose has diverged.
    pub divergence_m: f64,
}

impl StudyConfig {
    /// The defaults of a study kind (the paper's settings where it gives them).
    pub fn defaults(kind: StudyKind) -> StudyConfig {
        let (episodes, noise_px, iterations) = match kind {
            StudyKind::Noise => (50, 1.0, noise::DEFAULT_ITERATIONS),
            StudyKind::Basin => (2000, 0.0, 1500),
            _ => (0, 0.0, 3000),
        };
        StudyConfig {
            kind,
            methods: Method::ALL.to_vec(),
            missing_methods: Vec::new(),
            scenario: String::new(),
            seed: 1,
            episodes,
            noise_px,
            noise_current_only: false,
            average_frames: 1,
            twist_filter_s: 0.0,
            iterations,
            radius_m: 0.5,
            max_angle_deg: 180.0,
            goal_m: 0.01,
            goal_deg: 1.0,
            divergence_m: 5.0,
        }
    }

    /// Checks the numbers (one-line messages naming the flag).
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |flag: &str, why: String| Err(StudyError::Config(format!("{flag}: {why}")));
        if self.methods.is_empty() {
            return bad("--methods", "no registered method to run".into());
        }
        if !(self.noise_px.is_finite() && self.noise_px >= 0.0) {
            return bad(
                "--noise-px",
                format!("must be >= 0 (got {})", self.noise_px),
            );
        }
        if self.average_frames == 0 {
            return bad("--average-frames", "must be at least 1".into());
        }
        if !(self.twist_filter_s.is_finite() && self.twist_filter_s >= 0.0) {
            return bad(
                "--twist-filter",
                format!("must be >= 0 seconds (got {})", self.twist_filter_s),
            );
        }
        if self.iterations == 0 || self.iterations > crate::scenario::MAX_ITERATIONS {
            return bad(
                "--iterations",
                format!(
                    "must be 1 to {} (got {})",
                    crate::scenario::MAX_ITERATIONS,
                    self.iterations
                ),
            );
        }
        let positive = [
            ("--radius", self.radius_m),
            ("--max-angle", self.max_angle_deg),
            ("--goal-m", self.goal_m),
            ("--goal-deg", self.goal_deg),
            ("--divergence-m", self.divergence_m),
        ];
        for (flag, x) in positive {
            if !(x.is_finite() && x > 0.0) {
                return bad(flag, format!("must be positive (got {x})"));
            }
        }
        if self.max_angle_deg > 180.0 {
            return bad(
                "--max-angle",
                format!("must be at most 180 degrees (got {})", self.max_angle_deg),
            );
        }
        match self.kind {
            StudyKind::Noise if self.episodes == 0 => {
                return bad("--runs", "must be at least 1".into())
            }
            StudyKind::Basin if self.episodes == 0 => {
                return bad("--samples", "must be at least 1".into())
            }
            _ => {}
        }
        Ok(())
    }

    /// The options of one run of episode seed `seed`.
    pub fn run_options(&self, seed: u64) -> RunOptions {
        // noise_px is validated, so this cannot fail; fall back to exact measurements anyway.
        RunOptions::new(self.noise_px, seed)
            .unwrap_or_else(|_| RunOptions::new(0.0, seed).expect("zero noise is valid"))
            .with_noise_on_reference(!self.noise_current_only)
            .with_reference_frames(self.average_frames)
    }
}

/// What one arm did in one episode: everything any study's summary needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The arm's name (a method, or a variant such as `trifocal-real-points`).
    pub arm: String,
    /// The controller could not be built (the reason); the other fields are then defaults.
    pub setup_error: Option<String>,
    pub converged: bool,
    pub lost_point: bool,
    pub diverged: bool,
    pub iterations: usize,
    /// ‖t_f − t_d‖ (m).
    #[serde(deserialize_with = "nullable::f64")]
    pub e_t_m: f64,
    /// ‖θu_f‖ (rad).
    #[serde(deserialize_with = "nullable::f64")]
    pub e_r_rad: f64,
    /// Final translation and θu (m, rad) as vectors, in Fd (studies that keep the path; NaN
    /// otherwise).
    #[serde(deserialize_with = "nullable::f64x3")]
    pub final_t: [f64; 3],
    #[serde(deserialize_with = "nullable::f64x3")]
    pub final_thetau: [f64; 3],
    /// Mean distance of the points in normalized coordinates (eq. 2) and in pixels.
    #[serde(deserialize_with = "nullable::f64")]
    pub e_i: f64,
    #[serde(deserialize_with = "nullable::f64")]
    pub e_i_px: f64,
    #[serde(deserialize_with = "nullable::f64")]
    pub path_length_m: f64,
    pub failure: Option<String>,
    /// Camera centres along the run (only for the studies that plot paths).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 3]>,
    /// (time s, ‖e‖ of the law, rotation angle deg) along the run (plotting studies only).
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "nullable::vec_f64x3"
    )]
    pub series: Vec<[f64; 3]>,
    /// The commanded twist [vx, vy, vz, ωx, ωy, ωz] along the run (plotting studies only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub twists: Vec<[f64; 6]>,
    /// The true pixel track of every point (None behind the camera), by point then iteration
    /// (plotting studies only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub image: Vec<Vec<Option<[f64; 2]>>>,
}

impl Outcome {
    /// An arm whose controller could not be built.
    pub fn setup_failed(arm: &str, reason: String) -> Outcome {
        Outcome {
            arm: arm.to_string(),
            setup_error: Some(reason.clone()),
            converged: false,
            lost_point: false,
            diverged: false,
            iterations: 0,
            e_t_m: f64::NAN,
            e_r_rad: f64::NAN,
            final_t: [f64::NAN; 3],
            final_thetau: [f64::NAN; 3],
            e_i: f64::NAN,
            e_i_px: f64::NAN,
            path_length_m: 0.0,
            failure: Some(format!("setup failed: {reason}")),
            path: Vec::new(),
            series: Vec::new(),
            twists: Vec::new(),
            image: Vec::new(),
        }
    }

    /// The outcome of a finished run; `keep_path` keeps the path and the series.
    pub fn from_run(arm: &str, result: &RunResult, scenario: &Scenario, keep_path: bool) -> Self {
        let s = &result.summary;
        let fx = 0.5 * (scenario.camera.fx + scenario.camera.fy);
        let (final_t, final_thetau) = match result.rows.last() {
            Some(row) if keep_path => (
                row.translation.into(),
                row.thetau_deg.map(f64::to_radians).into(),
            ),
            _ => ([f64::NAN; 3], [f64::NAN; 3]),
        };
        Outcome {
            arm: arm.to_string(),
            setup_error: None,
            converged: s.converged,
            lost_point: s.left_image,
            diverged: s.diverged,
            iterations: s.iterations,
            e_t_m: s.final_translation_error_m,
            e_r_rad: s.final_rotation_error_deg.to_radians(),
            final_t,
            final_thetau,
            e_i: s.final_feature_error_px / fx,
            e_i_px: s.final_feature_error_px,
            path_length_m: s.path_length_m,
            failure: s.failure.clone(),
            path: if keep_path {
                result.rows.iter().map(|r| r.translation.into()).collect()
            } else {
                Vec::new()
            },
            series: if keep_path {
                result
                    .rows
                    .iter()
                    .map(|r| {
                        [
                            r.time_s,
                            r.error_norm.unwrap_or(f64::NAN),
                            r.thetau_deg.norm(),
                        ]
                    })
                    .collect()
            } else {
                Vec::new()
            },
            twists: if keep_path {
                result
                    .rows
                    .iter()
                    .map(|r| {
                        let v = r.twist.to_vector6();
                        [v[0], v[1], v[2], v[3], v[4], v[5]]
                    })
                    .collect()
            } else {
                Vec::new()
            },
            image: if keep_path {
                let n = result.rows.first().map_or(0, |r| r.pixels.len());
                (0..n)
                    .map(|k| {
                        result
                            .rows
                            .iter()
                            .map(|r| r.pixels[k].map(|p| [p.x, p.y]))
                            .collect()
                    })
                    .collect()
            } else {
                Vec::new()
            },
        }
    }

    /// Converged, no point lost, no divergence, built.
    pub fn success(&self) -> bool {
        self.setup_error.is_none() && self.converged && !self.lost_point && !self.diverged
    }
}

/// One episode: its index, what defines it, and each arm's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    pub index: usize,
    /// The initial pose ᵈM_i of this episode: translation (m) and θu (rad).
    #[serde(deserialize_with = "nullable::f64x3")]
    pub initial_t: [f64; 3],
    #[serde(deserialize_with = "nullable::f64x3")]
    pub initial_thetau: [f64; 3],
    /// A label of the case (equilibrium, coarse studies), empty otherwise.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub case: String,
    pub outcomes: Vec<Outcome>,
}

impl Episode {
    pub fn new(index: usize, initial: &Pose, case: &str) -> Episode {
        Episode {
            index,
            initial_t: initial.translation.into(),
            initial_thetau: initial.thetau().into(),
            case: case.to_string(),
            outcomes: Vec::new(),
        }
    }
}

/// What a study run writes besides its report (`episodes.json`): the configuration, the shard
/// and the raw episodes, from which [`summarize`] rebuilds the report. Merging shards is
/// concatenating their episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeFile {
    pub format: u32,
    pub config: StudyConfig,
    pub shard: Shard,
    /// Episodes of the whole study (all shards).
    pub total_episodes: usize,
    /// Arm-level facts shared by every episode (e.g. the gain factors of the noise study).
    pub shared: BTreeMap<String, f64>,
    pub episodes: Vec<Episode>,
    /// The array task that ran this shard (`--shard slurm`), for naming a missing shard's task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub array_task: Option<ArrayTask>,
}

impl EpisodeFile {
    /// The episodes of `shard` of a study of `total_episodes`.
    pub fn new(
        config: &StudyConfig,
        shard: Shard,
        total_episodes: usize,
        shared: BTreeMap<String, f64>,
        episodes: Vec<Episode>,
    ) -> EpisodeFile {
        EpisodeFile {
            format: EPISODE_FORMAT,
            config: config.clone(),
            shard,
            total_episodes,
            shared,
            episodes,
            array_task: None,
        }
    }

    /// Combines the shards of one study, checking that they agree and cover every episode
    /// exactly once.
    pub fn merge(files: Vec<EpisodeFile>) -> Result<EpisodeFile, StudyError> {
        // Which shards (and array tasks) were given, to name the missing ones.
        let given: Vec<(Shard, Option<ArrayTask>)> = files
            .iter()
            .map(|f| (f.shard, f.array_task.clone()))
            .collect();
        let mut files = files.into_iter();
        let mut merged = files
            .next()
            .ok_or_else(|| StudyError::Merge("no shard to merge".into()))?;
        for f in files {
            if f.format != merged.format {
                return Err(StudyError::Merge(format!(
                    "shard {}: episode format {} differs from {}",
                    f.shard, f.format, merged.format
                )));
            }
            if f.config != merged.config {
                return Err(StudyError::Merge(format!(
                    "shard {}: its study settings differ from shard {}'s",
                    f.shard, merged.shard
                )));
            }
            if f.total_episodes != merged.total_episodes || f.shared != merged.shared {
                return Err(StudyError::Merge(format!(
                    "shard {}: its episode count or shared values differ from shard {}'s",
                    f.shard, merged.shard
                )));
            }
            merged.episodes.extend(f.episodes);
        }
        merged.episodes.sort_by_key(|e| e.index);
        if let Some(w) = merged
            .episodes
            .windows(2)
            .find(|w| w[0].index == w[1].index)
        {
            return Err(StudyError::Merge(format!(
                "episode {} appears twice (a shard given twice?)",
                w[0].index
            )));
        }
        if let Some(e) = merged
            .episodes
            .last()
            .filter(|e| e.index >= merged.total_episodes)
        {
            return Err(StudyError::Merge(format!(
                "episode {} is past the study's {} episodes",
                e.index, merged.total_episodes
            )));
        }
        if merged.episodes.len() != merged.total_episodes {
            let present = merged.episodes.iter().map(|e| e.index);
            return Err(StudyError::MissingEpisodes(shards::gaps_of(
                merged.total_episodes,
                present,
                &given,
            )));
        }
        merged.shard = Shard::WHOLE;
        merged.array_task = None;
        Ok(merged)
    }
}

/// A markdown-ready table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    pub title: String,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// One curve of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// The data of one figure (the caller draws it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// File stem (`success-by-angle` → `success-by-angle.svg`).
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Draw markers at the points as well as lines.
    pub markers: bool,
}

/// A study's results: `methods` is `study.json`'s per-arm object; `tables`, `figures` and
/// `notes` feed `study.md`, the SVGs and `report.html`.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    pub kind: StudyKind,
    pub config: StudyConfig,
    pub methods: BTreeMap<String, serde_json::Value>,
    pub title: String,
    pub tables: Vec<Table>,
    pub notes: Vec<String>,
    pub figures: Vec<Figure>,
}

impl StudyReport {
    /// The JSON of `study.json`: `{"kind", "methods", "config", "notes"}` (keys sorted, so
    /// the text is a function of the episodes only).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "kind": self.kind,
            "methods": self.methods,
            "config": self.config,
            "notes": self.notes,
        })
    }
}

/// The seed of episode `index`: ChaCha8 seeded with the study seed, on stream `index`, so
/// that each episode's randomness depends only on `(seed, index)`.
pub fn episode_seed(seed: u64, index: usize) -> u64 {
    episode_rng(seed, index).next_u64()
}

/// A generator of its own for episode `index` (independent streams of one ChaCha8 key).
pub fn episode_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Runs `run_episode` for every episode of `shard` in parallel (on the current rayon pool),
/// calling `progress` after each; the episodes come back in index order.
pub fn run_episodes<F>(
    total: usize,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
    run_episode: F,
) -> Vec<Episode>
where
    F: Fn(usize) -> Episode + Sync,
{
    let indices: Vec<usize> = (0..total).filter(|&i| shard.contains(i)).collect();
    indices
        .into_par_iter()
        .map(|i| {
            let e = run_episode(i);
            progress();
            e
        })
        .collect()
}

/// How many episodes of a study `shard` runs (for a progress bar).
pub fn shard_len(total: usize, shard: Shard) -> usize {
    (0..total).filter(|&i| shard.contains(i)).count()
}

/// Runs one arm from a session: builds the controller with `build`, runs it, records the
/// outcome (a setup error becomes an outcome too).
pub fn run_arm(
    arm: &str,
    scenario: &Scenario,
    session: Session,
    keep_path: bool,
    build: impl FnOnce(&Session) -> Result<Box<dyn servo::Controller>, String>,
) -> Outcome {
    match build(&session) {
        Ok(mut controller) => {
            let result = session.run(controller.as_mut());
            Outcome::from_run(arm, &result, scenario, keep_path)
        }
        Err(reason) => Outcome::setup_failed(arm, reason),
    }
}

/// The default set-up of the noise, coarse-pose and coarse-calibration studies
/// (`scenarios/study-motion.toml`): the general-motion case of Table 1 (same camera, scene and
/// rotation) from [0.3, −0.5, 0.3] m, whose noise-free path keeps every point at least 30 px
/// inside the image. General-motion's own path passes 2 px from the border, so 1 px of noise,
/// or any perturbation, makes a point leave.
pub fn default_scenario() -> Result<Scenario, crate::ScenarioError> {
    Scenario::from_toml_str(
        include_str!("../../../../scenarios/study-motion.toml"),
        "study-motion.toml",
    )
}

/// Runs `method` in a session of `scenario` (the simulated truth) under `opts`, built from
/// `belief` (what the controller is told: camera, parameters), with the study's gain factor
/// and twist filter.
pub fn run_method(
    method: Method,
    scenario: &Scenario,
    belief: &Scenario,
    opts: RunOptions,
    factor: f64,
    config: &StudyConfig,
    keep_path: bool,
) -> Outcome {
    let session = Session::new(scenario, opts);
    run_arm(method.name(), scenario, session, keep_path, |s| {
        crate::run::build_controller(method, belief, s.reference())
            .map(|c| controllers::wrap(c, factor, config.twist_filter_s))
            .map_err(|e| e.to_string())
    })
}

/// Runs a whole study (or one shard of it) on the current rayon pool.
pub fn run_study(
    config: &StudyConfig,
    scenario: &Scenario,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> Result<EpisodeFile, StudyError> {
    config.validate()?;
    match config.kind {
        StudyKind::Noise => noise::run(config, scenario, shard, progress),
        StudyKind::Basin => basin::run(config, scenario, shard, progress),
        StudyKind::Equilibrium => Ok(cases::run_cases(
            config,
            &equilibrium::specs(scenario),
            shard,
            progress,
        )),
        StudyKind::CoarsePose => Ok(cases::run_cases(
            config,
            &pose_bias::specs(scenario),
            shard,
            progress,
        )),
        StudyKind::CoarseCalibration => Ok(cases::run_cases(
            config,
            &calibration::specs(scenario),
            shard,
            progress,
        )),
    }
}

/// How many episodes `config`'s study has (for a progress bar before it runs).
pub fn total_episodes(config: &StudyConfig) -> usize {
    match config.kind {
        StudyKind::Noise | StudyKind::Basin => config.episodes,
        StudyKind::Equilibrium => equilibrium::CASES.len(),
        StudyKind::CoarsePose => pose_bias::CASES.len(),
        StudyKind::CoarseCalibration => calibration::CASES.len(),
    }
}

/// The report of a complete set of episodes (one run, or merged shards).
pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let mut report = match file.config.kind {
        StudyKind::Noise => noise::summarize(file),
        StudyKind::Basin => basin::summarize(file),
        StudyKind::Equilibrium => equilibrium::summarize(file),
        StudyKind::CoarsePose => pose_bias::summarize(file),
        StudyKind::CoarseCalibration => calibration::summarize(file),
    };
    for name in &file.config.missing_methods {
        report.notes.push(format!(
            "method {name} is not registered in this build: skipped"
        ));
    }
    if !file.shard.is_whole() {
        report.notes.push(format!(
            "partial results: shard {} of a {}-episode study (merge the shards with `trifocal-servo study merge`)",
            file.shard, file.total_episodes
        ));
    }
    report
}

/// The arm names of a list of outcomes in first-seen order.
pub(crate) fn arm_names(file: &EpisodeFile) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for e in &file.episodes {
        for o in &e.outcomes {
            if !names.contains(&o.arm) {
                names.push(o.arm.clone());
            }
        }
    }
    names
}

/// Formats a number for a table: 4 significant digits, `—` for NaN.
pub(crate) fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

/// serde_json writes a non-finite number as `null`; these read `null` back as NaN, so that an
/// episode file round-trips exactly (with serde_json's `float_roundtrip` for the finite ones).
mod nullable {
    use serde::{Deserialize, Deserializer};

    pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub fn f64x3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
        Ok(<[Option<f64>; 3]>::deserialize(d)?.map(|x| x.unwrap_or(f64::NAN)))
    }

    pub fn vec_f64x3<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
        Ok(Vec::<[Option<f64>; 3]>::deserialize(d)?
            .into_iter()
            .map(|a| a.map(|x| x.unwrap_or(f64::NAN)))
            .collect())
    }
}

#[cfg(test)]
mod tests;
