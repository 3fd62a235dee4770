//! What the case studies (equilibrium, coarse pose, coarse calibration) share: a few fixed
//! cases, each run by every arm with its trajectory kept, paths compared and plotted.

use super::config::{Shard, StudyConfig};
use super::episode::{Episode, EpisodeFile, Outcome};
use super::report::arm_names;
use super::runner::{episode_seed, run_episodes, run_method};
use crate::{Belief, Scenario};
use geometry::Vec3;
use results::{Chart, Curve};
use std::collections::BTreeMap;

/// One case: the true set-up (simulated) and what the controller is told.
pub struct CaseSpec {
    pub label: &'static str,
    /// The simulated set-up (true camera, initial pose).
    pub scenario: Scenario,
    /// What the controller is told (camera, method parameters); usually the truth.
    pub belief: Belief,
}

impl CaseSpec {
    /// The case where the controller knows the truth.
    pub fn truth(label: &'static str, scenario: &Scenario) -> CaseSpec {
        CaseSpec {
            label,
            scenario: scenario.clone(),
            belief: Belief::of(scenario),
        }
    }

    /// The same simulated set-up, the controller told `belief` instead.
    pub fn believing(mut self, belief: Belief) -> CaseSpec {
        self.belief = belief;
        self
    }

    /// The cases of a robustness study: `labels[0]` where the controller knows the truth,
    /// `labels[1]` the same set-up with the controller told `belief`.
    pub fn truth_and(labels: [&'static str; 2], scenario: &Scenario, belief: Belief) -> Vec<Self> {
        vec![
            CaseSpec::truth(labels[0], scenario),
            CaseSpec::truth(labels[1], scenario).believing(belief),
        ]
    }
}

/// Runs every case with every method of `config` (noise-free unless `--noise-px`), keeping
/// the trajectories.
pub fn run_cases(
    config: &StudyConfig,
    cases: &[CaseSpec],
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> EpisodeFile {
    let episodes = run_episodes(cases.len(), shard, progress, |i| {
        let case = &cases[i];
        let mut scenario = case.scenario.clone();
        scenario.servo.max_iterations = config.iterations;
        let opts = config.run_options(episode_seed(config.seed, i));
        let mut episode = Episode::new(i, &scenario.desired_from_initial, case.label);
        for &method in &config.methods {
            episode.outcomes.push(run_method(
                method,
                &scenario,
                &case.belief,
                opts,
                1.0,
                config,
                true,
            ));
        }
        episode
    });
    EpisodeFile::new(config, shard, cases.len(), BTreeMap::new(), episodes)
}

/// The outcome of `arm` in the episode labelled `case`.
pub fn outcome<'a>(file: &'a EpisodeFile, case: &str, arm: &str) -> Option<&'a Outcome> {
    file.episodes
        .iter()
        .find(|e| e.case == case)
        .and_then(|e| e.outcomes.iter().find(|o| o.arm == arm))
}

