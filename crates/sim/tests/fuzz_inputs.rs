//! Fuzzing the scenario parser and the simulator behind it (issue 16): general-motion's text
//! with numbers replaced by extreme values, lines dropped or repeated, bytes overwritten
//! (`geometry::testing::text_edit`). Every input either loads
//! or gives one error line that names the file; every scenario that loads runs (a few
//! iterations of the paper's law) to a summary whose numbers are finite. 256 cases in CI
//! (`PROPTEST_CASES` raises the budget locally).

use geometry::testing::{apply_edits, longest_digit_run, text_edit};
use proptest::prelude::*;
use servo::Method;
use sim::{RunOptions, Scenario, Session};

const GENERAL_MOTION: &str = include_str!("../../../scenarios/general-motion.toml");

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(256)
    ))]

    #[test]
    fn every_scenario_loads_or_is_one_clear_line(edits in prop::collection::vec(text_edit(), 1..4)) {
        let bytes = apply_edits(GENERAL_MOTION, &edits);
        let text = String::from_utf8_lossy(&bytes);
        match Scenario::from_toml_str(&text, "fuzz.toml") {
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.starts_with("fuzz.toml"), "{}", message);
                prop_assert!(!message.contains('\n'), "{}", message);
                prop_assert!(message.len() < 600, "{}", message);
                // Numbers in messages are short: no 300-digit 1e308 (row 13).
                prop_assert!(longest_digit_run(&message) <= 20, "{}", message);
            }
            Ok(mut scenario) => {
                // A few iterations of the paper's law: the summary must hold no NaN or infinity.
                scenario.servo.max_iterations = scenario.servo.max_iterations.min(40);
                let session = Session::new(&scenario, RunOptions::from_scenario(&scenario));
                if let Ok(mut controller) = session.build_controller(Method::Trifocal) {
                    let result = session.run(controller.as_mut());
                    let s = &result.summary;
                    for (name, x) in [
                        ("translation", s.final_translation_error_m),
                        ("rotation", s.final_rotation_error_deg),
                        ("path", s.path_length_m),
                        ("time", s.time_s),
                    ] {
                        prop_assert!(x.is_finite(), "{}: {} in {:?}", name, x, s);
                    }
                    // None in front of the camera is the one documented null.
                    prop_assert!(s.final_feature_error_px.is_finite() || s.left_image, "{:?}", s);
                    for row in &result.rows {
                        prop_assert!(row.translation.iter().chain(row.thetau_deg.iter()).all(|x| x.is_finite()), "{:?}", row);
                        prop_assert!(row.twist.is_finite());
                        prop_assert!(row.error.iter().all(|x| x.is_finite()));
                        prop_assert!(row.d_hat.is_none_or(f64::is_finite));
                    }
                }
            }
        }
    }
}
