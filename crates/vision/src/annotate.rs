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
