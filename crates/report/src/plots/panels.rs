//! Time-series panels stacked vertically, sharing the time axis (Figures 3–10: control inputs,
//! task errors, pose errors over time).

use super::{bounds, legend, near, padded, short, AXIS_TITLE_SIZE, GREY, LABEL_SIZE};
use crate::figure::{DrawResult, Plot};
use crate::fonts::FAMILY;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One curve over time, as runs of consecutive samples (a gap where a value is missing).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub colour: RGBColor,
    pub runs: Vec<Vec<(f64, f64)>>,
}

impl Series {
    /// The series of `value(i)` at `time(i)` for the indices `samples`; None makes a gap.
    pub fn sampled(
        label: impl Into<String>,
        colour: RGBColor,
        samples: impl Iterator<Item = (f64, Option<f64>)>,
    ) -> Series {
        let runs =
            runs_of(samples.map(|(t, value)| value.filter(|v| v.is_finite()).map(|v| (t, v))));
        Series {
            label: label.into(),
            colour,
            runs,
        }
    }
}

/// The runs of consecutive `Some` items (a `None` ends a run).
pub fn runs_of<T>(items: impl Iterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut runs: Vec<Vec<T>> = Vec::new();
    let mut open = false;
    for item in items {
        match item {
            Some(x) => {
                if !open {
                    runs.push(Vec::new());
                    open = true;
                }
                if let Some(run) = runs.last_mut() {
                    run.push(x);
                }
            }
            None => open = false,
        }
    }
    runs
}

/// One panel of a [`Panels`] figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    /// Plot log10 of the (positive) values, with the axis labelled in powers of ten.
    pub log_y: bool,
    /// Give every series a legend entry (else one entry names them all).
    pub legend_each: bool,
    /// The legend entry when not `legend_each`.
    pub legend_all: String,
}

impl Panel {
    /// A linear panel with a legend entry per series.
    pub fn new(y_label: impl Into<String>, series: Vec<Series>) -> Panel {
        Panel {
            y_label: y_label.into(),
            series,
            log_y: false,
            legend_each: true,
            legend_all: String::new(),
        }
    }

    /// The same on a log scale.
    pub fn log(self) -> Panel {
        Panel {
            log_y: true,
            ..self
        }
    }

    /// The same with one legend entry, `label`, for all the series.
    pub fn one_legend_entry(self, label: String) -> Panel {
        Panel {
            legend_each: false,
            legend_all: label,
            ..self
        }
    }
}

/// Time-series panels stacked vertically, sharing the time axis (Figures 3–10: control inputs
/// and errors over time).
#[derive(Debug, Clone, PartialEq)]
pub struct Panels {
    pub x_label: String,
    pub panels: Vec<Panel>,
}

impl Plot for Panels {
    fn size(&self) -> (u32, u32) {
        (900, 120 + 330 * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let every_point = || {
            self.panels
                .iter()
                .flat_map(|p| p.series.iter())
                .flat_map(|s| s.runs.iter().flatten())
        };
        let (t_lo, t_hi) = bounds(every_point().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (t_lo, t_hi) = if t_hi > t_lo {
            (t_lo, t_hi)
        } else {
            (t_lo, t_lo + 1.0)
        };
        let cells = area.split_evenly((self.panels.len().max(1), 1));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(cell, panel, &self.x_label, (t_lo, t_hi))?;
        }
        Ok(())
    }
}

/// Powers of ten written as 10ⁿ with superscript digits.
fn power_of_ten(exponent: f64) -> String {
    const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let rounded = exponent.round();
    if (exponent - rounded).abs() > 1e-6 {
        return format!("{:.1e}", 10f64.powf(exponent));
    }
    let n = rounded as i64;
    let digits: String = n
        .unsigned_abs()
        .to_string()
        .chars()
        .filter_map(|c| c.to_digit(10).map(|d| SUPERSCRIPTS[d as usize]))
        .collect();
    format!("10{}{digits}", if n < 0 { "⁻" } else { "" })
}

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_label: &str,
    (t_lo, t_hi): (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let transform = |v: f64| {
        if panel.log_y {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    };
    let values = panel
        .series
        .iter()
        .flat_map(|s| s.runs.iter().flatten())
        .filter_map(|p| transform(p.1));
    let (y_lo, y_hi) = bounds(values).unwrap_or((0.0, 1.0));
    let (y_lo, y_hi) = if panel.log_y {
        (y_lo.floor(), y_hi.ceil().max(y_lo.floor() + 1.0))
    } else {
        padded(y_lo, y_hi, 0.06)
    };
    let mut chart = ChartBuilder::on(cell)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(46)
        .y_label_area_size(82)
        .build_cartesian_2d(t_lo..t_hi, y_lo..y_hi)?;
    let log_label = |v: &f64| power_of_ten(*v);
    let linear_label = |v: &f64| short(*v);
    let y_format: &dyn Fn(&f64) -> String = if panel.log_y {
        &log_label
    } else {
        &linear_label
    };
    let n_labels = if panel.log_y {
        ((y_hi - y_lo) as usize + 1).clamp(2, 10)
    } else {
        8
    };
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&panel.y_label)
        .y_labels(n_labels)
        .y_label_formatter(&y_format)
        .x_label_formatter(&|t: &f64| short(*t))
        .label_style((FAMILY, LABEL_SIZE))
        .axis_desc_style((FAMILY, AXIS_TITLE_SIZE))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .draw()?;
    if !panel.log_y && y_lo < 0.0 && y_hi > 0.0 {
        chart.draw_series(LineSeries::new(
            [(t_lo, 0.0), (t_hi, 0.0)],
            BLACK.mix(0.45).stroke_width(1),
        ))?;
    }
    let mut labelled_all = false;
    for series in &panel.series {
        let style = series.colour.stroke_width(2);
        for (k, run) in series.runs.iter().enumerate() {
            let drawn = chart.draw_series(LineSeries::new(
                run.iter()
                    .filter_map(|&(t, v)| transform(v).map(|y| (t, near(y, y_lo, y_hi)))),
                style,
            ))?;
            if k == 0 && panel.legend_each {
                drawn
                    .label(&series.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
            } else if k == 0 && !labelled_all {
                labelled_all = true;
                let grey = GREY.stroke_width(2);
                drawn
                    .label(&panel.legend_all)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], grey));
            }
        }
    }
    if panel.series.iter().any(|s| !s.runs.is_empty()) {
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    } else {
        let style = TextStyle::from((FAMILY, AXIS_TITLE_SIZE))
            .color(&GREY)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let middle = (0.5 * (t_lo + t_hi), 0.5 * (y_lo + y_hi));
        chart.draw_series(std::iter::once(Text::new("no data", middle, style)))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::colour;

    #[test]
    fn gaps_split_a_series_into_runs() {
        let samples = [Some(1.0), Some(2.0), None, Some(f64::NAN), Some(3.0), None];
        let s = Series::sampled(
            "e",
            colour(0),
            samples.iter().enumerate().map(|(i, v)| (i as f64, *v)),
        );
        assert_eq!(s.runs, vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(4.0, 3.0)]]);
    }

    #[test]
    fn powers_of_ten_use_superscripts() {
        assert_eq!(power_of_ten(-5.0), "10⁻⁵");
        assert_eq!(power_of_ten(2.0), "10²");
        assert_eq!(power_of_ten(0.0), "10⁰");
        assert_eq!(power_of_ten(12.0), "10¹²");
    }
}
