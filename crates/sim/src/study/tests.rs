use super::noise;
use super::report::fmt_num;
use super::runner::episode_seed;
use super::*;
use crate::{PixelSigma, RunOptions, Session};
use geometry::{Pose, Vec3};
use servo::Method;

fn small(kind: StudyKind) -> StudyConfig {
    let mut c = StudyConfig::defaults(kind);
    c.methods = vec![Method::Trifocal];
    c.scenario = "study-motion".into();
    c.iterations = 120;
    c.episodes = match kind {
        StudyKind::Noise => 4,
        StudyKind::Basin => 6,
        _ => 0,
    };
    c
}

fn scenario() -> Scenario {
    default_study_scenario().unwrap()
}

fn quiet() {}

fn run_on(threads: usize, config: &StudyConfig, shard: Shard) -> EpisodeFile {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run_study(config, &scenario(), shard, &quiet).unwrap())
}

/// The text of study.json for a set of episodes.
fn study_json(file: &EpisodeFile) -> String {
    serde_json::to_string_pretty(&summarize(file).to_json()).unwrap()
}

/// An episode file written and read back, as `merge` does.
fn through_json(file: &EpisodeFile) -> EpisodeFile {
    serde_json::from_str(&serde_json::to_string(file).unwrap()).unwrap()
}

#[test]
fn the_numbers_do_not_depend_on_the_thread_count() {
    for kind in [StudyKind::Noise, StudyKind::Basin] {
        let c = small(kind);
        let one = run_on(1, &c, Shard::WHOLE);
        let three = run_on(3, &c, Shard::WHOLE);
        // (as JSON text: the structs hold NaN, which is not equal to itself)
        assert_eq!(
            serde_json::to_string(&one).unwrap(),
            serde_json::to_string(&three).unwrap(),
            "{kind}"
        );
        assert_eq!(study_json(&one), study_json(&three));
    }
}

#[test]
fn merged_shards_give_the_same_study_json_as_one_run() {
    for kind in [StudyKind::Noise, StudyKind::Basin, StudyKind::CoarsePose] {
        let c = small(kind);
        let whole = run_on(2, &c, Shard::WHOLE);
        let shards: Vec<EpisodeFile> = (1..=3)
            .map(|k| through_json(&run_on(1, &c, Shard { index: k, count: 3 })))
            .collect();
        assert!(shards
            .iter()
            .all(|s| s.episodes.len() < whole.episodes.len().max(2)));
        let merged = EpisodeFile::merge(shards).unwrap();
        assert_eq!(study_json(&merged), study_json(&whole), "{kind}");
        assert_eq!(study_json(&merged), study_json(&through_json(&whole)));
    }
}

#[test]
fn merging_checks_the_shards() {
    let c = small(StudyKind::Noise);
    let a = run_on(1, &c, Shard { index: 1, count: 2 });
    let b = run_on(1, &c, Shard { index: 2, count: 2 });
    let missing = EpisodeFile::merge(vec![a.clone()]).unwrap_err();
    assert!(missing.to_string().contains("missing"), "{missing}");
    let twice = EpisodeFile::merge(vec![a.clone(), a.clone(), b.clone()]).unwrap_err();
    assert!(twice.to_string().contains("twice"), "{twice}");
    let mut other = c.clone();
    other.seed = 2;
    let c2 = run_on(1, &other, Shard { index: 2, count: 2 });
    let differ = EpisodeFile::merge(vec![a, c2]).unwrap_err();
    assert!(differ.to_string().contains("settings differ"), "{differ}");
    assert!(EpisodeFile::merge(vec![]).is_err());
}

#[test]
fn shard_syntax() {
    assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
    for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    let s = Shard { index: 2, count: 3 };
    assert_eq!(
        (0..9).filter(|&i| s.contains(i)).collect::<Vec<_>>(),
        vec![1, 4, 7]
    );
}

