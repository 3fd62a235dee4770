//! Synthetic camera images of the paper's target (§6.1): black disks on a white sheet, each disk
//! centred at its 3-D point, drawn as its true perspective image, anti-aliased, with optional
//! optical blur, a brightness change and Gaussian sensor noise.
//!
//! Disk orientation: every disk lies in a plane **parallel to the desired image plane** (its
//! normal is the optical axis of the desired camera Fd), like stickers on boards that face the
//! desired camera. At the desired pose each disk is then imaged as a circle whose centre is
//! exactly the projection of the disk centre; at any other pose it is an ellipse whose centre is
//! slightly off (see [`disk_ellipse_centre`]).
//!
//! The image of a disk is computed through the homography of its plane: a point (a, b) of the
//! disk plane (metres, in an orthonormal frame centred at the disk centre C with in-plane axes
//! e₁, e₂) is imaged at p ≃ H (a, b, 1)ᵀ with H = K [R e₁  R e₂  R C + t] (eq. 2 applied to
//! X = C + a e₁ + b e₂). A pixel p lies in the disk when a² + b² ≤ r² for (a, b, ·) ≃ H⁻¹ p.
//! The disk's boundary is the conic H⁻ᵀ diag(1, 1, −r²) H⁻¹ (the projection of a 3-D circle).

use crate::error::{in_interval, invalid, non_negative, SettingError};
use geometry::{Camera, Mat3, Pose, Vec3};
use image::GrayImage;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Sub-samples per axis for the pixels that an edge crosses.
const SUPERSAMPLE: usize = 4;
/// Points on the boundary circle used for the bounding box of its image.
const BOUNDARY_SAMPLES: usize = 64;
/// A disk whose boundary comes closer than this to the camera plane (metres) is not drawn.
const MIN_DEPTH_M: f64 = 1e-3;

/// A flat disk in the scene (frame Fd).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre (metres, frame Fd).
    pub centre: Vec3,
    /// Unit normal of its plane (frame Fd).
    pub normal: Vec3,
    /// Radius (metres).
    pub radius: f64,
}

impl Disk {
    /// A disk parallel to the desired image plane (normal = optical axis of Fd).
    pub fn facing_desired(centre: Vec3, radius: f64) -> Self {
        Disk {
            centre,
            normal: Vec3::z(),
            radius,
        }
    }

    /// Two unit vectors orthogonal to the normal and to each other.
    fn plane_axes(&self) -> (Vec3, Vec3) {
        let n = self.normal.normalize();
        let helper = if n.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let e1 = n.cross(&helper).normalize();
        (e1, n.cross(&e1))
    }

    /// H = K [R e₁  R e₂  R C + t]: disk-plane coordinates (a, b, 1) to homogeneous pixels, for a
    /// camera at `camera_from_desired`.
    pub fn plane_to_image(&self, camera: &Camera, camera_from_desired: &Pose) -> Mat3 {
        let (e1, e2) = self.plane_axes();
        let r = camera_from_desired.rotation;
        let c = camera_from_desired.transform(&self.centre);
        camera.k() * Mat3::from_columns(&[r * e1, r * e2, c])
    }
}

/// The centre of the ellipse that a disk projects to (the pole of the line at infinity with
/// respect to the image conic C = H⁻ᵀ diag(1, 1, −r²) H⁻¹: c ≃ C⁻¹ (0, 0, 1)ᵀ = H diag(1, 1,
/// −1/r²) Hᵀ (0, 0, 1)ᵀ). This is where an intensity centroid lands on a clean image; it differs
/// from the projection of the disk centre unless the disk is parallel to the image plane.
pub fn disk_ellipse_centre(
    camera: &Camera,
    camera_from_desired: &Pose,
    disk: &Disk,
) -> Option<Vector2<f64>> {
    let h = disk.plane_to_image(camera, camera_from_desired);
    let r2 = disk.radius * disk.radius;
    let dual = h * Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0 / r2)) * h.transpose();
    let c = dual * Vec3::z();
    (c.z.abs() > f64::EPSILON * c.norm()).then(|| Vector2::new(c.x / c.z, c.y / c.z))
}

/// A frame range in which one disk is hidden (an occluder passes in front of it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occlusion {
    /// The point id of the hidden disk.
    pub point: usize,
    /// First hidden frame (control iteration).
    pub from: usize,
    /// First frame visible again.
    pub to: usize,
}

