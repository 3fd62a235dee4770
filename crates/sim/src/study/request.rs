//! A study as a front end asks for it (the flags of `trifocal-servo study KIND`, the keywords of
//! the Python module's `study`), turned into the [`StudyConfig`] that fixes its numbers, with the
//! one-line errors of bad settings; and each kind's default methods and scenario.

use crate::{
    default_study_scenario, PixelSigma, Scenario, ScenarioError, StudyConfig, StudyError, StudyKind,
};
use servo::Method;
use std::path::Path;

/// The settings of a study before validation; None is the kind's default.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRequest {
    /// Method names (default: [`StudyKind::default_methods`]).
    pub methods: Option<Vec<String>>,
    /// Seed of every random draw.
    pub seed: u64,
    /// noise: number of runs.
    pub runs: Option<usize>,
    /// basin: number of sampled initial poses.
    pub samples: Option<usize>,
    /// Standard deviation of the pixel noise (noise: 1 px; others: 0).
    pub noise_px: Option<f64>,
    /// Noise on the current images only.
    pub noise_current_only: bool,
    /// Frames of the static initial and desired views averaged.
    pub average_frames: usize,
    /// Time constant of the low-pass on the twist (s; 0 = off).
    pub twist_filter_s: f64,
    /// Iterations of each run (noise: exactly; others: at most).
    pub iterations: Option<usize>,
    /// basin: largest initial translation (m).
    pub radius_m: f64,
    /// basin: largest initial rotation angle (deg).
    pub max_angle_deg: f64,
    /// basin: success once within this distance of the desired pose (m).
    pub goal_m: f64,
    /// basin: success once within this angle of the desired pose (deg).
    pub goal_deg: f64,
    /// basin: a camera farther than this from the desired pose has diverged (m).
    pub divergence_m: f64,
}

impl Default for StudyRequest {
    fn default() -> Self {
        let c = StudyConfig::defaults(StudyKind::Basin);
        StudyRequest {
            methods: None,
            seed: c.seed,
            runs: None,
            samples: None,
            noise_px: None,
            noise_current_only: c.noise_current_only,
            average_frames: c.average_frames,
            twist_filter_s: c.twist_filter_s,
            iterations: None,
            radius_m: c.radius_m,
            max_angle_deg: c.max_angle_deg,
            goal_m: c.goal_m,
            goal_deg: c.goal_deg,
            divergence_m: c.divergence_m,
        }
    }
}

impl StudyKind {
    /// The methods a study of this kind compares when none is named.
    pub fn default_methods(self) -> Vec<&'static str> {
        match self {
            StudyKind::Equilibrium => vec!["trifocal", "all-tensor"],
            StudyKind::CoarsePose => vec!["trifocal"],
            StudyKind::CoarseCalibration => vec!["trifocal", "2.5d"],
            StudyKind::Noise | StudyKind::Basin => Method::ALL.iter().map(|m| m.name()).collect(),
        }
    }

    /// The base scenario: `arg` (a file or a built-in name), else the kind's default (the shipped
    /// study-motion case for the noise and coarse studies, general-motion for the others).
    pub fn scenario(self, arg: Option<&Path>) -> Result<Scenario, ScenarioError> {
        match arg {
            Some(path) => Scenario::from_path_or_builtin(path),
            None if matches!(
                self,
                StudyKind::Noise | StudyKind::CoarsePose | StudyKind::CoarseCalibration
            ) =>
            {
                default_study_scenario()
            }
            None => Scenario::default_builtin(),
        }
    }
}

impl StudyRequest {
    /// The configuration of a study of `kind` on `scenario` (not yet validated: see
    /// [`StudyConfig::validate`]); a setting that does not apply to the kind is an error.
    pub fn config(&self, kind: StudyKind, scenario: &Scenario) -> Result<StudyConfig, StudyError> {
        let bad = |flag: &'static str, reason: String| StudyError::Config { flag, reason };
        let mut c = StudyConfig::defaults(kind);
        c.scenario = scenario.name.clone();
        let (methods, missing) = match &self.methods {
            Some(names) => {
                let mut methods = Vec::new();
                for name in names {
                    let m = Method::from_name(name.trim())
                        .map_err(|e| bad("--methods", e.to_string()))?;
                    if !methods.contains(&m) {
                        methods.push(m);
                    }
                }
                (methods, Vec::new())
            }
            None => {
                let mut methods = Vec::new();
                let mut missing = Vec::new();
                for name in kind.default_methods() {
                    match Method::from_name(name) {
                        Ok(m) => methods.push(m),
                        Err(_) => missing.push(name.to_string()),
                    }
                }
                (methods, missing)
            }
        };
        c.methods = methods;
        c.missing_methods = missing;
        c.seed = self.seed;
        match kind {
            StudyKind::Noise => {
                if self.samples.is_some() {
                    return Err(bad("--samples", "the noise study takes --runs".into()));
                }
                c.episodes = self.runs.unwrap_or(c.episodes);
            }
            StudyKind::Basin => {
                if self.runs.is_some() {
                    return Err(bad("--runs", "the basin study takes --samples".into()));
                }
                c.episodes = self.samples.unwrap_or(c.episodes);
            }
            _ => {
                if self.runs.is_some() || self.samples.is_some() {
                    return Err(bad(
                        "--runs/--samples",
                        format!("the {kind} study has fixed cases"),
                    ));
                }
            }
        }
        if let Some(px) = self.noise_px {
            c.noise_px = PixelSigma::new(px).map_err(|e| bad("--noise-px", e.to_string()))?;
        }
        c.noise_current_only = self.noise_current_only;
        c.average_frames = self.average_frames;
        c.twist_filter_s = self.twist_filter_s;
        c.iterations = self.iterations.unwrap_or(c.iterations);
        c.radius_m = self.radius_m;
        c.max_angle_deg = self.max_angle_deg;
        c.goal_m = self.goal_m;
        c.goal_deg = self.goal_deg;
        c.divergence_m = self.divergence_m;
        Ok(c)
    }
}
