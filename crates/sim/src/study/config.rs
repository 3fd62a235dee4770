//! What fixes a study's numbers: its kind, its settings (the flags of `trifocal-servo study`),
//! and the shard of its episodes one run computes.

use crate::{PixelSigma, RunOptions, MAX_ITERATIONS};

/// Most runs (`--runs`) or samples (`--samples`) one study may ask for.
pub const MAX_EPISODES: usize = 1_000_000;
/// Most frames (`--average-frames`) averaged into the initial and desired images.
pub const MAX_AVERAGE_FRAMES: usize = 1000;
use serde::{Deserialize, Serialize};
use servo::Method;
use thiserror::Error;

/// Iterations of every run of the noise study: the noise-free trifocal law reaches its stopping
/// threshold on the built-in cases within ~950 iterations (dt = 0.033 s), so 1000 leaves each
/// method settled.
pub const NOISE_ITERATIONS: usize = 1000;

/// 1 px: the noise of the paper's Table 2.
const ONE_PIXEL: PixelSigma = match PixelSigma::new(1.0) {
    Ok(s) => s,
    Err(_) => PixelSigma::ZERO,
};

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
    /// Every study.
    pub const ALL: [StudyKind; 5] = [
        StudyKind::Noise,
        StudyKind::Equilibrium,
        StudyKind::CoarsePose,
        StudyKind::CoarseCalibration,
        StudyKind::Basin,
    ];

    /// The study's name on the command line (`coarse-pose`).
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
    /// A setting is out of range.
    #[error("{flag}: {reason}")]
    Config {
        /// The command-line flag of the setting (`--runs`).
        flag: &'static str,
        /// Why the value is invalid.
        reason: String,
    },
    /// The study cannot run on its scenario.
    #[error("{scenario}: {reason}")]
    Setup {
        /// The scenario's name.
        scenario: String,
        /// Why.
        reason: String,
    },
    /// The shards do not make one study.
    #[error("{reason}")]
    Merge {
        /// Why.
        reason: String,
    },
    /// The shards do not hold every episode: which shards (and array tasks) are missing.
    #[error(
        "{} (a shard not given, or its task failed or has not finished)",
        describe_gaps(gaps)
    )]
    MissingEpisodes {
        /// The missing episodes, by shard.
        gaps: Vec<Gap>,
    },
}

/// A `--shard` value that is not `K/N` with 1 ≤ K ≤ N.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardError {
    /// Not of the form `K/N`.
    #[error("expected K/N (e.g. 3/10), got {got:?}")]
    Syntax {
        /// The text given.
        got: String,
    },
    /// K or N is not a positive integer.
    #[error("{which} in K/N must be a positive integer, got {got:?}")]
    NotAnInteger {
        /// `K` or `N`.
        which: &'static str,
        /// The text given.
        got: String,
    },
    /// K or N out of range.
    #[error("K/N needs 1 <= K <= N, got {k}/{n}")]
    Range {
        /// K.
        k: usize,
        /// N.
        n: usize,
    },
}

/// `--shard K/N`: the K-th (1-based) of N interleaved slices of the episodes (episode i belongs
/// to shard (i mod N) + 1, so every shard gets a fair mix of a study's episodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K (1-based).
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// All the episodes (1/1).
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax { got: s.into() })?;
        let integer = |which, text: &str| {
            text.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::NotAnInteger {
                    which,
                    got: text.into(),
                })
        };
        let (k, n) = (integer("K", k)?, integer("N", n)?);
        if n == 0 || k == 0 || k > n {
            return Err(ShardError::Range { k, n });
        }
        Ok(Shard { index: k, count: n })
    }

    /// Whether episode `episode` belongs to this shard.
    pub fn contains(&self, episode: usize) -> bool {
        episode % self.count == self.index - 1
    }

    /// Whether this shard is the whole study.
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
    /// The study.
    pub kind: StudyKind,
    /// The methods compared (registry names), in the order the tables list them.
    pub methods: Vec<Method>,
    /// Names of the requested methods that are not registered (skipped, with a note).
    pub missing_methods: Vec<String>,
    /// The scenario's name (the base set-up: camera, scene, timing, gains).
    pub scenario: String,
    /// Seed of every random draw.
    pub seed: u64,
    /// Episodes: noise runs, basin samples (the case studies have a fixed number).
    pub episodes: usize,
    /// Standard deviation of the pixel noise.
    pub noise_px: PixelSigma,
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
    /// basin: largest initial rotation (deg).
    pub max_angle_deg: f64,
    /// basin: success once within these of the desired pose.
    pub goal_m: f64,
    /// basin: success once within this angle of the desired rotation (deg).
    pub goal_deg: f64,
    /// basin: a camera farther than this from the desired pose has diverged.
    pub divergence_m: f64,
}