#[test]
fn noise_study_reports_table_2_fields() {
    let c = small(StudyKind::Noise);
    let file = run_on(2, &c, Shard::WHOLE);
    let report = summarize(&file);
    let json = report.to_json();
    assert_eq!(json["kind"], "noise");
    for arm in [
        "trifocal",
        noise::PAPER_ESTIMATOR,
        noise::PAPER_SELECTION,
        noise::REAL_POINTS,
    ] {
        let m = &json["methods"][arm];
        for key in ["e_t_m", "e_r_rad", "e_i", "e_i_px"] {
            assert!(m[key]["mean"].is_number(), "{arm} {key}: {m}");
            assert!(m[key]["median"].is_number(), "{arm} {key}: {m}");
        }
        assert_eq!(m["runs"], 4);
        assert!(m["runs_lost_point"].is_u64());
    }
    assert_eq!(json["methods"]["trifocal"]["gain_factor"], 1.0);
    // The paper's row stands beside the arms that run the paper's estimator, not beside
    // `trifocal`, which runs this project's (issue 16: honest labels).
    assert!(json["methods"]["trifocal"]["paper_table_2"].is_null());
    for arm in [noise::PAPER_ESTIMATOR, noise::PAPER_SELECTION] {
        assert_eq!(
            json["methods"][arm]["paper_table_2"]["e_t_m"], 0.0255,
            "{arm}"
        );
    }
    let notes = report.page.notes.join("\n");
    assert!(notes.contains("start pose: "), "{notes}");
    assert!(notes.contains("this project's addition"), "{notes}");
    // Every run of every arm ran exactly the fixed number of iterations (or lost a point).
    for e in &file.episodes {
        for o in &e.outcomes {
            assert!(o.iterations == c.iterations || o.lost_point, "{o:?}");
        }
    }
    assert_eq!(report.page.charts.len(), 3);
}

#[test]
fn real_points_equal_transferred_points_without_reference_noise() {
    // With exact initial and desired images, eq. 16 transfers exactly the points a camera at
    // F* sees: the two arms must then run the same (up to rounding).
    let mut c = small(StudyKind::Noise);
    c.noise_current_only = true;
    c.episodes = 2;
    let file = run_on(1, &c, Shard::WHOLE);
    for e in &file.episodes {
        let arm = |name: &str| e.outcomes.iter().find(|o| o.arm == name).expect(name);
        let (t, r) = (arm("trifocal"), arm(noise::REAL_POINTS));
        assert!(
            (t.e_t_m - r.e_t_m).abs() < 1e-6,
            "{} vs {}",
            t.e_t_m,
            r.e_t_m
        );
        assert!((t.e_i_px - r.e_i_px).abs() < 1e-3);
    }
}

#[test]
fn averaging_reference_frames_reduces_the_final_error() {
    let mut c = small(StudyKind::Noise);
    c.iterations = 400;
    c.episodes = 6;
    c.noise_px = PixelSigma::new(2.0).unwrap();
    let err = |c: &StudyConfig| {
        let file = run_on(2, c, Shard::WHOLE);
        let r = summarize(&file).methods["trifocal"].clone();
        r["e_i"]["mean"].as_f64().unwrap()
    };
    let plain = err(&c);
    c.average_frames = 16;
    let averaged = err(&c);
    assert!(averaged < 0.6 * plain, "{averaged} vs {plain}");
}