/// How the camera images the target (the `[render]` table of a scenario).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Radius of every disk (metres). The default 7 mm keeps the offset between the ellipse
    /// centre and the projected disk centre below 0.05 px on the Table 1 cases.
    pub disk_radius_m: f64,
    /// Grey level of the white sheet.
    pub background: f64,
    /// Grey level of the black disks.
    pub foreground: f64,
    /// Brightness change: every grey level I becomes gain·I + offset (then noise, then clamping).
    pub gain: f64,
    /// The offset of the brightness change (grey levels).
    pub offset: f64,
    /// Standard deviation of the optical blur (pixels, Gaussian kernel); 0 = sharp.
    pub blur_sigma_px: f64,
    /// Standard deviation of the sensor noise (grey levels, Gaussian, independent per pixel).
    pub noise_sigma: f64,
    /// Seed of the sensor noise (ChaCha8).
    pub seed: u64,
    /// Disks hidden during some frames.
    pub occlusions: Vec<Occlusion>,
    /// The textured boxes of the corner-feature scene (`--images corners`); empty: three drink
    /// boxes of 10 × 20 × 7 cm 0.8–1 m in front of the desired camera (§6.3).
    pub boxes: Vec<crate::texture::BoxSpec>,
    /// The AprilTags of `--images apriltag` (`[[render.tags]]`); their corners are the points.
    pub tags: Vec<crate::TagSpec>,
    /// The family of those tags.
    pub tag_family: crate::TagFamily,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            disk_radius_m: 0.007,
            background: 235.0,
            foreground: 20.0,
            gain: 1.0,
            offset: 0.0,
            blur_sigma_px: 0.0,
            noise_sigma: 0.0,
            seed: 1,
            occlusions: Vec::new(),
            boxes: Vec::new(),
            tags: Vec::new(),
            tag_family: crate::TagFamily::Tag36h11,
        }
    }
}

impl RenderSettings {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), SettingError> {
        let grey = |name: &'static str, x: f64| {
            if (0.0..=255.0).contains(&x) {
                Ok(())
            } else {
                invalid(name, format!("must be a grey level in [0, 255] (got {x})"))
            }
        };
        use geometry::Interval;
        in_interval(
            "disk_radius_m",
            self.disk_radius_m,
            Interval::positive(10.0),
        )?;
        in_interval("gain", self.gain, Interval::positive(100.0))?;
        in_interval("offset", self.offset, Interval::symmetric(255.0))?;
        in_interval(
            "noise_sigma",
            self.noise_sigma,
            Interval::non_negative(255.0),
        )?;
        grey("background", self.background)?;
        grey("foreground", self.foreground)?;
        if self.background - self.foreground < 10.0 {
            return invalid(
                "foreground",
                format!(
                    "must be at least 10 grey levels darker than background (got {} vs {})",
                    self.foreground, self.background
                ),
            );
        }
        non_negative("blur_sigma_px", self.blur_sigma_px)?;
        if self.blur_sigma_px > 20.0 {
            return invalid(
                "blur_sigma_px",
                format!("must be at most 20 (got {})", self.blur_sigma_px),
            );
        }
        for b in &self.boxes {
            b.validate()?;
        }
        for t in &self.tags {
            t.validate(self.tag_family)?;
        }
        for o in &self.occlusions {
            if o.from >= o.to {
                return invalid(
                    "occlusions",
                    format!("from must be before to (got {}..{})", o.from, o.to),
                );
            }
        }
        Ok(())
    }

    /// Whether disk `point` is hidden in frame `frame`.
    pub fn is_occluded(&self, point: usize, frame: usize) -> bool {
        self.occlusions
            .iter()
            .any(|o| o.point == point && (o.from..o.to).contains(&frame))
    }
}

/// An axis-aligned pixel rectangle [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// The camera's sensor model of [`RenderSettings`]: optical blur (separable Gaussian), then the
/// brightness change gain·I + offset, then Gaussian noise (ChaCha8 from the settings' seed), then
/// rounding and clamping to 0–255. Shared by every renderer; keeps its scratch buffers, so a frame
/// allocates nothing once they have grown.
#[derive(Debug, Clone)]
pub struct Sensor {
    blur_kernel: Vec<f32>,
    blur_rows: Vec<f32>,
    gain: f32,
    offset: f32,
    noise_sigma: f32,
    rng: ChaCha8Rng,
}

