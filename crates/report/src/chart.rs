//! The line charts of the studies (SVG): one curve per arm, in the palette's colours, with the
//! bundled font.

use crate::fonts::FAMILY;
use crate::plots::{colour, near, AXIS_LIMIT};
use crate::ReportError;
use plotters::prelude::*;
use results::Chart;

/// Chart size in pixels.
const SIZE: (u32, u32) = (720, 450);

/// The [lo, hi] of the finite values, padded by 5 % (1 around a single value).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-AXIS_LIMIT, AXIS_LIMIT))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// The chart as an SVG document.
///
/// ```
/// use report::chart_svg;
/// use results::{Chart, Curve};
///
/// let chart = Chart {
///     name: "success-by-angle".into(),
///     title: "Success rate against the initial rotation".into(),
///     x_label: "angle (deg)".into(),
///     y_label: "success rate".into(),
///     curves: vec![Curve {
///         name: "trifocal".into(),
///         points: vec![(7.5, 0.99), (22.5, 0.92), (37.5, 0.87)],
///     }],
///     markers: true,
/// };
/// let svg = chart_svg(&chart).unwrap();
/// assert!(svg.contains("<svg") && svg.contains("trifocal") && svg.contains("angle (deg)"));
/// ```
pub fn chart_svg(chart: &Chart) -> Result<String, ReportError> {
    // plotters lays out text with the bundled font (clean machines have no system fonts).
    crate::fonts::ensure_registered()?;
    let draw_error = |e: &dyn std::fmt::Display| ReportError::Draw {
        figure: chart.name.clone(),
        reason: e.to_string(),
    };
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let points = || chart.curves.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = range(points().map(|p| p.0));
        let (y0, y1) = range(points().map(|p| p.1));
        let mut plot = ChartBuilder::on(&root)
            .caption(&chart.title, (FAMILY, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| draw_error(&e))?;
        plot.configure_mesh()
            .x_desc(chart.x_label.as_str())
            .y_desc(chart.y_label.as_str())
            .draw()
            .map_err(|e| draw_error(&e))?;
        for (k, s) in chart.curves.iter().enumerate() {
            let color = colour(k);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|(x, y)| (near(x, x0, x1), near(y, y0, y1)))
                .collect();
            plot.draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(|e| draw_error(&e))?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            if chart.markers {
                plot.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|e| draw_error(&e))?;
            }
        }
        if !chart.curves.is_empty() {
            plot.configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| draw_error(&e))?;
        }
        root.present().map_err(|e| draw_error(&e))?;
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use results::Curve;

    #[test]
    fn a_chart_draws_its_curves_and_labels() {
        let chart = Chart {
            name: "f".into(),
            title: "A title".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            curves: vec![Curve {
                name: "trifocal".into(),
                points: vec![(0.0, 1.0), (1.0, 0.5), (2.0, f64::NAN)],
            }],
            markers: true,
        };
        let svg = chart_svg(&chart).unwrap();
        assert!(svg.contains("<svg") && svg.contains("A title") && svg.contains("trifocal"));
        let empty = Chart {
            curves: vec![],
            ..chart
        };
        assert!(chart_svg(&empty).is_ok());
    }
}
