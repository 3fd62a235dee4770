//! How a study's episodes run: in parallel on the current rayon pool, each from its own seed,
//! each arm in a session of its own.

use super::config::{Shard, StudyConfig};
use super::controllers::wrap;
use super::episode::{Episode, Outcome};
use crate::{Belief, RunOptions, Scenario, Session};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use servo::Method;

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

/// Runs `method` in a session of `scenario` (the simulated truth) under `opts`, the controller
/// told `belief` (camera, parameters), with the study's gain factor and twist filter.
pub fn run_method(
    method: Method,
    scenario: &Scenario,
    belief: &Belief,
    opts: RunOptions,
    factor: f64,
    config: &StudyConfig,
    keep_path: bool,
) -> Outcome {
    let session = Session::believing(scenario, belief.clone(), opts);
    run_arm(method.name(), scenario, session, keep_path, |s| {
        s.build_controller(method)
            .map(|c| wrap(c, factor, config.twist_filter_s))
            .map_err(|e| e.to_string())
    })
}
