//! A study run as a batch array (Slurm, or any scheduler with array jobs): which [`Shard`] an
//! array task runs ([`ArrayTask`]), and which episodes, shards and tasks a merge is missing
//! ([`Gap`]).

use super::config::{Gap, Shard};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why the Slurm variables name no shard (each message one line, naming the variable).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ArrayTaskError {
    /// A required variable is not set: not inside an array task.
    #[error(
        "{name} is not set (not a task of a Slurm array job: submit with sbatch --array=1-N, \
         or give --shard K/N)"
    )]
    Unset {
        /// The variable.
        name: &'static str,
    },
    /// A variable is not a non-negative integer.
    #[error("{name}: expected a non-negative integer, got {value:?}")]
    NotANumber {
        /// The variable.
        name: &'static str,
        /// What it holds.
        value: String,
    },
    /// `SLURM_ARRAY_TASK_COUNT` or `SLURM_ARRAY_TASK_STEP` is 0.
    #[error("{name} must be at least 1, got 0")]
    Zero {
        /// The variable.
        name: &'static str,
    },
    /// The task ids are not `first + k·step` (a list such as `--array=1,4,5`).
    #[error(
        "the array is not an evenly spaced range (SLURM_ARRAY_TASK_MIN={first}, STEP={step}, \
         COUNT={count} but MAX={last}, as from --array=1,4,5): --shard slurm needs --array=A-B \
         or A-B:S; give --shard K/N instead"
    )]
    Uneven {
        /// `SLURM_ARRAY_TASK_MIN`.
        first: u64,
        /// `SLURM_ARRAY_TASK_STEP`.
        step: u64,
        /// `SLURM_ARRAY_TASK_COUNT`.
        count: u64,
        /// `SLURM_ARRAY_TASK_MAX`.
        last: u64,
    },
    /// This task's id is not one of the array's.
    #[error(
        "SLURM_ARRAY_TASK_ID={id} is not a task of the array (SLURM_ARRAY_TASK_MIN={first}, \
         STEP={step}, COUNT={count})"
    )]
    NotInArray {
        /// `SLURM_ARRAY_TASK_ID`.
        id: u64,
        /// `SLURM_ARRAY_TASK_MIN`.
        first: u64,
        /// `SLURM_ARRAY_TASK_STEP`.
        step: u64,
        /// `SLURM_ARRAY_TASK_COUNT`.
        count: u64,
    },
}

/// The array task that ran a shard (`--shard slurm`), kept in its episode file so that `merge`
/// can name the task of a shard that is missing.
///
/// Task ids run `first, first + step, …` (Slurm's `--array=FIRST-LAST:STEP`); task `id` runs
/// shard `(id − first) / step + 1` of `count`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArrayTask {
    /// The array's job id (`SLURM_ARRAY_JOB_ID`), when the scheduler gives it.
    pub job: Option<String>,
    /// This task's id (`SLURM_ARRAY_TASK_ID`).
    pub id: u64,
    /// The array's first task id (`SLURM_ARRAY_TASK_MIN`, 0 when unset).
    pub first: u64,
    /// The step between task ids (`SLURM_ARRAY_TASK_STEP`, 1 when unset).
    pub step: u64,
    /// Tasks in the array (`SLURM_ARRAY_TASK_COUNT`): the number of shards.
    pub count: u64,
}

