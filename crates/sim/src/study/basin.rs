//! `study basin`: the convergence domain that §5.2's "almost global asymptotic stability" claim
//! is about, measured. N initial poses are sampled around the desired pose (translation of
//! uniform length up to a radius in a uniform direction; rotation of uniform angle up to a
//! maximum about a uniform axis), keeping only those whose initial image holds every point, and
//! every method is run from each. A run succeeds when the camera reaches the goal ball around
//! the desired pose (every law is locally stable there) with no point lost and no divergence.

use super::config::StudyConfig;
use super::episode::{Episode, EpisodeFile, Outcome};
use super::report::{arm_names, fmt_num, StudyReport};
use super::runner::{episode_rng, episode_seed, run_method};
use super::stats::BinRate;
use crate::{Belief, Scenario, Simulator};
use geometry::{Pose, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use results::{Chart, Curve, StudyPage, Table};
use std::collections::BTreeMap;

/// Width of the rotation-angle bins (degrees), up to 180.
pub const ANGLE_BIN_DEG: f64 = 15.0;
/// Number of translation-distance bins over [0, radius].
pub const DISTANCE_BINS: usize = 5;
/// Draws per sample before giving up on finding a pose that sees every point.
pub const MAX_DRAWS: usize = 100_000;

fn unit_vector(rng: &mut ChaCha8Rng) -> Vec3 {
    loop {
        let v = Vec3::new(
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        );
        let n = v.norm();
        if n > 1e-9 {
            return v / n;
        }
    }
}

/// Sample `index`: the first pose drawn from its own stream whose image holds every point
/// (None after [`MAX_DRAWS`] draws).
pub fn sample_pose(config: &StudyConfig, scenario: &Scenario, index: usize) -> Option<Pose> {
    let mut rng = episode_rng(config.seed, index);
    let mut sim = Simulator::from_scenario(scenario);
    let mut views = Vec::with_capacity(sim.points.len());
    for _ in 0..MAX_DRAWS {
        let distance = config.radius_m * rng.random::<f64>();
        let t = unit_vector(&mut rng) * distance;
        let angle = config.max_angle_deg.to_radians() * rng.random::<f64>();
        let axis = unit_vector(&mut rng);
        let pose = Pose::from_thetau(t, axis * angle);
        sim.desired_from_current = pose;
        sim.project_into(&mut views);
        if views.iter().all(|v| v.in_image) {
            return Some(pose);
        }
    }
    None
}

/// Episode `i` of the basin study: a sampled start pose, every method from it.
pub fn episode(config: &StudyConfig, scenario: &Scenario, i: usize) -> Episode {
    let Some(pose) = sample_pose(config, scenario, i) else {
        let mut e = Episode::new(i, &Pose::identity(), "no visible pose found");
        for m in &config.methods {
            e.outcomes.push(Outcome::setup_failed(
                m.name(),
                format!("no initial pose seeing every point in {MAX_DRAWS} draws"),
            ));
        }
        return e;
    };
    let mut case = scenario.clone();
    case.desired_from_initial = pose;
    case.servo.max_iterations = config.iterations;
    let opts = config
        .run_options(episode_seed(config.seed ^ 0xba51_u64, i))
        .with_rows(false)
        .with_goal_tolerance(config.goal_m, config.goal_deg.to_radians())
        .with_divergence_distance(config.divergence_m);
    let belief = Belief::of(&case);
    let mut episode = Episode::new(i, &pose, "");
    for &method in &config.methods {
        episode
            .outcomes
            .push(run_method(method, &case, &belief, opts, 1.0, config, false));
    }
    episode
}

fn angle_deg(e: &Episode) -> f64 {
    Vec3::from(e.initial_thetau).norm().to_degrees()
}

fn distance_m(e: &Episode) -> f64 {
    Vec3::from(e.initial_t).norm()
}

/// Success rates in bins of `key` (bins [edges[k], edges[k+1]), the last one closed).
fn binned(
    episodes: &[&Episode],
    arm: &str,
    edges: &[f64],
    key: impl Fn(&Episode) -> f64,
) -> Vec<BinRate> {
    let last = edges.len() - 2;
    (0..=last)
        .map(|k| {
            let (lo, hi) = (edges[k], edges[k + 1]);
            let mut trials = 0;
            let mut successes = 0;
            for e in episodes {
                let x = key(e);
                if x >= lo && (x < hi || (k == last && x <= hi)) {
                    if let Some(o) = e.outcomes.iter().find(|o| o.arm == arm) {
                        trials += 1;
                        successes += usize::from(o.success());
                    }
                }
            }
            BinRate::new(lo, hi, trials, successes)
        })
        .collect()
}

/// Success rates per method, per angle bin and per distance bin.
pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let config = &file.config;
    let sampled: Vec<&Episode> = file.episodes.iter().filter(|e| e.case.is_empty()).collect();
    let unsampled = file.episodes.len() - sampled.len();
    let n_angle_bins = (config.max_angle_deg / ANGLE_BIN_DEG).ceil().max(1.0) as usize;
    let angle_edges: Vec<f64> = (0..=n_angle_bins)
        .map(|k| (k as f64 * ANGLE_BIN_DEG).min(180.0))
        .collect();
    let distance_edges: Vec<f64> = (0..=DISTANCE_BINS)
        .map(|k| config.radius_m * k as f64 / DISTANCE_BINS as f64)
        .collect();
    let mut methods = BTreeMap::new();
    let mut summary_rows = Vec::new();
    let mut angle_rows = Vec::new();
    let mut distance_rows = Vec::new();
    let mut angle_fig = Chart {
        name: "basin-by-angle".into(),
        title: "Success rate against the initial rotation angle".into(),
        x_label: "initial rotation angle (deg, bin centre)".into(),
        y_label: "success rate".into(),
        curves: Vec::new(),
        markers: true,
    };
    let mut distance_fig = Chart {
        name: "basin-by-distance".into(),
        title: "Success rate against the initial translation distance".into(),
        x_label: "initial distance (m, bin centre)".into(),
        y_label: "success rate".into(),
        curves: Vec::new(),
        markers: true,
    };
    for arm in arm_names(file) {
        let outcomes: Vec<&Outcome> = sampled
            .iter()
            .flat_map(|e| e.outcomes.iter().filter(|o| o.arm == arm))
            .collect();
        let trials = outcomes.len();
        let count = |f: &dyn Fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count();
        let successes = count(&|o| o.success());
        let lost = count(&|o| o.setup_error.is_none() && o.lost_point);
        let diverged = count(&|o| o.setup_error.is_none() && !o.lost_point && o.diverged);
        let setup_failed = count(&|o| o.setup_error.is_some());
        let not_converged = trials - successes - lost - diverged - setup_failed;
        let by_angle = binned(&sampled, &arm, &angle_edges, angle_deg);
        let by_distance = binned(&sampled, &arm, &distance_edges, distance_m);
        let rate = if trials == 0 {
            f64::NAN
        } else {
            successes as f64 / trials as f64
        };
        let mean_iterations = {
            let it: Vec<usize> = outcomes
                .iter()
                .filter(|o| o.success())
                .map(|o| o.iterations)
                .collect();
            if it.is_empty() {
                f64::NAN
            } else {
                it.iter().sum::<usize>() as f64 / it.len() as f64
            }
        };
        methods.insert(
            arm.clone(),
            serde_json::json!({
                "success_rate": rate,
                "trials": trials,
                "successes": successes,
                "failures": {
                    "lost_point": lost,
                    "diverged": diverged,
                    "not_converged": not_converged,
                    "setup_failed": setup_failed,
                },
                "mean_iterations_of_successes": mean_iterations,
                "by_angle_deg": by_angle,
                "by_distance_m": by_distance,
            }),
        );
        summary_rows.push(vec![
            arm.clone(),
            trials.to_string(),
            fmt_num(rate),
            lost.to_string(),
            diverged.to_string(),
            not_converged.to_string(),
            setup_failed.to_string(),
            fmt_num(mean_iterations),
        ]);
        let cell = |b: &BinRate| {
            if b.trials == 0 {
                "—".to_string()
            } else {
                format!("{} ({})", fmt_num(b.rate), b.trials)
            }
        };
        angle_rows.push(
            std::iter::once(arm.clone())
                .chain(by_angle.iter().map(cell))
                .collect(),
        );
        distance_rows.push(
            std::iter::once(arm.clone())
                .chain(by_distance.iter().map(cell))
                .collect(),
        );
        let points = |bins: &[BinRate]| {
            bins.iter()
                .filter(|b| b.trials > 0)
                .map(|b| (0.5 * (b.lo + b.hi), b.rate))
                .collect()
        };
        angle_fig.curves.push(Curve {
            name: arm.clone(),
            points: points(&by_angle),
        });
        distance_fig.curves.push(Curve {
            name: arm.clone(),
            points: points(&by_distance),
        });
    }
    let bin_columns = |edges: &[f64], unit: &str, decimals: usize| -> Vec<String> {
        std::iter::once("method".to_string())
            .chain(
                edges
                    .windows(2)
                    .map(|w| format!("{:.decimals$}–{:.decimals$} {unit}", w[0], w[1])),
            )
            .collect()
    };
    let mut notes = vec![
        format!(
            "{} samples: translation of uniform length in [0, {}] m in a uniform direction, rotation of uniform angle in [0, {}]° about a uniform axis, kept when the initial image holds every point (rejection sampling: the kept angles are those from which the scene is visible)",
            config.episodes, config.radius_m, config.max_angle_deg
        ),
        format!(
            "success: within {} m and {}° of the desired pose within {} iterations, no point lost (the run stops when one leaves the image), the camera never farther than {} m (diverged); cells are rate (trials)",
            config.goal_m, config.goal_deg, config.iterations, config.divergence_m
        ),
    ];
    if config.noise_px.px() > 0.0 {
        notes.push(format!("pixel noise σ = {} px", config.noise_px));
    }
    if unsampled > 0 {
        notes.push(format!(
            "{unsampled} samples found no pose seeing every point and are left out"
        ));
    }
    StudyReport::new(
        config,
        methods,
        StudyPage {
            title: format!("Convergence domain (basin) around {}", config.scenario),
            tables: vec![
                Table::new(
                    "Success rate and failure causes",
                    &[
                        "method",
                        "trials",
                        "success rate",
                        "lost a point",
                        "diverged",
                        "not converged",
                        "setup failed",
                        "mean iterations (successes)",
                    ],
                    summary_rows,
                ),
                Table {
                    title: "Success rate by initial rotation angle".into(),
                    columns: bin_columns(&angle_edges, "°", 0),
                    rows: angle_rows,
                },
                Table {
                    title: "Success rate by initial translation distance".into(),
                    columns: bin_columns(&distance_edges, "m", 2),
                    rows: distance_rows,
                },
            ],
            notes,
            charts: vec![angle_fig, distance_fig],
        },
    )
}
