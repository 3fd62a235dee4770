//! `study noise`: Table 2 of the paper (§6.2.1). Every method runs the same number of
//! iterations from the same initial pose under Gaussian pixel noise, with its gains scaled so
//! that its initial input amplitude matches the trifocal law's; each run reports the final
//! errors eT = ‖t_f − t_d‖ (m), eR = ‖θu_f‖ (rad) and eI = (1/n) Σ ‖m_fi − m_di‖ (normalized
//! coordinates, eq. 2; also in pixels), and whether a point left the image.
//!
//! The "real points" variant of §6.2.1 (`trifocal-real-points`): the reference image m* is
//! captured (with the same noise) by a camera placed at F* instead of being transferred from the
//! initial and desired images by eq. (16).

use super::config::{StudyConfig, StudyError};
use super::controllers::wrap;
use super::episode::{Episode, EpisodeFile};
use super::report::{arm_names, fmt_num, StudyReport};
use super::runner::{episode_seed, run_arm, run_method};
use super::stats::MeanMedian;
use crate::measure::measure_reference;
use crate::{Belief, PixelSigma, RunOptions, Scenario, Session, Simulator};
use geometry::{Pose, Vec3};
use nalgebra::Rotation3;
use results::{Chart, Curve, StudyPage, Table};
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, Method, ReferenceView, SelectionRule, SetupError,
    TensorEstimation,
};
use std::collections::BTreeMap;

/// The arm of the real-points variant.
pub const REAL_POINTS: &str = "trifocal-real-points";

/// The arm of the trifocal law with the paper's estimator of T(t) (27 unknowns, eq. 3), run
/// beside the default when the scenario does not already ask for it: the paper's Table 2 was
/// measured with it.
pub const PAPER_ESTIMATOR: &str = "trifocal-eq3";

/// The arm of the paper's estimator with Algorithm 2 as the paper writes it (`[trifocal]
/// selection = "paper"`: the first admissible elements); [`PAPER_ESTIMATOR`] takes the
/// best-conditioned ones, this project's choice.
pub const PAPER_SELECTION: &str = "trifocal-eq3-paper-selection";

/// The paper's Table 2 (means of 50 runs, 1 px noise): eT (m), eR (rad), eI (normalized).
/// The paper's method stands beside the arms that run it: the paper's estimator of T(t), with
/// either selection of Algorithm 2 (`trifocal` runs this project's estimator, so the paper's row
/// is not its). Methods 3 and 4 are the SVD-based pose from the tensor (`tensor-pbvs`) and 2.5-D
/// visual servoing (`2.5d`).
pub const PAPER_TABLE_2: [(&str, [f64; 3]); 5] = [
    (PAPER_ESTIMATOR, [0.0255, 0.0488, 0.0333]),
    (PAPER_SELECTION, [0.0255, 0.0488, 0.0333]),
    ("tensor-pbvs", [0.0246, 0.0647, 0.0623]),
    ("2.5d", [0.0654, 0.0573, 0.0190]),
    (REAL_POINTS, [0.0252, 0.0379, 0.0227]),
];

/// The ‖[v; ω]‖ of a controller's first step on the exact initial image.
fn first_amplitude(controller: &mut dyn Controller, scenario: &Scenario) -> Result<f64, String> {
    let sim = Simulator::from_scenario(scenario);
    let views = sim.project();
    let points: Vec<Option<Vec3>> = views
        .iter()
        .map(|v| Some(scenario.camera.normalize(&v.pixel)))
        .collect();
    let depths: Vec<f64> = views.iter().map(|v| v.depth).collect();
    let m = Measurement {
        points: &points,
        depths: Some(&depths),
    };
    let step = controller
        .step(&m, scenario.servo.dt)
        .map_err(|e| e.to_string())?;
    let a = step.twist.to_vector6().norm();
    if a.is_finite() && a > 0.0 {
        Ok(a)
    } else {
        Err(format!("initial input amplitude {a}"))
    }
}