impl ArrayTask {
    /// Reads the array task from Slurm's variables (`var` looks one up, e.g. in the
    /// environment): `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` are required,
    /// `SLURM_ARRAY_TASK_MIN` (default 0), `SLURM_ARRAY_TASK_STEP` (default 1) and
    /// `SLURM_ARRAY_TASK_MAX` are checked against them. Each error is one line naming the
    /// variable.
    ///
    /// ```
    /// use sim::{ArrayTask, Shard};
    /// let env = |name: &str| match name {
    ///     "SLURM_ARRAY_TASK_ID" => Some("3".to_string()),
    ///     "SLURM_ARRAY_TASK_COUNT" => Some("8".to_string()),
    ///     "SLURM_ARRAY_TASK_MIN" => Some("1".to_string()),
    ///     _ => None,
    /// };
    /// let task = ArrayTask::from_slurm_env(env).unwrap();
    /// assert_eq!(task.shard(), Shard { index: 3, count: 8 });
    /// ```
    pub fn from_slurm_env(
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<ArrayTask, ArrayTaskError> {
        let number = |name: &'static str| -> Result<Option<u64>, ArrayTaskError> {
            match var(name) {
                None => Ok(None),
                Some(value) => value
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| ArrayTaskError::NotANumber { name, value }),
            }
        };
        let required = |name: &'static str| -> Result<u64, ArrayTaskError> {
            number(name)?.ok_or(ArrayTaskError::Unset { name })
        };
        let id = required("SLURM_ARRAY_TASK_ID")?;
        let count = required("SLURM_ARRAY_TASK_COUNT")?;
        let first = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if count == 0 {
            return Err(ArrayTaskError::Zero {
                name: "SLURM_ARRAY_TASK_COUNT",
            });
        }
        if step == 0 {
            return Err(ArrayTaskError::Zero {
                name: "SLURM_ARRAY_TASK_STEP",
            });
        }
        if let Some(last) = number("SLURM_ARRAY_TASK_MAX")? {
            // A list such as --array=1,4,5 has COUNT=3 but MIN=1, MAX=5: its ids are not
            // first + k·step, so no shard numbering follows from them.
            if (count - 1)
                .checked_mul(step)
                .and_then(|d| d.checked_add(first))
                != Some(last)
            {
                return Err(ArrayTaskError::Uneven {
                    first,
                    step,
                    count,
                    last,
                });
            }
        }
        if id < first || (id - first) % step != 0 || (id - first) / step >= count {
            return Err(ArrayTaskError::NotInArray {
                id,
                first,
                step,
                count,
            });
        }
        Ok(ArrayTask {
            job: var("SLURM_ARRAY_JOB_ID").filter(|j| !j.trim().is_empty()),
            id,
            first,
            step,
            count,
        })
    }

    /// The shard this task runs.
    pub fn shard(&self) -> Shard {
        Shard {
            index: ((self.id - self.first) / self.step + 1) as usize,
            count: self.count as usize,
        }
    }

    /// The id of the task of the same array that runs `shard` (None for another shard count).
    pub fn id_of(&self, shard: Shard) -> Option<u64> {
        if shard.count as u64 != self.count {
            return None;
        }
        (shard.index as u64 - 1)
            .checked_mul(self.step)?
            .checked_add(self.first)
    }

    /// `array task ID of job JOB` for the task that runs `shard`.
    pub fn describe(&self, shard: Shard) -> Option<String> {
        let id = self.id_of(shard)?;
        Some(match &self.job {
            Some(job) => format!("array task {id} of job {job}"),
            None => format!("array task {id}"),
        })
    }
}

