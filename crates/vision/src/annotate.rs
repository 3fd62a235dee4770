//! Frames for people: a grey frame with the tracked points (green crosses) and their desired
//! positions (red circles) drawn on it, and an animated GIF of a run.

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, GrayImage, Rgb, RgbImage, RgbaImage};
use imageproc::drawing::{draw_cross_mut, draw_hollow_circle_mut, draw_line_segment_mut};
use nalgebra::Vector2;
use std::io::Write;

const TRACKED: Rgb<u8> = Rgb([0, 200, 0]);
const DESIRED: Rgb<u8> = Rgb([230, 0, 0]);

/// The frame in colour with each tracked point (a cross, None = lost: nothing drawn) joined by
/// a line to its desired position (a circle).
pub fn annotate(
    frame: &GrayImage,
    tracked: &[Option<Vector2<f64>>],
    desired: &[Vector2<f64>],
) -> RgbImage {
    let mut out = RgbImage::from_fn(frame.width(), frame.height(), |x, y| {
        let g = frame.get_pixel(x, y).0[0];
        Rgb([g, g, g])
    });
    for d in desired {
        draw_hollow_circle_mut(
            &mut out,
            (d.x.round() as i32, d.y.round() as i32),
            6,
            DESIRED,
        );
    }
    for (id, t) in tracked.iter().enumerate() {
        let Some(t) = t else { continue };
        if let Some(d) = desired.get(id) {
            draw_line_segment_mut(
                &mut out,
                (t.x as f32, t.y as f32),
                (d.x as f32, d.y as f32),
                Rgb([240, 160, 0]),
            );
        }
        draw_cross_mut(&mut out, TRACKED, t.x.round() as i32, t.y.round() as i32);
    }
    out
}

/// The frame in colour with each measured point drawn by its status: a green cross when
/// tracked, cyan when reacquired, orange when cut by the image border, with a circle of the
/// point's size (`radius`, pixels; at least 4); a lost point (no position) is not drawn.
pub fn annotate_points(
    frame: &GrayImage,
    points: &[(crate::PointStatus, Option<Vector2<f64>>)],
    radius: &[f64],
) -> RgbImage {
    use crate::PointStatus;
    let mut out = RgbImage::from_fn(frame.width(), frame.height(), |x, y| {
        let g = frame.get_pixel(x, y).0[0];
        Rgb([g, g, g])
    });
    for (id, (status, p)) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let colour = match status {
            PointStatus::Tracked => TRACKED,
            PointStatus::Reacquired | PointStatus::New => Rgb([0, 200, 230]),
            PointStatus::Clipped | PointStatus::Lost => Rgb([250, 150, 0]),
        };
        let (x, y) = (p.x.round() as i32, p.y.round() as i32);
        let r = radius.get(id).copied().unwrap_or(4.0).max(4.0).round() as i32;
        draw_hollow_circle_mut(&mut out, (x, y), r, colour);
        draw_cross_mut(&mut out, colour, x, y);
    }
    out
}

/// Writes `frames` as an animated GIF looping forever, `delay_ms` per frame.
pub fn write_gif(
    w: impl Write,
    frames: impl IntoIterator<Item = RgbImage>,
    delay_ms: u32,
) -> image::ImageResult<()> {
    let mut encoder = GifEncoder::new_with_speed(w, 10);
    encoder.set_repeat(Repeat::Infinite)?;
    for f in frames {
        let rgba: RgbaImage = image::DynamicImage::ImageRgb8(f).into_rgba8();
        encoder.encode_frame(Frame::from_parts(
            rgba,
            0,
            0,
            Delay::from_numer_denom_ms(delay_ms, 1),
        ))?;
    }
    Ok(())
}
