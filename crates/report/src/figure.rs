//! A figure rendered twice from one drawing routine: as SVG text and as a PNG image.

use crate::fonts::FAMILY;
use crate::raster::TextBitMap;
use crate::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// What a drawing routine returns: any backend error, boxed.
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// Something that draws itself on any plotters backend.
pub(crate) trait Plot {
    /// Width and height (pixels of the PNG, user units of the SVG).
    fn size(&self) -> (u32, u32);
    /// Draws the plot in `area`, the white page below its title ([`Figure::render`] draws
    /// those).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// One rendered figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name without extension (`camera_path`).
    pub stem: String,
    /// The figure's title (also its caption in the HTML report).
    pub title: String,
    /// Width (pixels of the PNG, user units of the SVG).
    pub width: u32,
    /// Height.
    pub height: u32,
    /// The SVG document.
    pub svg: String,
    /// The PNG file's bytes.
    pub png: Vec<u8>,
}

impl Figure {
    /// Renders `plot` as SVG and PNG.
    pub(crate) fn render(stem: &str, title: &str, plot: &impl Plot) -> Result<Figure, ReportError> {
        crate::fonts::ensure_registered()?;
        let font = crate::fonts::glyphs()?;
        let (width, height) = plot.size();
        let draw_error = |e: Box<dyn std::error::Error + Send + Sync>| ReportError::Draw {
            figure: stem.to_string(),
            reason: e.to_string(),
        };
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            draw_page(plot, title, &root).map_err(draw_error)?;
            root.present().map_err(|e| draw_error(e.into()))?;
        }
        let mut rgb = vec![0u8; width as usize * height as usize * 3];
        {
            let root = TextBitMap::with_buffer(&mut rgb, (width, height), font).into_drawing_area();
            draw_page(plot, title, &root).map_err(draw_error)?;
            root.present().map_err(|e| draw_error(e.into()))?;
        }
        let png = encode_png(&rgb, width, height).map_err(|e| draw_error(e.into()))?;
        Ok(Figure {
            stem: stem.to_string(),
            title: title.to_string(),
            width,
            height,
            svg,
            png,
        })
    }

    /// Writes `dir/<stem>.svg` and `dir/<stem>.png`; returns their paths.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 2], ReportError> {
        let svg = dir.join(format!("{}.svg", self.stem));
        let png = dir.join(format!("{}.png", self.stem));
        crate::write_file(&svg, self.svg.as_bytes())?;
        crate::write_file(&png, &self.png)?;
        Ok([svg, png])
    }
}

/// Font size of a figure's title.
const TITLE_SIZE: u32 = 22;

/// The page of a figure: white, its title on top, the plot below.
fn draw_page<DB: DrawingBackend>(
    plot: &impl Plot,
    title: &str,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(title, (FAMILY, TITLE_SIZE))?;
    plot.draw(&area)
}

/// One figure to render: its file stem, its title and the plot.
pub(crate) type Job<'a, P> = (&'a str, &'a str, &'a P);

/// Renders four independent figures in parallel (each one deterministic), in the given order.
pub(crate) fn render_four<A, B, C, D>(
    a: Job<'_, A>,
    b: Job<'_, B>,
    c: Job<'_, C>,
    d: Job<'_, D>,
) -> Result<Vec<Figure>, ReportError>
where
    A: Plot + Sync,
    B: Plot + Sync,
    C: Plot + Sync,
    D: Plot + Sync,
{
    let ((a, b), (c, d)) = rayon::join(
        || {
            rayon::join(
                || Figure::render(a.0, a.1, a.2),
                || Figure::render(b.0, b.1, b.2),
            )
        },
        || {
            rayon::join(
                || Figure::render(c.0, c.1, c.2),
                || Figure::render(d.0, d.1, d.2),
            )
        },
    );
    Ok(vec![a?, b?, c?, d?])
}

/// 8-bit RGB to PNG (fast compression: figures are mostly flat colour).
fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}