impl Sensor {
    /// The sensor of `settings` (which must be valid, [`RenderSettings::validate`]).
    pub fn new(settings: &RenderSettings) -> Self {
        Sensor {
            blur_kernel: gaussian_kernel(settings.blur_sigma_px),
            blur_rows: Vec::new(),
            gain: settings.gain as f32,
            offset: settings.offset as f32,
            noise_sigma: settings.noise_sigma as f32,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
        }
    }

    /// Whether the optical blur is on (then the scene is drawn sharp first).
    pub fn blurs(&self) -> bool {
        !self.blur_kernel.is_empty()
    }

    /// The sensor's image of the whole `sharp` image into `out` (same size).
    pub fn expose(&mut self, sharp: &GrayImage, out: &mut GrayImage) {
        let (w, h) = sharp.dimensions();
        if out.dimensions() != (w, h) {
            *out = GrayImage::new(w, h);
        }
        let all = Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        };
        self.blur(sharp, out, &[all]);
        self.degrade(out);
    }

    /// `out` = `sharp` blurred inside `rects` (grown by the kernel's radius; elsewhere `sharp` is
    /// taken to be uniform, so blurring changes nothing there). A no-op without blur.
    fn blur(&mut self, sharp: &GrayImage, out: &mut GrayImage, rects: &[Rect]) {
        if !self.blurs() {
            out.copy_from_slice(sharp);
            return;
        }
        let (w, h) = sharp.dimensions();
        out.copy_from_slice(sharp);
        let radius = (self.blur_kernel.len() / 2) as u32;
        for rect in rects {
            let grown = Rect {
                x0: rect.x0.saturating_sub(radius),
                y0: rect.y0.saturating_sub(radius),
                x1: (rect.x1 + radius).min(w),
                y1: (rect.y1 + radius).min(h),
            };
            blur_rect(sharp, out, grown, &self.blur_kernel, &mut self.blur_rows);
        }
    }

    /// The brightness change and the noise, in place.
    fn degrade(&mut self, out: &mut GrayImage) {
        let (gain, offset, sigma) = (self.gain, self.offset, self.noise_sigma);
        if gain == 1.0 && offset == 0.0 && sigma <= 0.0 {
            return;
        }
        for p in out.iter_mut() {
            let mut x = gain * *p as f32 + offset;
            if sigma > 0.0 {
                let n: f32 = StandardNormal.sample(&mut self.rng);
                x += sigma * n;
            }
            *p = (x.clamp(0.0, 255.0) + 0.5) as u8;
        }
    }
}

/// Renders images of a set of disks; holds the noise stream and scratch buffers so that a frame
/// allocates nothing once the buffers have grown.
#[derive(Debug, Clone)]
pub struct DiskRenderer {
    camera: Camera,
    disks: Vec<Disk>,
    settings: RenderSettings,
    sensor: Sensor,
    sharp: GrayImage,
    boxes: Vec<Rect>,
}

impl DiskRenderer {
    /// A renderer for `disks` (frame Fd) seen by `camera`. `settings` must be valid
    /// ([`RenderSettings::validate`]).
    pub fn new(camera: Camera, disks: Vec<Disk>, settings: RenderSettings) -> Self {
        DiskRenderer {
            sensor: Sensor::new(&settings),
            sharp: GrayImage::new(camera.width, camera.height),
            camera,
            disks,
            settings,
            boxes: Vec::new(),
        }
    }

    /// The paper's target: a disk of the settings' radius at each point, parallel to the
    /// desired image plane.
    pub fn target(camera: Camera, points: &[Vec3], settings: RenderSettings) -> Self {
        let disks = points
            .iter()
            .map(|p| Disk::facing_desired(*p, settings.disk_radius_m))
            .collect();
        DiskRenderer::new(camera, disks, settings)
    }

    /// The camera the images are rendered with.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The disks, by point id.
    pub fn disks(&self) -> &[Disk] {
        &self.disks
    }

    /// The settings the images are rendered with.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// A new image of the camera's size.
    pub fn blank_image(&self) -> GrayImage {
        GrayImage::new(self.camera.width, self.camera.height)
    }