#[test]
fn basin_rates_are_consistent() {
    let c = small(StudyKind::Basin);
    let file = run_on(2, &c, Shard::WHOLE);
    assert_eq!(file.episodes.len(), 6);
    let s = scenario();
    for e in &file.episodes {
        // Every kept sample sees every point from its initial pose.
        let mut sim = crate::Simulator::from_scenario(&s);
        sim.desired_from_current = Pose::from_thetau(e.initial_t.into(), e.initial_thetau.into());
        assert!(sim.project().iter().all(|v| v.in_image));
        assert!(Vec3::from(e.initial_t).norm() <= c.radius_m + 1e-12);
    }
    let json = summarize(&file).to_json();
    let m = &json["methods"]["trifocal"];
    let rate = m["success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate));
    let by_angle = m["by_angle_deg"].as_array().unwrap();
    assert_eq!(by_angle.len(), 12);
    let trials: u64 = by_angle.iter().map(|b| b["trials"].as_u64().unwrap()).sum();
    assert_eq!(trials, 6);
    let by_distance: u64 = m["by_distance_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["successes"].as_u64().unwrap())
        .sum();
    assert_eq!(by_distance, m["successes"].as_u64().unwrap());
}

#[test]
fn a_small_rotation_is_inside_the_basin_and_a_flip_is_not_sampled_blind() {
    // Samples within 10° and 5 cm all succeed (local stability of the law).
    let mut c = small(StudyKind::Basin);
    c.radius_m = 0.05;
    c.max_angle_deg = 10.0;
    c.iterations = 1500;
    c.episodes = 3;
    let file = run_on(2, &c, Shard::WHOLE);
    let json = summarize(&file).to_json();
    assert_eq!(json["methods"]["trifocal"]["success_rate"], 1.0, "{json}");
}

#[test]
fn case_studies_keep_paths_and_report_every_case() {
    for kind in [
        StudyKind::Equilibrium,
        StudyKind::CoarsePose,
        StudyKind::CoarseCalibration,
    ] {
        let c = small(kind);
        let file = run_on(2, &c, Shard::WHOLE);
        assert_eq!(file.episodes.len(), total_episodes(&c));
        for e in &file.episodes {
            assert!(!e.case.is_empty());
            for o in &e.outcomes {
                assert!(
                    o.setup_error.is_some() || !o.path.is_empty(),
                    "{kind} {o:?}"
                );
            }
        }
        let report = summarize(&file);
        assert!(report.methods.contains_key("trifocal"), "{kind}");
        // Paths, rotation and error; the equilibrium study adds Figures 12–13's image
        // trajectories and control inputs for each (case, method).
        let extra = if kind == StudyKind::Equilibrium { 4 } else { 0 };
        assert_eq!(report.page.charts.len(), 4 + extra, "{kind}");
    }
}

#[test]
fn the_coarse_pose_bias_changes_the_path_and_zero_bias_does_not() {
    let c = small(StudyKind::CoarsePose);
    let file = run_on(1, &c, Shard::WHOLE);
    let json = summarize(&file).to_json();
    let dev = json["methods"]["trifocal"]["path_deviation_max_m"]
        .as_f64()
        .unwrap();
    assert!(dev > 1e-4, "{dev}");
    let s = scenario();
    let opts = RunOptions::new(PixelSigma::ZERO, 1).with_fixed_iterations(50);
    let path = |s: &Scenario| {
        let session = Session::new(s, opts);
        let mut ctl = session.build_controller(Method::Trifocal).unwrap();
        session.run(ctl.as_mut()).rows.last().unwrap().translation
    };
    let mut zero = s.clone();
    zero.methods.trifocal.reference.dri_bias_deg = [0.0; 3];
    zero.methods.trifocal.reference.dti_bias = [0.0; 3];
    assert_eq!(path(&s), path(&zero));
}

#[test]
fn bad_settings_are_named() {
    let mut c = small(StudyKind::Basin);
    c.max_angle_deg = 200.0;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("--max-angle"));
    let mut c = small(StudyKind::Noise);
    c.episodes = 0;
    assert!(c.validate().is_err());
    // the noise is a PixelSigma: checked where it is read, never NaN here
    assert!(PixelSigma::new(f64::NAN).is_err());
    let mut c = small(StudyKind::Noise);
    c.methods.clear();
    assert!(c.validate().is_err());
}

#[test]
fn episode_seeds_depend_on_seed_and_index_only() {
    assert_eq!(episode_seed(7, 3), episode_seed(7, 3));
    assert_ne!(episode_seed(7, 3), episode_seed(7, 4));
    assert_ne!(episode_seed(7, 3), episode_seed(8, 3));
}

#[test]
fn numbers_in_tables() {
    assert_eq!(fmt_num(0.025531), "0.02553");
    assert_eq!(fmt_num(1.0), "1.000");
    assert_eq!(fmt_num(f64::NAN), "—");
    assert_eq!(fmt_num(2.5e-7), "2.500e-7");
}

/// The acceptance check of the noise study: 50 runs at the defaults with the paper's estimator
/// of T(t) reproduce the trifocal row of the paper's Table 2 within a factor 1.5, and averaging
/// 16 frames of the static views halves it, with no run losing a point; the default
/// (constrained, maximum-likelihood) estimator is more than three times better than the paper
/// without averaging.
#[test]
fn the_noise_study_reproduces_and_then_halves_table_2() {
    let mut c = StudyConfig::defaults(StudyKind::Noise);
    c.methods = vec![Method::Trifocal];
    c.scenario = "study-motion".into();
    let means = |c: &StudyConfig, arm: &str| {
        let file = run_on(2, c, Shard::WHOLE);
        let m = summarize(&file).methods[arm].clone();
        let get = |k: &str| m[k]["mean"].as_f64().unwrap();
        (
            [get("e_t_m"), get("e_r_rad"), get("e_i")],
            m["runs_lost_point"].as_u64().unwrap(),
        )
    };
    let paper = noise::PAPER_TABLE_2[0].1;
    let (default, lost) = means(&c, "trifocal");
    assert_eq!(lost, 0);
    for (o, p) in default.iter().zip(paper) {
        assert!(
            *o < 0.3 * p,
            "default estimator {default:?} vs the paper's {paper:?}"
        );
    }
    let (ours, lost) = means(&c, noise::PAPER_ESTIMATOR);
    assert_eq!(lost, 0);
    for (o, p) in ours.iter().zip(paper) {
        assert!(
            o / p < 1.5 && p / o < 1.5,
            "ours {ours:?} vs the paper's {paper:?}"
        );
    }
    c.average_frames = 16;
    let (better, lost) = means(&c, noise::PAPER_ESTIMATOR);
    assert_eq!(lost, 0);
    for (o, p) in better.iter().zip(paper) {
        assert!(
            *o < 0.5 * p,
            "with 16 frames {better:?} vs the paper's {paper:?}"
        );
    }
}

/// The noise study on the shipped planar target (`planar-target`, Table 2 protocol): the
/// trifocal law's errors are within 1.5 times those of the same study on `study-motion` (the
/// 3-D grid), no run loses a point, and they equal IBVS's (the noise in the desired image sets
/// both: one image of a plane fixes the pose less well than one of a 3-D grid).
#[test]
fn the_noise_study_on_the_planar_target_is_within_1_5_of_study_motion() {
    let mut c = StudyConfig::defaults(StudyKind::Noise);
    c.methods = vec![Method::Trifocal, Method::Ibvs];
    let means = |scenario: &Scenario, c: &StudyConfig, arm: &str| {
        let file = run_study(c, scenario, Shard::WHOLE, &quiet).unwrap();
        let m = summarize(&file).methods[arm].clone();
        let get = |k: &str| m[k]["mean"].as_f64().unwrap();
        assert_eq!(m["runs_lost_point"].as_u64().unwrap(), 0, "{arm}");
        [get("e_t_m"), get("e_r_rad"), get("e_i")]
    };
    let planar = Scenario::builtin("planar-target").unwrap();
    c.scenario = planar.name.clone();
    let on_plane = means(&planar, &c, "trifocal");
    let ibvs = means(&planar, &c, "ibvs");
    c.scenario = "study-motion".into();
    c.methods = vec![Method::Trifocal];
    let on_grid = means(&default_study_scenario().unwrap(), &c, "trifocal");
    println!("planar target {on_plane:?} (ibvs {ibvs:?}), study-motion {on_grid:?}");
    for k in 0..3 {
        assert!(
            on_plane[k] < 1.5 * on_grid[k],
            "planar target {on_plane:?} vs study-motion {on_grid:?}"
        );
        assert!(
            (on_plane[k] / ibvs[k] - 1.0).abs() < 0.1,
            "{on_plane:?} vs ibvs {ibvs:?}"
        );
    }
}
