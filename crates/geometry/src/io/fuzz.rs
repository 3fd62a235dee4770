//! Fuzzing the calibration readers (issue 16): a ROS camera_info YAML and a ViSP XML camera with
//! numbers replaced by extreme values, lines dropped or repeated, bytes overwritten
//! ([`crate::testing::text_edit`]). Every input gives a camera in bounds, whose pixels normalize
//! to finite coordinates, or one error line naming the file, with short numbers. 256 cases each
//! in CI (`PROPTEST_CASES` raises the budget).

use super::tests::{ROS, VISP};
use crate::testing::{apply_edits, longest_digit_run, text_edit};
use crate::CalibratedCamera;
use nalgebra::Vector2;
use proptest::prelude::*;

/// The reader's verdict on `bytes` as the file `name`: in bounds and finite, or one clean line.
fn check(bytes: &[u8], name: &str) -> Result<(), TestCaseError> {
    let dir = std::env::temp_dir().join(format!("fuzz-calibration-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(name);
    std::fs::write(&file, bytes).unwrap();
    match CalibratedCamera::load(&file) {
        Err(e) => {
            let message = e.to_string();
            prop_assert!(
                message.starts_with(&file.display().to_string()),
                "{}",
                message
            );
            prop_assert!(!message.contains('\n'), "{}", message);
            prop_assert!(longest_digit_run(&message) <= 20, "{}", message);
        }
        Ok(c) => {
            prop_assert!(c.camera.validate().is_ok(), "{:?}", c);
            prop_assert!(c.distortion.validate().is_ok(), "{:?}", c);
            let (w, h) = (f64::from(c.camera.width), f64::from(c.camera.height));
            for pixel in [
                Vector2::new(0.0, 0.0),
                Vector2::new(w / 2.0, h / 2.0),
                Vector2::new(w - 1.0, h - 1.0),
            ] {
                // A pixel the distortion model cannot invert is None, never a NaN.
                if let Some(m) = c.normalize(&pixel) {
                    prop_assert!(
                        m.iter().all(|x| x.is_finite()),
                        "{:?} at {:?}: {:?}",
                        c,
                        pixel,
                        m
                    );
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(256)
    ))]

    #[test]
    fn ros_yaml_is_read_in_bounds_or_refused_in_one_line(edits in prop::collection::vec(text_edit(), 1..4)) {
        check(&apply_edits(ROS, &edits), "camera.yaml")?;
    }

    #[test]
    fn visp_xml_is_read_in_bounds_or_refused_in_one_line(edits in prop::collection::vec(text_edit(), 1..4)) {
        check(&apply_edits(VISP, &edits), "camera.xml")?;
    }
}