    /// Renders frame `frame` seen from `desired_from_camera` into `out` (resized if needed).
    /// Disks occluded in that frame, seen edge-on or reaching behind the camera are not drawn.
    pub fn render(&mut self, desired_from_camera: &Pose, frame: usize, out: &mut GrayImage) {
        let (w, h) = (self.camera.width, self.camera.height);
        if self.sharp.dimensions() != (w, h) {
            self.sharp = GrayImage::new(w, h);
        }
        if out.dimensions() != (w, h) {
            *out = GrayImage::new(w, h);
        }
        let camera_from_desired = desired_from_camera.inverse();
        let s = &self.settings;
        let background = s.background as f32;
        let foreground = s.foreground as f32;
        let blurred = self.sensor.blurs();
        let target: &mut GrayImage = if blurred { &mut self.sharp } else { out };
        target.fill(background.round() as u8);
        self.boxes.clear();
        for (id, disk) in self.disks.iter().enumerate() {
            if s.is_occluded(id, frame) {
                continue;
            }
            if let Some(rect) =
                draw_disk(target, &self.camera, &camera_from_desired, disk, foreground)
            {
                self.boxes.push(rect);
            }
        }
        if blurred {
            // only around the disks: the sheet is uniform elsewhere
            self.sensor.blur(&self.sharp, out, &self.boxes);
        }
        self.sensor.degrade(out);
    }
}

/// Draws one disk over `image` with the grey level `foreground`, the coverage of each pixel
/// (for the pixels an edge crosses: the mean over a 4×4 grid of sub-pixels of each sub-pixel's
/// coverage by the edge's tangent line, clamp(½ − d/s) with d the signed distance of its centre
/// to the boundary and s the sub-pixel size — smooth in the pose, unlike a count of inside
/// samples, so that the measured centroids move continuously with the camera) blending it with
/// what is there. Returns the pixel rectangle touched, None if nothing was drawn.
fn draw_disk(
    image: &mut GrayImage,
    camera: &Camera,
    camera_from_desired: &Pose,
    disk: &Disk,
    foreground: f32,
) -> Option<Rect> {
    let (e1, e2) = disk.plane_axes();
    // Bounding box of the boundary's image (padded by 2 px for the chords between samples).
    let (mut u_min, mut u_max, mut v_min, mut v_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for k in 0..BOUNDARY_SAMPLES {
        let phi = k as f64 * std::f64::consts::TAU / BOUNDARY_SAMPLES as f64;
        let x_d = disk.centre + disk.radius * (phi.cos() * e1 + phi.sin() * e2);
        let x_c = camera_from_desired.transform(&x_d);
        if x_c.z < MIN_DEPTH_M {
            return None;
        }
        let p = camera.to_pixel(&x_c);
        u_min = u_min.min(p.x);
        u_max = u_max.max(p.x);
        v_min = v_min.min(p.y);
        v_max = v_max.max(p.y);
    }
    let (w, h) = image.dimensions();
    // Pixel (i, j) covers [i − ½, i + ½] × [j − ½, j + ½] (its centre has integer coordinates).
    let clip = |x: f64, n: u32| (x.max(0.0).min(n as f64)) as u32;
    let rect = Rect {
        x0: clip((u_min - 2.0).floor(), w),
        y0: clip((v_min - 2.0).floor(), h),
        x1: clip((u_max + 3.0).floor(), w),
        y1: clip((v_max + 3.0).floor(), h),
    };
    if rect.x0 >= rect.x1 || rect.y0 >= rect.y1 {
        return None;
    }
    let g = disk
        .plane_to_image(camera, camera_from_desired)
        .try_inverse()?;
    let r = disk.radius;
    let step = 1.0 / SUPERSAMPLE as f64;
    let first = -0.5 + 0.5 * step;
    // Coverage of the sub-pixel centred at (u, v) (side `step`), `grad` = |∇ρ| in metres per
    // pixel at the pixel's centre.
    let sub_coverage = |u: f64, v: f64, grad: f64| {
        let q = g * Vec3::new(u, v, 1.0);
        if q.z <= 0.0 {
            return 0.0;
        }
        let rho = (q.x * q.x + q.y * q.y).sqrt() / q.z;
        (0.5 - (rho - r) / (grad * step)).clamp(0.0, 1.0)
    };
    let samples = (SUPERSAMPLE * SUPERSAMPLE) as f32;
    let stride = w as usize;
    let buf: &mut [u8] = image;
    for y in rect.y0..rect.y1 {
        let v = y as f64;
        for x in rect.x0..rect.x1 {
            let u = x as f64;
            let q = g * Vec3::new(u, v, 1.0);
            let coverage = if q.z <= 0.0 {
                0.0
            } else {
                let (a, b) = (q.x / q.z, q.y / q.z);
                let rho = (a * a + b * b).sqrt();
                // |∇ρ| (metres per pixel) from ∂a/∂u = (G₀₀ − a G₂₀)/q_z, etc.
                let (au, bu) = (
                    (g[(0, 0)] - a * g[(2, 0)]) / q.z,
                    (g[(1, 0)] - b * g[(2, 0)]) / q.z,
                );
                let (av, bv) = (
                    (g[(0, 1)] - a * g[(2, 1)]) / q.z,
                    (g[(1, 1)] - b * g[(2, 1)]) / q.z,
                );
                let grad = if rho > 0.0 {
                    (((a * au + b * bu).powi(2) + (a * av + b * bv).powi(2)).sqrt()) / rho
                } else {
                    0.0
                };
                let distance_px = if grad > 0.0 {
                    (rho - r) / grad
                } else {
                    f64::NEG_INFINITY
                };
                if distance_px <= -1.0 {
                    1.0
                } else if distance_px >= 1.0 {
                    0.0
                } else {
                    let mut sum = 0.0;
                    for sy in 0..SUPERSAMPLE {
                        let vs = v + first + sy as f64 * step;
                        for sx in 0..SUPERSAMPLE {
                            sum += sub_coverage(u + first + sx as f64 * step, vs, grad);
                        }
                    }
                    sum as f32 / samples
                }
            };
            if coverage > 0.0 {
                let p = &mut buf[y as usize * stride + x as usize];
                let old = *p as f32;
                *p = (old + coverage * (foreground - old)).round() as u8;
            }
        }
    }
    Some(rect)
}

/// A normalized Gaussian kernel of standard deviation `sigma` (radius ⌈3σ⌉); empty for σ = 0.
fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return Vec::new();
    }
    let radius = (3.0 * sigma).ceil() as i64;
    let mut k: Vec<f32> = (-radius..=radius)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|x| *x /= sum);
    k
}

