//! The figures every control loop has, whatever its rows are: the twist commanded and the task
//! error, over time (a simulated run, [`results::Row`]) or over frames (a replay,
//! [`results::ReplayRow`]).

use crate::plots::{colour, decimated, Panel, Series};
use results::{ReplayRow, Row};

/// Samples of a trajectory plotted at most (per curve).
pub const MAX_PLOTTED_SAMPLES: usize = 600;

/// Error components given a legend entry each at most (more share one entry).
const MAX_LEGEND_COMPONENTS: usize = 12;

/// What the step figures read of one row of a loop.
pub(crate) trait StepRow {
    /// The abscissa: time (s) or frame number.
    fn x(&self) -> f64;
    /// Component k of the commanded twist [v; ω] (None when the step failed).
    fn twist_component(&self, k: usize) -> Option<f64>;
    /// The task error vector (empty when the step failed).
    fn error(&self) -> &[f64];
    /// ‖e‖ (None when the step failed).
    fn error_norm(&self) -> Option<f64>;
}

impl StepRow for Row {
    fn x(&self) -> f64 {
        self.time_s
    }
    fn twist_component(&self, k: usize) -> Option<f64> {
        Some(if k < 3 {
            self.twist.v[k]
        } else {
            self.twist.w[k - 3]
        })
    }
    fn error(&self) -> &[f64] {
        &self.error
    }
    fn error_norm(&self) -> Option<f64> {
        self.error_norm
    }
}

impl StepRow for ReplayRow {
    fn x(&self) -> f64 {
        self.frame as f64
    }
    fn twist_component(&self, k: usize) -> Option<f64> {
        self.twist.map(|t| if k < 3 { t.v[k] } else { t.w[k - 3] })
    }
    fn error(&self) -> &[f64] {
        &self.error
    }
    fn error_norm(&self) -> Option<f64> {
        self.error_norm
    }
}

/// `e` with the subscript `n` (e₁₂).
pub(crate) fn subscripted(base: &str, n: usize) -> String {
    const SUB: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    let digits: String = n
        .to_string()
        .chars()
        .filter_map(|c| c.to_digit(10).map(|d| SUB[d as usize]))
        .collect();
    format!("{base}{digits}")
}

/// A series of one value of the rows (decimated to [`MAX_PLOTTED_SAMPLES`]) against their
/// abscissa.
pub(crate) fn step_series<R: StepRow>(
    rows: &[R],
    label: impl Into<String>,
    colour_index: usize,
    value: impl Fn(&R) -> Option<f64>,
) -> Series {
    let plotted = decimated(rows.len(), MAX_PLOTTED_SAMPLES).map(|i| &rows[i]);
    Series::sampled(
        label,
        colour(colour_index),
        plotted.map(|r| (r.x(), value(r))),
    )
}

/// The control inputs (the paper's Figures 3–10): v and ω, one panel each.
pub(crate) fn control_input_panels<R: StepRow>(rows: &[R]) -> Vec<Panel> {
    let axes = ["x", "y", "z"];
    let component = |name: &str, k: usize| {
        step_series(rows, format!("{name}{}", axes[k % 3]), k, |r| {
            r.twist_component(k)
        })
    };
    vec![
        Panel::new(
            "translational velocity v (m/s)",
            (0..3).map(|k| component("v", k)).collect(),
        ),
        Panel::new(
            "rotational velocity ω (rad/s)",
            (3..6).map(|k| component("ω", k)).collect(),
        ),
    ]
}

/// The task error: its components (one legend entry for all when there are many) and ‖e‖ on
/// a log scale.
pub(crate) fn task_error_panels<R: StepRow>(rows: &[R]) -> Vec<Panel> {
    let dims = rows.iter().map(|r| r.error().len()).max().unwrap_or(0);
    let components = (0..dims)
        .map(|k| {
            step_series(rows, subscripted("e", k + 1), k, |r| {
                r.error().get(k).copied()
            })
        })
        .collect();
    let mut components = Panel::new("task error components e (controller units)", components);
    if dims > MAX_LEGEND_COMPONENTS {
        let all = format!("{} … {}", subscripted("e", 1), subscripted("e", dims));
        components = components.one_legend_entry(all);
    }
    let norm = step_series(rows, "‖e‖", 0, |r| r.error_norm());
    vec![components, Panel::new("‖e‖ (log scale)", vec![norm]).log()]
}
