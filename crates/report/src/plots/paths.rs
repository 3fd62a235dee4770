//! The two plots of where things go: camera paths in 3-D (Figures 3, 5, 7, 9 of the paper) and
//! image trajectories of the points (Figures 4, 6, 8, 10).

use super::{
    asterisk, bounds, colour, fixed, legend, near, padded, AXIS_TITLE_SIZE, GREY, LABEL_SIZE,
};
use crate::figure::{DrawResult, Plot};
use crate::fonts::FAMILY;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    pub curves: Vec<PathCurve>,
    pub goal: [f64; 3],
    pub scene: Vec<[f64; 3]>,
}

impl Plot for CameraPaths {
    fn size(&self) -> (u32, u32) {
        (900, 760)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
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
        let mut chart = ChartBuilder::on(area).margin(20).build_cartesian_3d(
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
            // `at` is a pixel of the whole figure; `area` starts below the title
            let (bx, by) = area.get_base_pixel();
            area.draw(&Text::new(
                label,
                (at.0 - bx, at.1 - by),
                title_style.clone(),
            ))?;
        }
        let to_plot = |p: &[f64; 3]| {
            (
                near(p[0], x_range.start, x_range.end),
                near(-p[1], up_range.start, up_range.end),
                near(p[2], z_range.start, z_range.end),
            )
        };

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

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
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
        let on_image = |u: f64, v: f64| (near(u, u_lo, u_hi), near(-v, -v_hi, -v_lo));
        let mut chart = ChartBuilder::on(area)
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
                let series = chart.draw_series(LineSeries::new(
                    run.iter().map(|&(u, v)| on_image(u, v)),
                    style,
                ))?;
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
                    .map(|(i, &(u, v))| Circle::new(on_image(u, v), 7, colour(i).stroke_width(2))),
            )?
            .label("initial image (○)")
            .legend(|(x, y)| Circle::new((x + 11, y), 6, BLACK.stroke_width(2)));
        chart
            .draw_series(
                self.desired
                    .iter()
                    .map(|&(u, v)| asterisk(on_image(u, v), 8.0, BLACK)),
            )?
            .label("desired image (✱)")
            .legend(|(x, y)| asterisk((x + 11, y), 7.0, BLACK));
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

// ---- time series ---------------------------------------------------------------------------
