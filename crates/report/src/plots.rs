//! The kinds of plot of the paper's Figures 3–10, independent of where the data come from:
//! camera paths in 3-D, image trajectories of the points, and stacked time-series panels
//! (control inputs, task errors, pose errors).

use crate::figure::{DrawResult, Plot};
use crate::fonts::FAMILY;
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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

const TITLE_SIZE: u32 = 22;
const AXIS_TITLE_SIZE: u32 = 17;
const LABEL_SIZE: u32 = 14;
const LEGEND_SIZE: u32 = 14;
const GREY: RGBColor = RGBColor(110, 110, 110);

/// Indices `0..n` thinned to at most about `max` (always keeping the last): long runs are
/// plotted from a decimated trajectory so that a figure renders in milliseconds.
pub fn decimated(n: usize, max: usize) -> impl Iterator<Item = usize> {
    let stride = n.div_ceil(max.max(1)).max(1);
    let last = (n > 0 && (n - 1) / stride * stride != n - 1).then(|| n - 1);
    (0..n).step_by(stride).chain(last)
}

/// `lo..hi` widened by `pad` of its span on each side, and to a unit span if it is empty.
fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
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
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// `v` with at most 4 decimals and no trailing zeros (tick labels: 0.6, not 0.6000000000000001).
fn short(v: f64) -> String {
    let s = fixed(v, 4);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The smallest and largest of `values` (NaNs skipped), or None.
fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A six-armed asterisk (✱), the paper's marker of the desired image points.
struct Asterisk<C> {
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

fn asterisk<C>(at: C, radius: f64, colour: RGBColor) -> Asterisk<C> {
    Asterisk {
        at,
        radius,
        style: colour.stroke_width(2),
    }
}

/// Draws the legend of `chart` in its upper-right corner.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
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

/// One camera path: positions of the camera centre in the desired frame (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct PathCurve {
    pub label: String,
    pub colour: RGBColor,
    pub points: Vec<[f64; 3]>,
}

/// Camera paths in 3-D (Figures 3, 5, 7, 9 of the paper): one curve per run, the start of each
/// (○), the goal (the desired camera centre, ✱) and the scene points (grey).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraPaths {
    pub title: String,
    pub curves: Vec<PathCurve>,
    pub goal: [f64; 3],
    pub scene: Vec<[f64; 3]>,
}

