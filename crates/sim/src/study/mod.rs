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

mod basin;
mod calibration;
mod cases;
mod config;
mod controllers;
mod episode;
mod equilibrium;
mod noise;
mod pose_bias;
mod report;
mod request;
mod runner;
mod stats;

pub use config::{Shard, ShardError, StudyConfig, StudyError, StudyKind};
pub use episode::{Episode, EpisodeFile, Outcome, EPISODE_FORMAT};
pub use noise::{PAPER_ESTIMATOR, PAPER_TABLE_2, REAL_POINTS};
pub use report::StudyReport;
pub use request::StudyRequest;
pub use runner::shard_len;

#[cfg(test)]
pub(crate) use calibration::coarse_camera;

use crate::{Scenario, ScenarioError};

/// The default set-up of the noise, coarse-pose and coarse-calibration studies
/// (`scenarios/study-motion.toml`): the general-motion case of Table 1 (same camera, scene and
/// rotation) from [0.3, −0.5, 0.3] m, whose noise-free path keeps every point at least 30 px
/// inside the image. General-motion's own path passes 2 px from the border, so 1 px of noise,
/// or any perturbation, makes a point leave.
pub fn default_study_scenario() -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(
        include_str!("../../../../scenarios/study-motion.toml"),
        "study-motion.toml",
    )
}

/// Runs a whole study (or one shard of it) on the current rayon pool.
///
/// ```
/// use sim::{default_study_scenario, run_study, summarize, Shard, StudyConfig, StudyKind};
///
/// let scenario = default_study_scenario().unwrap();
/// let mut config = StudyConfig::defaults(StudyKind::Noise);
/// config.methods = vec![servo::Method::Trifocal];
/// config.episodes = 2;
/// config.iterations = 100;
/// let file = run_study(&config, &scenario, Shard::WHOLE, &|| {}).unwrap();
/// let report = summarize(&file);
/// assert_eq!(file.episodes.len(), 2);
/// assert!(report.methods.contains_key("trifocal"));
/// assert!(report.page.title.starts_with("Noise study"));
/// ```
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
        report.page.notes.push(format!(
            "method {name} is not registered in this build: skipped"
        ));
    }
    if !file.shard.is_whole() {
        report.page.notes.push(format!(
            "partial results: shard {} of a {}-episode study (merge the shards with `trifocal-servo study merge`)",
            file.shard, file.total_episodes
        ));
    }
    report
}

#[cfg(test)]
mod tests;