/// Separable Gaussian blur of `src` inside `rect`, written to `dst` (reads clamp at the image
/// border). `rows` is scratch.
fn blur_rect(
    src: &GrayImage,
    dst: &mut GrayImage,
    rect: Rect,
    kernel: &[f32],
    rows: &mut Vec<f32>,
) {
    let (w, h) = src.dimensions();
    let radius = (kernel.len() / 2) as i64;
    let rw = (rect.x1 - rect.x0) as usize;
    // Horizontal pass over the rows rect.y0 − radius .. rect.y1 + radius (clamped).
    let y_lo = (rect.y0 as i64 - radius).max(0);
    let y_hi = (rect.y1 as i64 + radius).min(h as i64);
    let n_rows = (y_hi - y_lo) as usize;
    // scratch: the horizontally blurred rows, then one output row
    rows.clear();
    rows.resize(n_rows * rw + rw, 0.0);
    let (rows, column) = rows.split_at_mut(n_rows * rw);
    let src_buf: &[u8] = src;
    let taps = kernel.len();
    for (ry, y) in (y_lo..y_hi).enumerate() {
        let row = &src_buf[y as usize * w as usize..(y as usize + 1) * w as usize];
        for rx in 0..rw {
            let x = rect.x0 as i64 + rx as i64;
            let mut acc = 0.0;
            if x >= radius && x + radius < w as i64 {
                // interior: no clamping
                let window = &row[(x - radius) as usize..(x - radius) as usize + taps];
                for (kv, p) in kernel.iter().zip(window) {
                    acc += kv * *p as f32;
                }
            } else {
                for (k, kv) in kernel.iter().enumerate() {
                    let xs = (x + k as i64 - radius).clamp(0, w as i64 - 1) as usize;
                    acc += kv * row[xs] as f32;
                }
            }
            rows[ry * rw + rx] = acc;
        }
    }
    let dst_w = w as usize;
    let dst_buf: &mut [u8] = dst;
    for y in rect.y0..rect.y1 {
        // a row of the output at a time: an axpy of the kernel's rows (vectorizes)
        column.iter_mut().for_each(|c| *c = 0.0);
        for (k, kv) in kernel.iter().enumerate() {
            let ys = (y as i64 + k as i64 - radius).clamp(y_lo, y_hi - 1);
            let src = &rows[(ys - y_lo) as usize * rw..(ys - y_lo + 1) as usize * rw];
            for (c, r) in column.iter_mut().zip(src) {
                *c += kv * r;
            }
        }
        let dst = &mut dst_buf[y as usize * dst_w + rect.x0 as usize..][..rw];
        for (d, c) in dst.iter_mut().zip(column.iter()) {
            // a blur of grey levels stays in [0, 255]; `as` saturates anyway
            *d = (c + 0.5) as u8;
        }
    }
}

#[cfg(test)]
mod tests;