impl Plot for CameraPaths {
    fn size(&self) -> (u32, u32) {
        (900, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let area = root.titled(&self.title, (FAMILY, TITLE_SIZE))?;
        // One cube for all three axes, so that lengths and angles are not distorted.
        let all = || {
            self.curves
                .iter()
                .flat_map(|c| c.points.iter())
                .chain(self.scene.iter())
                .chain(std::iter::once(&self.goal))
        };
        let axis_bounds = |k: usize| bounds(all().map(|p| p[k])).unwrap_or((0.0, 1.0));
        let b = [axis_bounds(0), axis_bounds(1), axis_bounds(2)];
        let half = b.iter().map(|(lo, hi)| hi - lo).fold(1e-3, f64::max) * 0.55;
        let range = |k: usize| {
            let mid = 0.5 * (b[k].0 + b[k].1);
            (mid - half)..(mid + half)
        };
        // The camera's y axis points down: draw −y upwards and label it with y.
        let (x_range, y_range, z_range) = (range(0), range(1), range(2));
        let up_range = (-y_range.end)..(-y_range.start);
        let mut chart = ChartBuilder::on(&area).margin(20).build_cartesian_3d(
            x_range.clone(),
            up_range.clone(),
            z_range.clone(),
        )?;
        chart.with_projection(|mut p| {
            p.yaw = 0.65;
            p.pitch = 0.35;
            p.scale = 0.8;
            p.into_matrix()
        });
        let y_label = |v: &f64| fixed(-v, 2);
        let plain = |v: &f64| fixed(*v, 2);
        chart
            .configure_axes()
            .label_style((FAMILY, LABEL_SIZE))
            .light_grid_style(BLACK.mix(0.06))
            .bold_grid_style(BLACK.mix(0.15))
            .axis_panel_style(RGBColor(240, 244, 250).mix(0.6))
            .max_light_lines(2)
            .x_labels(7)
            .y_labels(7)
            .z_labels(7)
            .x_formatter(&plain)
            .y_formatter(&y_label)
            .z_formatter(&plain)
            .draw()?;
        // Axis titles beyond the middle of the edges plotters labels for this view, pushed
        // away from the centre of the box.
        let (x0, x1) = (x_range.start, x_range.end);
        let (u0, u1) = (up_range.start, up_range.end);
        let (z0, z1) = (z_range.start, z_range.end);
        let (xm, um, zm) = (0.5 * (x0 + x1), 0.5 * (u0 + u1), 0.5 * (z0 + z1));
        let plotting = chart.plotting_area();
        let centre = plotting.map_coordinate(&(xm, um, zm));
        let title_style = TextStyle::from((FAMILY, AXIS_TITLE_SIZE))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        for (label, edge_middle, distance) in [
            ("x (m)", (xm, u0, z1), 58.0),
            ("z (m)", (x1, u0, zm), 58.0),
            ("y (m)", (x0, um, z1), 70.0),
        ] {
            let (px, py) = plotting.map_coordinate(&edge_middle);
            let (dx, dy) = (f64::from(px - centre.0), f64::from(py - centre.1));
            let norm = dx.hypot(dy).max(1.0);
            let at = (
                px + (distance * dx / norm) as i32,
                py + (distance * dy / norm) as i32,
            );
            root.draw(&Text::new(label, at, title_style.clone()))?;
        }
        let to_plot = |p: &[f64; 3]| (p[0], -p[1], p[2]);

        if !self.scene.is_empty() {
            chart
                .draw_series(
                    self.scene
                        .iter()
                        .map(|p| Circle::new(to_plot(p), 3, GREY.mix(0.8).filled())),
                )?
                .label("scene points")
                .legend(|(x, y)| Circle::new((x + 10, y), 3, GREY.mix(0.8).filled()));
        }
        // Each path's shadow on the floor of the box helps to read its depth.
        for curve in &self.curves {
            let RGBColor(r, g, b) = curve.colour;
            let tint = |c: u8| 255 - ((255 - u16::from(c)) * 2 / 5) as u8;
            let shadow = RGBColor(tint(r), tint(g), tint(b)).stroke_width(1);
            let floor = curve.points.iter().map(|p| (p[0], u0, p[2]));
            chart.draw_series(LineSeries::new(floor, shadow))?;
        }
        for curve in &self.curves {
            let style = curve.colour.stroke_width(2);
            chart
                .draw_series(LineSeries::new(curve.points.iter().map(to_plot), style))?
                .label(&curve.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        }
        // Drop lines from the start(s) and the goal to the floor, to read their heights.
        let starts: Vec<&[f64; 3]> = self
            .curves
            .iter()
            .filter_map(|c| c.points.first())
            .collect();
        let drop = GREY.mix(0.7).stroke_width(1);
        chart.draw_series(starts.iter().copied().chain([&self.goal]).map(|p| {
            let (x, u, z) = to_plot(p);
            PathElement::new(vec![(x, u, z), (x, u0, z)], drop)
        }))?;
        if !starts.is_empty() {
            chart
                .draw_series(
                    starts
                        .iter()
                        .map(|p| Circle::new(to_plot(p), 6, BLACK.stroke_width(2))),
                )?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 11, y), 6, BLACK.stroke_width(2)));
        }
        chart
            .draw_series(std::iter::once(asterisk(to_plot(&self.goal), 9.0, BLACK)))?
            .label("goal (desired camera)")
            .legend(|(x, y)| asterisk((x + 11, y), 8.0, BLACK));
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

// ---- image trajectories --------------------------------------------------------------------

/// Image trajectories of the points (Figures 4, 6, 8, 10): each point's path in pixels, its
/// initial position (○) and desired position (✱), inside the image border.
#[derive(Debug, Clone, PartialEq)]
pub struct ImagePaths {
    pub title: String,
    pub image_size: (u32, u32),
    /// Per point, the runs of consecutive visible pixels (a gap where it was behind the camera).
    pub tracks: Vec<Vec<Vec<(f64, f64)>>>,
    pub initial: Vec<(f64, f64)>,
    pub desired: Vec<(f64, f64)>,
}

impl Plot for ImagePaths {
    fn size(&self) -> (u32, u32) {
        let (w, h) = self.image_size;
        let aspect = f64::from(h.max(1)) / f64::from(w.max(1));
        let height = (720.0 * aspect + 140.0).clamp(420.0, 1000.0);
        (900, height as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let area = root.titled(&self.title, (FAMILY, TITLE_SIZE))?;
        let (w, h) = (f64::from(self.image_size.0), f64::from(self.image_size.1));
        // The image, widened to the points that left it (up to one image size around it).
        let pixels = || {
            self.tracks
                .iter()
                .flatten()
                .flatten()
                .chain(&self.initial)
                .chain(&self.desired)
        };
        let (u_lo, u_hi) = bounds(pixels().map(|p| p.0)).unwrap_or((0.0, w));
        let (v_lo, v_hi) = bounds(pixels().map(|p| p.1)).unwrap_or((0.0, h));
        let (u_lo, u_hi) = padded(u_lo.min(0.0).max(-w), u_hi.max(w).min(2.0 * w), 0.03);
        let (v_lo, v_hi) = padded(v_lo.min(0.0).max(-h), v_hi.max(h).min(2.0 * h), 0.03);
        // Pixel rows grow downwards: plot −v and label it with v.
        let mut chart = ChartBuilder::on(&area)
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(u_lo..u_hi, -v_hi..-v_lo)?;
        let v_label = |v: &f64| fixed(-v, 0);
        chart
            .configure_mesh()
            .x_desc("u (px)")
            .y_desc("v (px)")
            .y_label_formatter(&v_label)
            .x_label_formatter(&|u: &f64| fixed(*u, 0))
            .label_style((FAMILY, LABEL_SIZE))
            .axis_desc_style((FAMILY, AXIS_TITLE_SIZE))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.1))
            .draw()?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, 0.0), (w, -h)],
                BLACK.mix(0.8).stroke_width(2),
            )))?
            .label("image border")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 6), (x + 22, y + 6)],
                    BLACK.mix(0.8).stroke_width(2),
                )
            });
        for (i, runs) in self.tracks.iter().enumerate() {
            let style = colour(i).stroke_width(2);
            for run in runs {
                let series =
                    chart.draw_series(LineSeries::new(run.iter().map(|&(u, v)| (u, -v)), style))?;
                if i == 0 && std::ptr::eq(run, &runs[0]) {
                    series
                        .label("point trajectories")
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
                }
            }
        }
        chart
            .draw_series(
                self.initial
                    .iter()
                    .enumerate()
                    .map(|(i, &(u, v))| Circle::new((u, -v), 7, colour(i).stroke_width(2))),
            )?
            .label("initial image (○)")
            .legend(|(x, y)| Circle::new((x + 11, y), 6, BLACK.stroke_width(2)));
        chart
            .draw_series(
                self.desired
                    .iter()
                    .map(|&(u, v)| asterisk((u, -v), 8.0, BLACK)),
            )?
            .label("desired image (✱)")
            .legend(|(x, y)| asterisk((x + 11, y), 7.0, BLACK));
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

// ---- time series ---------------------------------------------------------------------------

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
    pub title: String,
    pub x_label: String,
    pub panels: Vec<Panel>,
}

impl Plot for Panels {
    fn size(&self) -> (u32, u32) {
        (900, 120 + 330 * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let area = root.titled(&self.title, (FAMILY, TITLE_SIZE))?;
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
                    .filter_map(|&(t, v)| transform(v).map(|y| (t, y))),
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
    fn tick_labels_are_short() {
        assert_eq!(short(0.6000000000000001), "0.6");
        assert_eq!(short(10.0), "10");
        assert_eq!(short(-0.00001), "0");
        assert_eq!(short(1500.0), "1500");
        assert_eq!(short(-0.25), "-0.25");
        assert_eq!(fixed(-0.001, 2), "0.00");
    }

    #[test]
    fn powers_of_ten_use_superscripts() {
        assert_eq!(power_of_ten(-5.0), "10⁻⁵");
        assert_eq!(power_of_ten(2.0), "10²");
        assert_eq!(power_of_ten(0.0), "10⁰");
        assert_eq!(power_of_ten(12.0), "10¹²");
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
