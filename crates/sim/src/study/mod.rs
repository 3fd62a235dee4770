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
mod shards;
mod stats;

pub use config::{describe_gaps, Gap, Shard, ShardError, StudyConfig, StudyError, StudyKind};
pub use episode::{Episode, EpisodeFile, Outcome, EPISODE_FORMAT};
pub use noise::{PAPER_ESTIMATOR, PAPER_SELECTION, PAPER_TABLE_2, REAL_POINTS};
pub use report::StudyReport;
pub use request::StudyRequest;
pub use runner::shard_len;
pub use shards::{ArrayTask, ArrayTaskError};

#[cfg(test)]
pub(crate) use calibration::coarse_camera;

use crate::{Scenario, ScenarioError};
use runner::run_episodes;
use std::collections::BTreeMap;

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
    // a sampled study: `config.episodes` episodes, `episode(i)` the i-th
    let sampled = |shared, episode: &(dyn Fn(usize) -> Episode + Sync)| {
        let episodes = run_episodes(config.episodes, shard, progress, episode);
        EpisodeFile::new(config, shard, config.episodes, shared, episodes)
    };
    // a study of cases, each run once
    let run_specs = |specs: Vec<cases::CaseSpec>| cases::run_cases(config, &specs, shard, progress);
    match config.kind {
        StudyKind::Noise => {
            let study = noise::NoiseStudy::new(config, scenario)?;
            Ok(sampled(study.shared(), &|i| study.episode(i)))
        }
        StudyKind::Basin => Ok(sampled(BTreeMap::new(), &|i| {
            basin::episode(config, scenario, i)
        })),
        StudyKind::Equilibrium => Ok(run_specs(equilibrium::specs(scenario))),
        StudyKind::CoarsePose => Ok(run_specs(pose_bias::specs(scenario))),
        StudyKind::CoarseCalibration => Ok(run_specs(calibration::specs(scenario))),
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