/// The gain factor of each arm: the trifocal law's initial amplitude over the arm's, both on
/// the noise-free images (so it is one constant per method, as a gain is).
pub fn gain_factors(
    config: &StudyConfig,
    scenario: &Scenario,
) -> Result<BTreeMap<String, f64>, StudyError> {
    let exact = Session::new(scenario, RunOptions::new(PixelSigma::ZERO, 0));
    let amplitude = |method: Method| -> Result<f64, String> {
        let mut c = exact.build_controller(method).map_err(|e| e.to_string())?;
        first_amplitude(c.as_mut(), scenario)
    };
    let reference = amplitude(Method::Trifocal).map_err(|e| StudyError::Setup {
        scenario: scenario.name.clone(),
        reason: format!(
            "the trifocal law, whose initial amplitude sets every method's gain, cannot start: {e}"
        ),
    })?;
    let mut factors = BTreeMap::new();
    for &m in &config.methods {
        // A method that cannot start on exact images keeps its gains (its runs will say why).
        // trifocal-fov is the trifocal law with its gains (its first twist is small by design:
        // it servoes to a goal just ahead on its path), so it keeps them too.
        let f = if m == Method::TrifocalFov {
            1.0
        } else {
            amplitude(m).map(|a| reference / a).unwrap_or(1.0)
        };
        factors.insert(m.name().to_string(), f);
    }
    if config.methods.contains(&Method::Trifocal) {
        factors.insert(REAL_POINTS.to_string(), 1.0);
    }
    Ok(factors)
}

/// F* in metres (dR*, dt* scaled back by ‖dti‖) and in the unit scale of Algorithm 1
/// (‖dti‖ = 1), from the true initial pose and the scenario's `[trifocal.reference]`.
fn reference_frame(scenario: &Scenario) -> Result<(Pose, Pose, Pose), SetupError> {
    let dmi = scenario.desired_from_initial;
    let scale = dmi.translation.norm();
    if scale < 1e-9 {
        return Err(SetupError::Degenerate {
            reason: "the real-points variant needs a start with translation (dti ≠ 0)".into(),
        });
    }
    let params = &scenario.methods.trifocal.reference;
    let dr_star = match params.dr_star_thetau_deg {
        Some(tu) => Rotation3::new(Vec3::new(tu[0], tu[1], tu[2]).map(f64::to_radians)),
        None => dmi.rotation,
    };
    let dt_star_unit = match params.dt_star {
        Some(t) => Vec3::new(t[0], t[1], t[2]),
        None => dmi.translation / scale * params.dt_star_factor,
    };
    Ok((
        Pose::new(dr_star, dt_star_unit * scale),
        Pose::new(dmi.rotation, dmi.translation / scale),
        Pose::new(dr_star, dt_star_unit),
    ))
}

/// The trifocal law on a reference image captured at F* (with noise drawn from `seed`, as
/// many frames averaged as for the initial and desired images).
pub fn real_points_controller(
    scenario: &Scenario,
    session: &Session,
    config: &StudyConfig,
    seed: u64,
) -> Result<Box<dyn Controller>, SetupError> {
    let (star_metric, initial_unit, star_unit) = reference_frame(scenario)?;
    let sim = Simulator::from_scenario(scenario);
    let mut views = Vec::new();
    sim.project_from(&star_metric, &mut views);
    if let Some(k) = views.iter().position(|v| !v.in_front) {
        return Err(SetupError::Degenerate {
            reason: format!("point {k} is behind the real reference camera at F*"),
        });
    }
    let opts = config.run_options(seed);
    let mut noise = opts.noise();
    let camera = session.belief().camera;
    let reference = measure_reference(&mut noise, &camera, &views, opts.reference_measurement());
    let images = session.reference();
    let view = ReferenceView::from_real_points(
        &images.initial,
        &images.desired,
        &reference,
        initial_unit,
        star_unit,
    )?;
    Ok(Box::new(AdaptiveTrifocalLaw::with_reference(
        view,
        &scenario.methods.trifocal,
    )?))
}

