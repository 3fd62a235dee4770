//! The kinds of plot of the paper's Figures 3–10, independent of where the data come from:
//! camera paths in 3-D, image trajectories of the points, and stacked time-series panels
//! (control inputs, task errors, pose errors).

mod panels;
mod paths;

pub use panels::{runs_of, Panel, Panels, Series};
pub use paths::{CameraPaths, ImagePaths, PathCurve};

use crate::figure::DrawResult;
use crate::fonts::FAMILY;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// Tableau 10: distinguishable colours for curves (cycled).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The `i`-th colour of the palette (cycled).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(crate) const AXIS_TITLE_SIZE: u32 = 17;
pub(crate) const LABEL_SIZE: u32 = 14;
pub(crate) const LEGEND_SIZE: u32 = 14;
pub(crate) const GREY: RGBColor = RGBColor(110, 110, 110);

/// Indices `0..n` thinned to at most about `max` (always keeping the last): long runs are
/// plotted from a decimated trajectory so that a figure renders in milliseconds.
pub fn decimated(n: usize, max: usize) -> impl Iterator<Item = usize> {
    let stride = n.div_ceil(max.max(1)).max(1);
    let last = (n > 0 && (n - 1) / stride * stride != n - 1).then(|| n - 1);
    (0..n).step_by(stride).chain(last)
}

/// `lo..hi` widened by `pad` of its span on each side, and to a unit span if it is empty.
pub(crate) fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - half, hi + half);
    }
    (lo - pad * span, hi + pad * span)
}

/// `v` with `decimals` decimals, never "-0".
pub(crate) fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// `v` with at most 4 decimals and no trailing zeros (tick labels: 0.6, not 0.6000000000000001).
pub(crate) fn short(v: f64) -> String {
    let s = fixed(v, 4);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Axes never reach past ±this: a diverged run's 1e300 would make plotters' tick search run
/// for ever (and `hi − lo` overflow); its curves leave the plot instead.
pub(crate) const AXIS_LIMIT: f64 = 1e9;

/// `v` drawn on an axis from `lo` to `hi`: a value far outside leaves the plot at four spans
/// beyond it rather than overflowing plotters' pixel arithmetic (a diverged run's 1e300).
pub(crate) fn near(v: f64, lo: f64, hi: f64) -> f64 {
    let span = (hi - lo).abs().max(1e-12);
    v.clamp(lo - 4.0 * span, hi + 4.0 * span)
}

/// The smallest and largest of `values` (NaNs skipped, clamped to ±[`AXIS_LIMIT`]), or None.
pub(crate) fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-AXIS_LIMIT, AXIS_LIMIT))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A six-armed asterisk (✱), the paper's marker of the desired image points.
pub(crate) struct Asterisk<C> {
    at: C,
    radius: f64,
    style: ShapeStyle,
}

impl<'a, C: 'a> PointCollection<'a, C> for &'a Asterisk<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Asterisk<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        if let Some((x, y)) = points.next() {
            for k in 0..3 {
                let a = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI / 3.0;
                let dx = (self.radius * a.cos()).round() as i32;
                let dy = (self.radius * a.sin()).round() as i32;
                backend.draw_line((x - dx, y - dy), (x + dx, y + dy), &self.style)?;
            }
        }
        Ok(())
    }
}

pub(crate) fn asterisk<C>(at: C, radius: f64, colour: RGBColor) -> Asterisk<C> {
    Asterisk {
        at,
        radius,
        style: colour.stroke_width(2),
    }
}

/// Draws the legend of `chart` in its upper-right corner.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.88))
        .border_style(BLACK.mix(0.35))
        .label_font((FAMILY, LEGEND_SIZE))
        .margin(8)
        .draw()?;
    Ok(())
}

// ---- camera paths --------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_ends_and_bounds_the_count() {
        for n in [0usize, 1, 2, 7, 999, 1000, 1001, 123_457] {
            let idx: Vec<usize> = decimated(n, 1000).collect();
            assert!(idx.len() <= 1001, "n = {n}: {} samples", idx.len());
            if n > 0 {
                assert_eq!(idx.first(), Some(&0));
                assert_eq!(idx.last(), Some(&(n - 1)));
                assert!(idx.windows(2).all(|w| w[0] < w[1]));
            } else {
                assert!(idx.is_empty());
            }
            if n <= 1000 {
                assert_eq!(idx.len(), n, "short trajectories are not thinned");
            }
        }
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(short(0.6000000000000001), "0.6");
        assert_eq!(short(10.0), "10");
        assert_eq!(short(-0.00001), "0");
        assert_eq!(short(1500.0), "1500");
        assert_eq!(short(-0.25), "-0.25");
        assert_eq!(fixed(-0.001, 2), "0.00");
    }

    #[test]
    fn padding_widens_empty_ranges() {
        assert_eq!(padded(0.0, 0.0, 0.1), (-1.0, 1.0));
        let (lo, hi) = padded(2.0, 2.0, 0.1);
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(padded(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(padded(f64::NAN, 1.0, 0.1), (0.0, 1.0));
    }
}
