//! `study coarse-pose`: robustness to coarse dRi and dti (§6.2.3). Algorithm 1 is fed the
//! estimated dRi with 5° added to each axis of its θu vector and the unit dti with 0.05 added
//! to each component ([`servo::ReferenceViewParams::dri_bias_deg`] and `dti_bias`); since
//! dR* = dRi, the bias reaches dR* too. The run is compared with the unbiased one.

use super::cases::{case_figures, paired, CaseSpec};
use super::episode::EpisodeFile;
use super::report::{fmt_num, StudyReport};
use crate::{Belief, Scenario};
use results::{StudyPage, Table};

/// Bias on the θu of dRi (degrees per axis) and on the unit dti (per axis).
pub const DRI_BIAS_DEG: [f64; 3] = [5.0, 5.0, 5.0];
pub const DTI_BIAS: [f64; 3] = [0.05, 0.05, 0.05];

pub const CASES: [&str; 2] = ["exact", "biased"];

/// The paper's final positioning error with the bias: t (m) and θu (deg).
pub const PAPER_FINAL_ERROR: [f64; 6] = [0.003, -0.002, 0.016, -0.011, -0.016, 0.001];

pub fn specs(scenario: &Scenario) -> Vec<CaseSpec> {
    let mut biased = Belief::of(scenario);
    biased.methods.trifocal.reference.dri_bias_deg = DRI_BIAS_DEG;
    biased.methods.trifocal.reference.dti_bias = DTI_BIAS;
    CaseSpec::truth_and(CASES, scenario, biased)
}

pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let (methods, pairs) = paired(file, CASES);
    let mut rows = Vec::new();
    for (arm, exact, biased, (mean_dev, max_dev)) in pairs {
        for o in [exact, biased] {
            let t = o.final_t;
            let r = o.final_thetau.map(f64::to_degrees);
            rows.push(vec![
                arm.clone(),
                if std::ptr::eq(o, exact) {
                    CASES[0]
                } else {
                    CASES[1]
                }
                .to_string(),
                if o.converged { "yes" } else { "no" }.into(),
                o.failure.clone().unwrap_or_default(),
                format!(
                    "[{}, {}, {}] m, [{}, {}, {}]°",
                    fmt_num(t[0]),
                    fmt_num(t[1]),
                    fmt_num(t[2]),
                    fmt_num(r[0]),
                    fmt_num(r[1]),
                    fmt_num(r[2])
                ),
                fmt_num(mean_dev),
                fmt_num(max_dev),
            ]);
        }
    }
    let p = PAPER_FINAL_ERROR;
    StudyReport::new(
        &file.config,
        methods,
        StudyPage {
            title: format!("Coarse dRi and dti (§6.2.3) on {}", file.config.scenario),
            tables: vec![Table::new(
                "Final positioning error with and without the bias",
                &[
                    "method",
                    "case",
                    "converged",
                    "failure",
                    "final error (t; θu)",
                    "path deviation mean (m)",
                    "path deviation max (m)",
                ],
                rows,
            )],
            notes: vec![
                format!("bias: θu(dRi) + {DRI_BIAS_DEG:?}° and unit dti + {DTI_BIAS:?} (normalized again), fed to Algorithm 1; dR* = dRi carries the rotation bias"),
                format!("the paper's final error with the bias (its own initial pose, unknown here): [{}, {}, {}] m, [{}, {}, {}]°", p[0], p[1], p[2], p[3], p[4], p[5]),
                "path deviation: distance of the biased run's camera centres to the exact run's path".into(),
                "the bias only reaches laws built on Algorithm 1 (the trifocal law); other methods run the same in both cases".into(),
            ],
            charts: case_figures(file, "coarse-pose"),
        },
    )
}
