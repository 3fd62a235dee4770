//! `study equilibrium`: control near the unstable equilibrium Ω2 of Theorem 1 (§6.2.2). With
//! dR* = dRi and dt* = −0.5 dti, an initial rotation of 180° about z puts the system on Ω2; the
//! paper starts at 178° about z, first with a translation (Figure 12), then from a pure
//! rotation (0 m, Figure 13: near the Chaumette conundrum), for its law and the all-tensor law
//! (Method 2). The paper does not give Figure 12's translation; we use [0.05, −0.05, −0.2] m.

use super::cases::{case_figures, image_and_input_figures, outcome, outcome_json, CaseSpec};
use super::episode::EpisodeFile;
use super::report::{arm_names, fmt_num, StudyReport};
use crate::Scenario;
use geometry::{Pose, Vec3};
use results::{StudyPage, Table};
use std::collections::BTreeMap;

/// The cases: label, initial translation (m), initial θu (deg).
pub const CASES: [(&str, [f64; 3], [f64; 3]); 2] = [
    (
        "178deg-z-with-translation",
        [0.05, -0.05, -0.2],
        [0.0, 0.0, 178.0],
    ),
    ("178deg-z-pure-rotation", [0.0, 0.0, 0.0], [0.0, 0.0, 178.0]),
];

pub fn specs(scenario: &Scenario) -> Vec<CaseSpec> {
    CASES
        .iter()
        .map(|(label, t, tu)| {
            let mut s = scenario.clone();
            s.desired_from_initial =
                Pose::from_thetau(Vec3::from(*t), Vec3::from(*tu).map(f64::to_radians));
            CaseSpec::truth(label, &s)
        })
        .collect()
}

pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let mut methods = BTreeMap::new();
    let mut rows = Vec::new();
    for arm in arm_names(file) {
        let mut per_case = serde_json::Map::new();
        for (label, _, _) in CASES {
            let Some(o) = outcome(file, label, &arm) else {
                continue;
            };
            // How long the start near Ω2 holds the rotation: time to reach 90°.
            let to_90 = o
                .series
                .iter()
                .find(|s| s[2] <= 90.0)
                .map_or(f64::NAN, |s| s[0]);
            let mut j = outcome_json(o);
            j["time_to_90deg_s"] = serde_json::json!(to_90);
            per_case.insert(label.to_string(), j);
            rows.push(vec![
                arm.clone(),
                label.to_string(),
                if o.converged { "yes" } else { "no" }.into(),
                o.failure.clone().unwrap_or_default(),
                o.iterations.to_string(),
                fmt_num(to_90),
                fmt_num(o.e_t_m),
                fmt_num(o.e_r_rad.to_degrees()),
                fmt_num(o.path_length_m),
            ]);
        }
        methods.insert(arm, serde_json::Value::Object(per_case));
    }
    StudyReport::new(
        &file.config,
        methods,
        StudyPage {
            title: format!(
                "Near the unstable equilibrium Ω2 (§6.2.2) on {}",
                file.config.scenario
            ),
            tables: vec![Table::new(
                "Runs from 178° about z",
                &[
                    "method",
                    "case",
                    "converged",
                    "failure",
                    "iterations",
                    "time to 90° (s)",
                    "final eT (m)",
                    "final eR (deg)",
                    "path length (m)",
                ],
                rows,
            )],
            notes: vec![
                "initial poses: θu = [0, 0, 178]° with t = [0.05, −0.05, −0.2] m (Figure 12; the paper does not give its translation) and with t = 0 (Figure 13); the pure-rotation start is detected by Algorithm 1's homography test; with the default [trifocal] pure_rotation = \"rotate-first\" the trifocal law servoes the rotation from the homography (v = 0) until parallax appears; pure_rotation = \"paper\" gives §6.2.2 as written (dR* = dRi, dt* = pure_rotation_dt_star)".into(),
                "the paper: its law converges slowly at first then reaches the goal in both cases; Method 2 (all-tensor) loses points from the pure rotation".into(),
            ],
            charts: {
                let mut f = case_figures(file, "equilibrium");
                f.extend(image_and_input_figures(file, "equilibrium"));
                f
            },
        },
    )
}