/// The noise study's set-up: the gain factors and what each arm's controller is told.
pub struct NoiseStudy<'a> {
    config: &'a StudyConfig,
    scenario: &'a Scenario,
    factors: BTreeMap<String, f64>,
    /// The scenario as the paper's estimator sees it, with each selection of Algorithm 2, by arm.
    paper_estimator: Option<[(&'static str, Belief); 2]>,
    truth: Belief,
}

impl<'a> NoiseStudy<'a> {
    /// The set-up of the noise study of `config` on `scenario` (its gain factors measured).
    pub fn new(config: &'a StudyConfig, scenario: &'a Scenario) -> Result<Self, StudyError> {
        let factors = gain_factors(config, scenario)?;
        // The paper's estimator, with either selection of Algorithm 2, under its own arm name.
        let paper_estimator = config.methods.contains(&Method::Trifocal).then(|| {
            [
                (PAPER_ESTIMATOR, SelectionRule::BestConditioned),
                (PAPER_SELECTION, SelectionRule::Paper),
            ]
            .map(|(arm, selection)| {
                let mut paper = Belief::of(scenario);
                paper.methods.trifocal.estimator = TensorEstimation::Linear;
                paper.methods.trifocal.selection = selection;
                (arm, paper)
            })
        });
        Ok(NoiseStudy {
            config,
            scenario,
            factors,
            paper_estimator,
            truth: Belief::of(scenario),
        })
    }

    /// What every episode file of the study records: the gain factors.
    pub fn shared(&self) -> BTreeMap<String, f64> {
        (self.factors.iter())
            .map(|(k, v)| (format!("gain_factor.{k}"), *v))
            .collect()
    }

    /// Episode `i`: every arm under the pixel noise of the episode's seed.
    pub fn episode(&self, i: usize) -> Episode {
        let (config, scenario) = (self.config, self.scenario);
        let tau = config.twist_filter_s;
        let seed = episode_seed(config.seed, i);
        let opts = config
            .run_options(seed)
            .with_fixed_iterations(config.iterations)
            .with_rows(false);
        let mut episode = Episode::new(i, &scenario.desired_from_initial, "");
        for &method in &config.methods {
            let factor = self.factors.get(method.name()).copied().unwrap_or(1.0);
            episode.outcomes.push(run_method(
                method,
                scenario,
                &self.truth,
                opts,
                factor,
                config,
                false,
            ));
        }
        for (arm, paper) in self.paper_estimator.iter().flatten() {
            // the trifocal method, told the paper's estimator, under its own arm name
            let factor = self
                .factors
                .get(Method::Trifocal.name())
                .copied()
                .unwrap_or(1.0);
            let mut outcome = run_method(
                Method::Trifocal,
                scenario,
                paper,
                opts,
                factor,
                config,
                false,
            );
            outcome.arm = (*arm).into();
            episode.outcomes.push(outcome);
        }
        if config.methods.contains(&Method::Trifocal) {
            let session = Session::new(scenario, opts);
            // Its own noise stream for the image at F* (the others are those of `seed`).
            let star_seed = seed ^ 0x005e_ed0f_f57a_u64;
            episode
                .outcomes
                .push(run_arm(REAL_POINTS, scenario, session, false, |s| {
                    real_points_controller(scenario, s, config, star_seed)
                        .map(|c| wrap(c, 1.0, tau))
                        .map_err(|e| e.to_string())
                }));
        }
        episode
    }
}

/// Which start pose the runs used (Table 2's is not given in the paper).
fn start_note(file: &EpisodeFile) -> String {
    match file.episodes.first() {
        Some(e) => {
            let t = e.initial_t;
            let tu = e.initial_thetau.map(f64::to_degrees);
            format!(
                "start pose: {}'s [initial], t = [{}, {}, {}] m, θu = [{:.1}, {:.1}, {:.1}]° (the paper does not give Table 2's; study-motion, the default, was chosen after seeing results: see the README)",
                file.config.scenario, t[0], t[1], t[2], tu[0], tu[1], tu[2]
            )
        }
        None => format!("start pose: {}'s [initial]", file.config.scenario),
    }
}

/// Table 2 from the episodes.
pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let config = &file.config;
    let mut methods = BTreeMap::new();
    let mut rows = Vec::new();
    let mut figures: Vec<Chart> = ["e_t_m", "e_r_rad", "e_i"]
        .iter()
        .map(|what| Chart {
            name: format!("noise-{}", what.replace('_', "-")),
            title: format!("Distribution of the final {what} over the runs"),
            x_label: what.to_string(),
            y_label: "fraction of runs at or below".into(),
            curves: Vec::new(),
            markers: false,
        })
        .collect();
    for arm in arm_names(file) {
        let outcomes: Vec<_> = file
            .episodes
            .iter()
            .flat_map(|e| e.outcomes.iter().filter(|o| o.arm == arm))
            .collect();
        // A run that lost a point stopped where the point left: its errors measure the loss,
        // not the accuracy, so the statistics are over the runs that kept every point.
        let kept: Vec<_> = outcomes
            .iter()
            .filter(|o| !o.lost_point && o.setup_error.is_none())
            .collect();
        let stat = |f: &dyn Fn(&super::Outcome) -> f64| MeanMedian::of(kept.iter().map(|o| f(o)));
        let e_t = stat(&|o| o.e_t_m);
        let e_r = stat(&|o| o.e_r_rad);
        let e_i = stat(&|o| o.e_i);
        let e_i_px = stat(&|o| o.e_i_px);
        let lost = outcomes.iter().filter(|o| o.lost_point).count();
        let setup_failed = outcomes.iter().filter(|o| o.setup_error.is_some()).count();
        let factor = file
            .shared
            .get(&format!("gain_factor.{arm}"))
            .copied()
            .unwrap_or(1.0);
        let paper = PAPER_TABLE_2
            .iter()
            .find(|(n, _)| *n == arm)
            .map(|(_, v)| *v);
        methods.insert(
            arm.clone(),
            serde_json::json!({
                "e_t_m": e_t,
                "e_r_rad": e_r,
                "e_i": e_i,
                "e_i_px": e_i_px,
                "runs": outcomes.len(),
                "runs_lost_point": lost,
                "runs_kept_every_point": kept.len(),
                "runs_setup_failed": setup_failed,
                "gain_factor": factor,
                "paper_table_2": paper.map(|p| serde_json::json!({"e_t_m": p[0], "e_r_rad": p[1], "e_i": p[2]})),
            }),
        );
        let mm = |m: MeanMedian| format!("{} ({})", fmt_num(m.mean), fmt_num(m.median));
        let vs_paper = match paper {
            Some(p) => format!(
                "{} / {} / {} (×{} / ×{} / ×{})",
                p[0],
                p[1],
                p[2],
                fmt_num(e_t.mean / p[0]),
                fmt_num(e_r.mean / p[1]),
                fmt_num(e_i.mean / p[2])
            ),
            None => "—".into(),
        };
        rows.push(vec![
            arm.clone(),
            outcomes.len().to_string(),
            lost.to_string(),
            mm(e_t),
            mm(e_r),
            mm(e_i),
            mm(e_i_px),
            fmt_num(factor),
            vs_paper,
        ]);
        let values: [Vec<f64>; 3] = [
            kept.iter().map(|o| o.e_t_m).collect(),
            kept.iter().map(|o| o.e_r_rad).collect(),
            kept.iter().map(|o| o.e_i).collect(),
        ];
        for (fig, mut v) in figures.iter_mut().zip(values) {
            v.retain(|x| x.is_finite());
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            fig.curves.push(Curve {
                name: arm.clone(),
                points: v
                    .iter()
                    .enumerate()
                    .map(|(k, &x)| (x, (k + 1) as f64 / n))
                    .collect(),
            });
        }
    }
    let mut notes = vec![
        format!(
            "{} runs per method of {} iterations (dt = the scenario's), pixel noise σ = {} px on {}",
            config.episodes,
            config.iterations,
            config.noise_px,
            if config.noise_current_only {
                "the current images only"
            } else {
                "the initial, desired and current images"
            }
        ),
        "gain factor: every twist of a method is multiplied by it so that its initial ‖[v; ω]‖ on the exact images equals the trifocal law's (§6.2.1: \"the initial input amplitude of these three methods is similar\")".into(),
        "errors: mean (median) over the runs that kept every point in the image (a run stops when a point leaves)".into(),
        "eT = ‖t_f − t_d‖ (m), eR = ‖θu_f‖ (rad), eI = mean ‖m_f − m_d‖ in normalized coordinates (pixels / focal length); the paper's Table 2 gives means in the same units (its eR, like eT, is of the order of the noise's effect on a pose: radians)".into(),
        format!("{REAL_POINTS}: the reference image captured by a camera at the true F* (dR* = dRi, dt* = dt_star_factor · dti, metric), with the same noise, instead of transferred by eq. 16; it runs the scenario's estimator of T(t) (by default this project's, not the paper's)"),
        format!("{PAPER_ESTIMATOR}: the trifocal law with the paper's linear estimate of T(t) (eq. 3, 27 unknowns; [trifocal] estimator = \"linear\"), the one the paper's Table 2 measures, and Algorithm 2 choosing the best-conditioned elements (this project's choice); {PAPER_SELECTION}: the same with Algorithm 2 as the paper writes it (the first admissible elements; selection = \"paper\")"),
        "trifocal: the paper's law (eq. 34–36) with the scenario's estimator of T(t), by default this project's addition (constrained: the maximum-likelihood pose of the current camera, eq. 1 of it), not the paper's estimator; the paper's row of Table 2 stands beside the arms that run the paper's estimator".into(),
        start_note(file),
    ];
    if config.average_frames > 1 {
        notes.push(format!(
            "accuracy option: the initial and desired images are the average of {} noisy frames (their noise σ/√{})",
            config.average_frames, config.average_frames
        ));
    }
    if config.twist_filter_s > 0.0 {
        notes.push(format!(
            "accuracy option: first-order low-pass of time constant {} s on every commanded twist",
            config.twist_filter_s
        ));
    }
    StudyReport::new(
        config,
        methods,
        StudyPage {
            title: format!("Noise study (Table 2 of the paper) on {}", config.scenario),
            tables: vec![Table::new(
                "Final errors, mean (median) over the runs",
                &[
                    "method",
                    "runs",
                    "lost a point",
                    "eT (m)",
                    "eR (rad)",
                    "eI (normalized)",
                    "eI (px)",
                    "gain factor",
                    "paper eT / eR / eI (ours ÷ paper)",
                ],
                rows,
            )],
            notes,
            charts: figures,
        },
    )
}
