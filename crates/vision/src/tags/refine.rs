//! Sub-pixel corners for a detected tag: each edge of the quad located where the grey level
//! crosses halfway between the two sides, a line fitted through those points, and the corners
//! as the lines' intersections.

use image::GrayImage;
use nalgebra::Vector2;

/// The grey level at (x, y), bilinear (pixel centres at whole numbers), None outside.
fn bilinear(image: &GrayImage, x: f64, y: f64) -> Option<f64> {
    let (w, h) = (image.width() as f64, image.height() as f64);
    if !(x >= 0.0 && y >= 0.0 && x < w - 1.0 && y < h - 1.0) {
        return None;
    }
    let (x0, y0) = (x.floor(), y.floor());
    let (ax, ay) = (x - x0, y - y0);
    let at = |dx: u32, dy: u32| f64::from(image.get_pixel(x0 as u32 + dx, y0 as u32 + dy).0[0]);
    let top = at(0, 0) + ax * (at(1, 0) - at(0, 0));
    let bottom = at(0, 1) + ax * (at(1, 1) - at(0, 1));
    Some(top + ay * (bottom - top))
}

/// Samples taken along each edge of a quad.
const EDGE_SAMPLES: usize = 24;
/// Cells narrower than this (pixels) are left to the library: too few pixels across.
const MIN_CELL_PX: f64 = 2.0;

/// The quad's corners again, each the intersection of its two edges refined to sub-pixel
/// accuracy: along each edge, the point where the grey level crosses halfway between the
/// inside and the outside (measured across the edge at its samples), then a least-squares
/// line through those points. None when an edge cannot be measured (too close to the border,
/// too little contrast), and the library's corners stand.
///
/// `cells` is the quad's side in cells (the family's width at the border): the two sides of an
/// edge are sampled half a cell in and out (the middles of the border cells on either side),
/// and the edge is sought within half a cell of the library's.
pub(super) fn refine_quad(
    image: &GrayImage,
    corners: &[Vector2<f64>; 4],
    cells: u32,
) -> Option<[Vector2<f64>; 4]> {
    let centre = corners.iter().sum::<Vector2<f64>>() / 4.0;
    let side = (0..4)
        .map(|i| (corners[(i + 1) % 4] - corners[i]).norm())
        .sum::<f64>()
        / 4.0;
    let cell = side / f64::from(cells.max(1));
    if cell < MIN_CELL_PX {
        return None;
    }
    let reach = 0.5 * cell;
    // each edge as a line (point, unit direction), corner i to corner i + 1
    let mut lines = [(Vector2::zeros(), Vector2::zeros()); 4];
    for (i, line) in lines.iter_mut().enumerate() {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        let along = (b - a).normalize();
        let mut normal = Vector2::new(-along.y, along.x);
        if normal.dot(&(centre - a)) > 0.0 {
            normal = -normal; // outwards
        }
        let mut points = Vec::with_capacity(EDGE_SAMPLES);
        for k in 0..EDGE_SAMPLES {
            let f = 0.15 + 0.7 * (k as f64 + 0.5) / EDGE_SAMPLES as f64;
            let p = a + f * (b - a);
            let inside = bilinear(image, p.x - reach * normal.x, p.y - reach * normal.y)?;
            let outside = bilinear(image, p.x + reach * normal.x, p.y + reach * normal.y)?;
            if (outside - inside).abs() < 20.0 {
                continue; // no edge here (a reversed-border family is light inside)
            }
            let half = 0.5 * (inside + outside);
            // the first crossing of the half level from inside to outside, 0.05 px steps
            let steps = (2.0 * reach / 0.05) as usize;
            let mut previous: Option<(f64, f64)> = None;
            for s in 0..=steps {
                let d = -reach + s as f64 * 0.05;
                let q = p + d * normal;
                let v = bilinear(image, q.x, q.y)?;
                if let Some((d0, v0)) = previous {
                    if (v0 - half) * (v - half) <= 0.0 && v != v0 {
                        let t = (half - v0) / (v - v0);
                        points.push(p + (d0 + t * (d - d0)) * normal);
                        break;
                    }
                }
                previous = Some((d, v));
            }
        }
        if points.len() < EDGE_SAMPLES / 2 {
            return None;
        }
        // total least squares: the line through the mean along the principal direction
        let mean = points.iter().sum::<Vector2<f64>>() / points.len() as f64;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for q in &points {
            let d = q - mean;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            syy += d.y * d.y;
        }
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        *line = (mean, Vector2::new(angle.cos(), angle.sin()));
    }
    let mut refined = [Vector2::zeros(); 4];
    for (i, corner) in refined.iter_mut().enumerate() {
        // corner i lies on edges i − 1 and i
        let (p, u) = lines[(i + 3) % 4];
        let (q, v) = lines[i];
        let det = u.x * (-v.y) - u.y * (-v.x);
        if det.abs() < 1e-6 {
            return None;
        }
        let r = q - p;
        let t = (r.x * (-v.y) - r.y * (-v.x)) / det;
        *corner = p + t * u;
        if (*corner - corners[i]).norm() > 2.0 {
            return None; // not the same corner: keep the library's
        }
    }
    Some(refined)
}