/// The episodes of a study of `total` that are not `present`, grouped by the shard that runs
/// them when the shards `given` all have one count, with its array task when one of them ran
/// as one (see [`EpisodeFile::missing_episodes`](super::EpisodeFile::missing_episodes)).
pub(crate) fn gaps_of(
    total: usize,
    present: impl Iterator<Item = usize>,
    given: &[(Shard, Option<ArrayTask>)],
) -> Vec<Gap> {
    let mut held = vec![false; total];
    for i in present {
        if let Some(h) = held.get_mut(i) {
            *h = true;
        }
    }
    let missing = (0..total).filter(|&i| !held[i]);
    let count = given.first().map_or(1, |(s, _)| s.count);
    if count == 1 || given.iter().any(|(s, _)| s.count != count) {
        let episodes: Vec<usize> = missing.collect();
        return if episodes.is_empty() {
            Vec::new()
        } else {
            vec![Gap {
                shard: None,
                task: None,
                episodes,
            }]
        };
    }
    let task = given.iter().find_map(|(_, t)| t.as_ref());
    let mut by_shard: Vec<Vec<usize>> = vec![Vec::new(); count];
    for i in missing {
        by_shard[i % count].push(i);
    }
    by_shard
        .into_iter()
        .enumerate()
        .filter(|(_, episodes)| !episodes.is_empty())
        .map(|(k, episodes)| {
            let shard = Shard {
                index: k + 1,
                count,
            };
            Gap {
                shard: Some(shard),
                task: task.and_then(|t| t.describe(shard)),
                episodes,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::{describe_gaps, Episode, EpisodeFile, StudyConfig, StudyKind};
    use super::*;
    use geometry::Pose;
    use std::collections::BTreeMap;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    fn slurm(
        id: &str,
        min: &str,
        max: &str,
        step: &str,
        count: &str,
    ) -> Result<ArrayTask, ArrayTaskError> {
        ArrayTask::from_slurm_env(env(&[
            ("SLURM_ARRAY_JOB_ID", "41"),
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", min),
            ("SLURM_ARRAY_TASK_MAX", max),
            ("SLURM_ARRAY_TASK_STEP", step),
            ("SLURM_ARRAY_TASK_COUNT", count),
        ]))
    }

    #[test]
    fn array_tasks_map_to_shards_whatever_the_first_id_and_step() {
        // --array=1-8, --array=0-7, --array=10-24:2
        let one_based = slurm("3", "1", "8", "1", "8").unwrap();
        assert_eq!(one_based.shard(), Shard { index: 3, count: 8 });
        assert_eq!(one_based.job.as_deref(), Some("41"));
        assert_eq!(
            slurm("0", "0", "7", "1", "8").unwrap().shard(),
            Shard { index: 1, count: 8 }
        );
        let stepped = slurm("24", "10", "24", "2", "8").unwrap();
        assert_eq!(stepped.shard(), Shard { index: 8, count: 8 });
        // Every task of an array runs a different shard, and id_of inverts shard().
        for id in (10..=24).step_by(2) {
            let t = slurm(&id.to_string(), "10", "24", "2", "8").unwrap();
            assert_eq!(t.id_of(t.shard()), Some(id));
        }
        assert_eq!(
            one_based.describe(Shard { index: 5, count: 8 }).as_deref(),
            Some("array task 5 of job 41")
        );
        assert_eq!(one_based.id_of(Shard { index: 1, count: 4 }), None);
        // Without MIN, MAX and STEP the array starts at 0.
        let bare = ArrayTask::from_slurm_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]))
        .unwrap();
        assert_eq!(bare.shard(), Shard { index: 3, count: 4 });
        assert_eq!(bare.job, None);
    }

    #[test]
    fn missing_or_inconsistent_variables_are_named() {
        let cases = [
            (
                ArrayTask::from_slurm_env(env(&[])),
                "SLURM_ARRAY_TASK_ID is not set",
            ),
            (
                ArrayTask::from_slurm_env(env(&[("SLURM_ARRAY_TASK_ID", "1")])),
                "SLURM_ARRAY_TASK_COUNT is not set",
            ),
            (
                slurm("x", "1", "8", "1", "8"),
                "SLURM_ARRAY_TASK_ID: expected",
            ),
            (
                slurm("3", "1", "8", "1", "-8"),
                "SLURM_ARRAY_TASK_COUNT: expected",
            ),
            (slurm("3", "1", "8", "0", "8"), "STEP must be at least 1"),
            (slurm("0", "1", "1", "1", "0"), "COUNT must be at least 1"),
            // --array=1,4,5
            (slurm("4", "1", "5", "1", "3"), "not an evenly spaced range"),
            (
                slurm("0", "1", "8", "1", "8"),
                "SLURM_ARRAY_TASK_ID=0 is not a task",
            ),
            (
                slurm("11", "10", "24", "2", "8"),
                "SLURM_ARRAY_TASK_ID=11 is not a task",
            ),
            (
                ArrayTask::from_slurm_env(env(&[
                    ("SLURM_ARRAY_TASK_ID", "4"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                ])),
                "SLURM_ARRAY_TASK_ID=4 is not a task",
            ),
        ];
        for (result, needle) in cases {
            let err = result.expect_err(needle).to_string();
            assert!(err.contains(needle), "{err}");
            assert_eq!(err.lines().count(), 1, "{err}");
        }
    }

    fn shard_file(total: usize, shard: Shard, task: Option<ArrayTask>) -> EpisodeFile {
        let episodes = (0..total)
            .filter(|&i| shard.contains(i))
            .map(|i| Episode::new(i, &Pose::identity(), ""))
            .collect();
        let config = StudyConfig::defaults(StudyKind::Basin);
        let mut file = EpisodeFile::new(&config, shard, total, BTreeMap::new(), episodes);
        file.array_task = task;
        file
    }

    #[test]
    fn gaps_name_the_shard_its_task_and_its_episodes() {
        let task = |k: u64| ArrayTask {
            job: Some("41".into()),
            id: k,
            first: 1,
            step: 1,
            count: 8,
        };
        let files: Vec<EpisodeFile> = [1, 2, 4, 5, 6, 7, 8]
            .into_iter()
            .map(|k| shard_file(400, Shard { index: k, count: 8 }, Some(task(k as u64))))
            .collect();
        let gaps = EpisodeFile::missing_episodes(&files);
        assert_eq!(gaps.len(), 1);
        assert_eq!(gaps[0].shard, Some(Shard { index: 3, count: 8 }));
        assert_eq!(gaps[0].episodes.len(), 50);
        assert_eq!(
            gaps[0].to_string(),
            "shard 3/8 (array task 3 of job 41): episodes 2, 10, 18, …, 394 (50 episodes)"
        );
        assert!(describe_gaps(&gaps).starts_with("missing shard 3/8 (array task 3 of job 41)"));
        let many: Vec<EpisodeFile> = [1, 8]
            .into_iter()
            .map(|k| shard_file(400, Shard { index: k, count: 8 }, Some(task(k as u64))))
            .collect();
        let line = describe_gaps(&EpisodeFile::missing_episodes(&many));
        assert!(
            line.starts_with("missing 6 shards (300 episodes): shard 2/8 (array task 2 of job 41)")
                && line.ends_with("; and 2 more"),
            "{line}"
        );
        // Shards from explicit --shard K/N name no task; complete shards leave no gap.
        let plain: Vec<EpisodeFile> = (1..=3)
            .map(|k| shard_file(10, Shard { index: k, count: 3 }, None))
            .collect();
        assert!(EpisodeFile::missing_episodes(&plain).is_empty());
        assert_eq!(
            EpisodeFile::missing_episodes(&plain[1..])[0].to_string(),
            "shard 1/3: episodes 0, 3, 6, 9 (4 episodes)"
        );
        // Shards of different counts: the episodes alone.
        let mixed = vec![
            shard_file(6, Shard { index: 1, count: 2 }, None),
            shard_file(6, Shard { index: 2, count: 3 }, None),
        ];
        assert_eq!(
            EpisodeFile::missing_episodes(&mixed)[0].to_string(),
            "episodes 3, 5 (2 episodes)"
        );
    }
}