/// Distance from `p` to the segment [a, b].
fn segment_distance(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// How far the camera path `path` strays from `reference`: the mean and the largest distance
/// of its points to the reference polyline (m). NaN when either path is empty.
pub fn path_deviation(path: &[[f64; 3]], reference: &[[f64; 3]]) -> (f64, f64) {
    if path.is_empty() || reference.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let reference: Vec<Vec3> = reference.iter().map(|&p| Vec3::from(p)).collect();
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for p in path {
        let p = Vec3::from(*p);
        let d = if reference.len() == 1 {
            (p - reference[0]).norm()
        } else {
            reference
                .windows(2)
                .map(|w| segment_distance(&p, &w[0], &w[1]))
                .fold(f64::INFINITY, f64::min)
        };
        sum += d;
        max = max.max(d);
    }
    (sum / path.len() as f64, max)
}

/// At most this many points per plotted curve (the paths are decimated evenly).
const MAX_PLOT_POINTS: usize = 400;

fn decimated<T: Copy>(v: &[T]) -> Vec<T> {
    let step = v.len().div_ceil(MAX_PLOT_POINTS).max(1);
    let mut out: Vec<T> = v.iter().step_by(step).copied().collect();
    if let Some(&last) = v.last() {
        if v.len() > 1 && (v.len() - 1) % step != 0 {
            out.push(last);
        }
    }
    out
}

/// Every case's outcome of every arm: (episode, arm, outcome), the episodes in order and, in
/// each, the arms in first-seen order.
fn case_outcomes(file: &EpisodeFile) -> impl Iterator<Item = (&Episode, String, &Outcome)> {
    let arms = arm_names(file);
    file.episodes.iter().flat_map(move |e| {
        arms.clone().into_iter().filter_map(move |arm| {
            let o = e.outcomes.iter().find(|o| o.arm == arm)?;
            Some((e, arm, o))
        })
    })
}

/// Figures of every (case, arm): the camera path projected on the x–y and x–z planes of Fd,
/// and the rotation angle and ‖e‖ against time.
pub fn case_figures(file: &EpisodeFile, prefix: &str) -> Vec<Chart> {
    let chart = |what: &str, title: &str, x_label: &str, y_label: &str| {
        Chart::lines(format!("{prefix}-{what}"), title, x_label, y_label)
    };
    let mut xy = chart("path-xy", "Camera path in Fd (x–y)", "x (m)", "y (m)");
    let mut xz = chart("path-xz", "Camera path in Fd (x–z)", "x (m)", "z (m)");
    let mut angle = chart(
        "rotation",
        "Rotation error ‖θu‖ against time",
        "time (s)",
        "‖θu‖ (deg)",
    );
    let mut error = chart(
        "error",
        "log10 of the law's task error ‖e‖ against time",
        "time (s)",
        "log10 ‖e‖",
    );
    for (e, arm, o) in case_outcomes(file) {
        if o.path.is_empty() {
            continue;
        }
        let name = format!("{arm} ({})", e.case);
        let path = decimated(&o.path);
        let series = decimated(&o.series);
        xy.curves.push(Curve {
            name: name.clone(),
            points: path.iter().map(|p| (p[0], p[1])).collect(),
        });
        xz.curves.push(Curve {
            name: name.clone(),
            points: path.iter().map(|p| (p[0], p[2])).collect(),
        });
        angle.curves.push(Curve {
            name: name.clone(),
            points: series.iter().map(|s| (s[0], s[2])).collect(),
        });
        error.curves.push(Curve {
            name,
            points: series
                .iter()
                .filter(|s| s[1] > 0.0)
                .map(|s| (s[0], s[1].log10()))
                .collect(),
        });
    }
    vec![xy, xz, angle, error]
}

/// Figures 12–13 of the paper for every (case, arm): the image trajectory of the points
/// (pixels, v downwards as in an image) and the control inputs against time.
pub fn image_and_input_figures(file: &EpisodeFile, prefix: &str) -> Vec<Chart> {
    let mut figures = Vec::new();
    for (e, arm, o) in case_outcomes(file) {
        if o.twists.is_empty() {
            continue;
        }
        let stem = format!("{prefix}-{}-{arm}", e.case);
        let title = format!("Image trajectories, {arm} ({})", e.case);
        let mut image = Chart::lines(format!("{stem}-image"), &title, "u (px)", "−v (px)");
        image.curves = (o.image.iter().enumerate())
            .map(|(k, track)| Curve {
                name: format!("point {k}"),
                points: decimated(track)
                    .into_iter()
                    .flatten()
                    .map(|p| (p[0], -p[1]))
                    .collect(),
            })
            .collect();
        figures.push(image);
        let times: Vec<f64> = o.series.iter().map(|s| s[0]).collect();
        let names = [
            "vx (m/s)",
            "vy (m/s)",
            "vz (m/s)",
            "ωx (rad/s)",
            "ωy (rad/s)",
            "ωz (rad/s)",
        ];
        let title = format!("Control inputs, {arm} ({})", e.case);
        let mut inputs = Chart::lines(format!("{stem}-inputs"), &title, "time (s)", "twist");
        inputs.curves = (names.iter().enumerate())
            .map(|(j, name)| Curve {
                name: name.to_string(),
                points: decimated(
                    &times
                        .iter()
                        .zip(&o.twists)
                        .map(|(&t, w)| (t, w[j]))
                        .collect::<Vec<_>>(),
                ),
            })
            .collect();
        figures.push(inputs);
    }
    figures
}

/// An arm's outcomes in two cases and how far the second path strays from the first (mean,
/// max; m).
pub type Pair<'a> = (String, &'a Outcome, &'a Outcome, (f64, f64));

/// For every arm that ran both cases: its [`Pair`], and `study.json`'s per-arm objects
/// `{a: …, b: …, path_deviation_*}`.
pub fn paired<'a>(
    file: &'a EpisodeFile,
    [a, b]: [&str; 2],
) -> (BTreeMap<String, serde_json::Value>, Vec<Pair<'a>>) {
    let mut methods = BTreeMap::new();
    let pairs = arm_names(file)
        .into_iter()
        .filter_map(|arm| {
            let (oa, ob) = (outcome(file, a, &arm)?, outcome(file, b, &arm)?);
            let dev = path_deviation(&ob.path, &oa.path);
            let json = serde_json::json!({
                a: outcome_json(oa),
                b: outcome_json(ob),
                "path_deviation_mean_m": dev.0,
                "path_deviation_max_m": dev.1,
            });
            methods.insert(arm.clone(), json);
            Some((arm, oa, ob, dev))
        })
        .collect();
    (methods, pairs)
}

/// The JSON summary of one outcome (final pose error as vectors, convergence).
pub fn outcome_json(o: &Outcome) -> serde_json::Value {
    serde_json::json!({
        "converged": o.converged,
        "lost_point": o.lost_point,
        "setup_error": o.setup_error,
        "failure": o.failure,
        "iterations": o.iterations,
        "e_t_m": o.e_t_m,
        "e_r_rad": o.e_r_rad,
        "e_i_px": o.e_i_px,
        "final_t_m": o.final_t,
        "final_thetau_deg": o.final_thetau.map(f64::to_degrees),
        "path_length_m": o.path_length_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviation_of_a_path_from_itself_and_from_a_shifted_copy() {
        let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        assert_eq!(path_deviation(&a, &a), (0.0, 0.0));
        let b: Vec<[f64; 3]> = a.iter().map(|p| [p[0], p[1], p[2] + 0.1]).collect();
        let (mean, max) = path_deviation(&b, &a);
        assert!((mean - 0.1).abs() < 1e-12 && (max - 0.1).abs() < 1e-12);
        // A point beside the middle of a segment is measured to the segment, not to its ends.
        let (_, max) = path_deviation(&[[0.5, 0.2, 0.0]], &a);
        assert!((max - 0.2).abs() < 1e-12);
        assert!(path_deviation(&[], &a).0.is_nan());
    }

    #[test]
    fn decimation_keeps_the_ends() {
        let v: Vec<usize> = (0..1001).collect();
        let d = decimated(&v);
        assert!(d.len() <= MAX_PLOT_POINTS + 1);
        assert_eq!((d[0], *d.last().unwrap()), (0, 1000));
    }
}
