//! The raw results of a study: each arm's outcome in each episode, and the file of a shard's
//! episodes (`episodes.json`) from which the report is rebuilt, merged shards included.

use super::config::{Gap, Shard, StudyConfig, StudyError};
use super::shards::{gaps_of, ArrayTask};
use crate::Scenario;
use geometry::Pose;
use results::RunResult;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of the episode-file format (bumped when [`EpisodeFile`] changes).
pub const EPISODE_FORMAT: u32 = 1;

/// What one arm did in one episode: everything any study's summary needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The arm's name (a method, or a variant such as `trifocal-real-points`).
    pub arm: String,
    /// The controller could not be built (the reason); the other fields are then defaults.
    pub setup_error: Option<String>,
    /// The controller reported convergence (and no point left the image).
    pub converged: bool,
    /// A point left the image or went behind the camera.
    pub lost_point: bool,
    /// The camera went farther than the divergence distance.
    pub diverged: bool,
    /// Iterations run.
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
    /// Final θu (rad), in Fd (NaN when the path is not kept).
    #[serde(deserialize_with = "nullable::f64x3")]
    pub final_thetau: [f64; 3],
    /// Mean distance of the points in normalized coordinates (eq. 2) and in pixels.
    #[serde(deserialize_with = "nullable::f64")]
    pub e_i: f64,
    /// The same in pixels.
    #[serde(deserialize_with = "nullable::f64")]
    pub e_i_px: f64,
    /// Length of the camera path (m).
    #[serde(deserialize_with = "nullable::f64")]
    pub path_length_m: f64,
    /// Why the run failed, if it did.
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
    /// The episode's index in the study.
    pub index: usize,
    /// The initial pose ᵈM_i of this episode: translation (m) and θu (rad).
    #[serde(deserialize_with = "nullable::f64x3")]
    pub initial_t: [f64; 3],
    /// θu of ᵈM_i (rad).
    #[serde(deserialize_with = "nullable::f64x3")]
    pub initial_thetau: [f64; 3],
    /// A label of the case (equilibrium, coarse studies), empty otherwise.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub case: String,
    /// Each arm's outcome, in the order the arms ran.
    pub outcomes: Vec<Outcome>,
}

impl Episode {
    /// Episode `index` from ᵈM_i, labelled `case` (empty for the noise and basin studies).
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
/// and the raw episodes, from which [`crate::summarize`] rebuilds the report. Merging shards is
/// concatenating their episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeFile {
    /// [`EPISODE_FORMAT`] of the writer.
    pub format: u32,
    /// The study's settings.
    pub config: StudyConfig,
    /// The shard these episodes are.
    pub shard: Shard,
    /// Episodes of the whole study (all shards).
    pub total_episodes: usize,
    /// Arm-level facts shared by every episode (e.g. the gain factors of the noise study).
    pub shared: BTreeMap<String, f64>,
    /// The episodes, in index order.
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

    /// The episodes of the study of `files` that none of them holds, grouped by the shard that
    /// runs them when all the files have one shard count (a rerun of its task fills the gap).
    pub fn missing_episodes(files: &[EpisodeFile]) -> Vec<Gap> {
        let Some(first) = files.first() else {
            return Vec::new();
        };
        let given: Vec<(Shard, Option<ArrayTask>)> = files
            .iter()
            .map(|f| (f.shard, f.array_task.clone()))
            .collect();
        let present = files
            .iter()
            .flat_map(|f| f.episodes.iter().map(|e| e.index));
        gaps_of(first.total_episodes, present, &given)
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
        let mut merged = files.next().ok_or_else(|| StudyError::Merge {
            reason: "no shard to merge".into(),
        })?;
        for f in files {
            if f.format != merged.format {
                return Err(StudyError::Merge {
                    reason: format!(
                        "shard {}: episode format {} differs from {}",
                        f.shard, f.format, merged.format
                    ),
                });
            }
            if f.config != merged.config {
                return Err(StudyError::Merge {
                    reason: format!(
                        "shard {}: its study settings differ from shard {}'s",
                        f.shard, merged.shard
                    ),
                });
            }
            if f.total_episodes != merged.total_episodes || f.shared != merged.shared {
                return Err(StudyError::Merge {
                    reason: format!(
                        "shard {}: its episode count or shared values differ from shard {}'s",
                        f.shard, merged.shard
                    ),
                });
            }
            merged.episodes.extend(f.episodes);
        }
        merged.episodes.sort_by_key(|e| e.index);
        if let Some(w) = merged
            .episodes
            .windows(2)
            .find(|w| w[0].index == w[1].index)
        {
            return Err(StudyError::Merge {
                reason: format!(
                    "episode {} appears twice (a shard given twice?)",
                    w[0].index
                ),
            });
        }
        if let Some(e) = merged
            .episodes
            .last()
            .filter(|e| e.index >= merged.total_episodes)
        {
            return Err(StudyError::Merge {
                reason: format!(
                    "episode {} is past the study's {} episodes",
                    e.index, merged.total_episodes
                ),
            });
        }
        if merged.episodes.len() != merged.total_episodes {
            let present = merged.episodes.iter().map(|e| e.index);
            return Err(StudyError::MissingEpisodes {
                gaps: gaps_of(merged.total_episodes, present, &given),
            });
        }
        merged.shard = Shard::WHOLE;
        merged.array_task = None;
        Ok(merged)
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