impl StudyConfig {
    /// The defaults of a study kind (the paper's settings where it gives them).
    pub fn defaults(kind: StudyKind) -> StudyConfig {
        let (episodes, noise_px, iterations) = match kind {
            StudyKind::Noise => (50, ONE_PIXEL, NOISE_ITERATIONS),
            StudyKind::Basin => (2000, PixelSigma::ZERO, 1500),
            _ => (0, PixelSigma::ZERO, 3000),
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

    /// Checks the numbers (one-line messages naming the flag): each within bounds a study can
    /// use, so that a typo (`--runs 100000000`, `--radius 1e308`) is an error, not an endless run.
    pub fn validate(&self) -> Result<(), StudyError> {
        use geometry::Interval;
        let bad = |flag: &'static str, reason: String| Err(StudyError::Config { flag, reason });
        if self.methods.is_empty() {
            return bad("--methods", "no registered method to run".into());
        }
        let counts = [
            ("--average-frames", self.average_frames, MAX_AVERAGE_FRAMES),
            ("--iterations", self.iterations, MAX_ITERATIONS),
        ];
        for (flag, n, max) in counts {
            if !(1..=max).contains(&n) {
                return bad(flag, format!("must be 1 to {max} (got {n})"));
            }
        }
        let episodes_flag = match self.kind {
            StudyKind::Basin => "--samples",
            _ => "--runs",
        };
        if matches!(self.kind, StudyKind::Noise | StudyKind::Basin)
            && !(1..=MAX_EPISODES).contains(&self.episodes)
        {
            return bad(
                episodes_flag,
                format!("must be 1 to {MAX_EPISODES} (got {})", self.episodes),
            );
        }
        let bounded = [
            (
                "--twist-filter",
                self.twist_filter_s,
                Interval::non_negative(1e3),
            ),
            (
                "--radius",
                self.radius_m,
                Interval::positive(geometry::MAX_DISTANCE_M),
            ),
            ("--max-angle", self.max_angle_deg, Interval::positive(180.0)),
            (
                "--goal-m",
                self.goal_m,
                Interval::positive(geometry::MAX_DISTANCE_M),
            ),
            ("--goal-deg", self.goal_deg, Interval::positive(180.0)),
            ("--divergence-m", self.divergence_m, Interval::positive(1e6)),
        ];
        for (flag, x, interval) in bounded {
            if let Err(reason) = interval.check(x) {
                return bad(flag, reason);
            }
        }
        Ok(())
    }

    /// The options of one run of episode seed `seed`.
    pub fn run_options(&self, seed: u64) -> RunOptions {
        RunOptions::new(self.noise_px, seed)
            .with_noise_on_reference(!self.noise_current_only)
            .with_reference_frames(self.average_frames)
    }
}

/// Episodes of a study that no merged shard holds: the shard that should have run them (when
/// the shards agree on their count) and its array task (when they ran with `--shard slurm`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gap {
    /// The shard these episodes belong to.
    pub shard: Option<Shard>,
    /// The array task that runs that shard, e.g. `array task 3 of job 41`.
    pub task: Option<String>,
    /// The missing episodes, in order.
    pub episodes: Vec<usize>,
}

impl std::fmt::Display for Gap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.shard, &self.task) {
            (Some(s), Some(t)) => write!(f, "shard {s} ({t}): ")?,
            (Some(s), None) => write!(f, "shard {s}: ")?,
            _ => {}
        }
        let n = self.episodes.len();
        let list: Vec<String> = if n <= 6 {
            self.episodes.iter().map(usize::to_string).collect()
        } else {
            let e = &self.episodes;
            vec![
                e[0].to_string(),
                e[1].to_string(),
                e[2].to_string(),
                "…".into(),
                e[n - 1].to_string(),
            ]
        };
        let plural = if n == 1 { "" } else { "s" };
        write!(
            f,
            "episode{plural} {} ({n} episode{plural})",
            list.join(", ")
        )
    }
}

/// One line for a list of gaps: `missing shard 3/8 (array task 3 of job 41): episodes 2, 10,
/// …`, the first few gaps in full when there are many.
pub fn describe_gaps(gaps: &[Gap]) -> String {
    const LISTED: usize = 4;
    let parts: Vec<String> = gaps.iter().take(LISTED).map(Gap::to_string).collect();
    let mut line = match gaps {
        [_] => format!("missing {}", parts[0]),
        _ => {
            let episodes: usize = gaps.iter().map(|g| g.episodes.len()).sum();
            format!(
                "missing {} shards ({episodes} episodes): {}",
                gaps.len(),
                parts.join("; ")
            )
        }
    };
    if gaps.len() > LISTED {
        line.push_str(&format!("; and {} more", gaps.len() - LISTED));
    }
    line
}
