//! Textured planar faces (the paper's drink boxes of §6.3 are such faces): a smooth random
//! texture mapped on 3-D quadrilaterals, rendered through each face's homography with a depth
//! test, for corner features and their tracking.

use crate::error::{invalid, SettingError};
use geometry::{Camera, Mat3, Pose, Vec3};
use image::GrayImage;
use nalgebra::Rotation3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A grey texture, sampled bilinearly.
#[derive(Debug, Clone)]
pub struct Texture {
    w: usize,
    h: usize,
    /// (w + 2) × (h + 2) texels: the texture with a one-texel border copied from the opposite
    /// side (it wraps around), so that a bilinear sample anywhere in [0, 1]² needs no test.
    padded: Vec<f32>,
}

impl Texture {
    /// Uniform random texels smoothed by a Gaussian of `sigma` texels and stretched to the grey
    /// levels 20–235: corner-like blobs at the scale of `sigma`.
    pub fn random(w: usize, h: usize, sigma: f64, seed: u64) -> Texture {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
        let radius = (3.0 * sigma).ceil() as isize;
        let kernel: Vec<f32> = (-radius..=radius)
            .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
            .collect();
        let sum: f32 = kernel.iter().sum();
        let blur = |src: &[f32], horizontal: bool| -> Vec<f32> {
            let mut out = vec![0.0; w * h];
            for y in 0..h {
                for x in 0..w {
                    let mut acc = 0.0;
                    for (k, kv) in kernel.iter().enumerate() {
                        let o = k as isize - radius;
                        // the texture wraps around, so it has no border
                        let (xs, ys) = if horizontal {
                            ((x as isize + o).rem_euclid(w as isize) as usize, y)
                        } else {
                            (x, (y as isize + o).rem_euclid(h as isize) as usize)
                        };
                        acc += kv * src[ys * w + xs];
                    }
                    out[y * w + x] = acc / sum;
                }
            }
            out
        };
        let smooth = blur(&blur(&noise, true), false);
        let (lo, hi) = smooth
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let texels: Vec<f32> = smooth
            .iter()
            .map(|&x| 20.0 + 215.0 * (x - lo) / (hi - lo).max(1e-6))
            .collect();
        Texture::from_texels(w, h, &texels)
    }

    /// A `w` × `h` texture of these grey levels (row-major, row 0 at t = 0); it wraps around
    /// at its edges like [`Texture::random`]'s.
    pub fn from_texels(w: usize, h: usize, texels: &[f32]) -> Texture {
        assert_eq!(texels.len(), w * h, "w·h texels");
        let pw = w + 2;
        let mut padded = vec![0.0; pw * (h + 2)];
        for py in 0..h + 2 {
            let y = (py + h - 1) % h;
            for px in 0..pw {
                padded[py * pw + px] = texels[y * w + (px + w - 1) % w];
            }
        }
        Texture { w, h, padded }
    }

    /// The grey level at texture coordinates (s, t) ∈ [0, 1]² (bilinear, wrapping).
    pub fn sample(&self, s: f64, t: f64) -> f32 {
        // texel centres at (i + ½)/w; in the padded texture texel i is at i + 1, so the sample
        // at s sits between padded texels ⌊s·w + ½⌋ and the next one, both inside for
        // s ∈ [0, 1] (the casts truncate non-negative values, and saturate anything else into
        // the border below)
        let x = (s * self.w as f64 + 0.5).clamp(0.0, self.w as f64 + 0.5);
        let y = (t * self.h as f64 + 0.5).clamp(0.0, self.h as f64 + 0.5);
        // (through i32: f64 ↔ i32 conversions are single instructions, f64 ↔ usize are not)
        let (x0, y0) = (x as i32, y as i32);
        let (ax, ay) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let pw = self.w + 2;
        let k = y0 as usize * pw + x0 as usize;
        let v = &self.padded[k..k + pw + 2];
        let top = v[0] + ax * (v[1] - v[0]);
        let bottom = v[pw] + ax * (v[pw + 1] - v[pw]);
        top + ay * (bottom - top)
    }
}

/// A textured parallelogram: the points `origin + s·edge_s + t·edge_t`, (s, t) ∈ [0, 1]², in Fd.
#[derive(Debug, Clone)]
pub struct TexturedFace {
    /// A corner of the face (Fd, metres).
    pub origin: Vec3,
    /// The edge along which s grows (metres).
    pub edge_s: Vec3,
    /// The edge along which t grows (metres).
    pub edge_t: Vec3,
    /// The face's texture, (s, t) ∈ [0, 1]² mapped onto it.
    pub texture: Texture,
    /// For a face of a closed solid (a box), its outward normal: the face is seen only from
    /// that side, so a camera behind it skips it (back-face culling; the depth test would hide
    /// it anyway). None: seen from both sides.
    pub outward: Option<Vec3>,
}

impl TexturedFace {
    /// H = K [R e_s  R e_t  R o + t]: face coordinates (s, t, 1) to homogeneous pixels; its
    /// third row gives the depth.
    pub fn face_to_image(&self, camera: &Camera, camera_from_desired: &Pose) -> Mat3 {
        let r = camera_from_desired.rotation;
        camera.k()
            * Mat3::from_columns(&[
                r * self.edge_s,
                r * self.edge_t,
                camera_from_desired.transform(&self.origin),
            ])
    }

    /// The pixel of face point (s, t) seen from `desired_from_camera`, None behind the camera.
    pub fn pixel_of(
        &self,
        camera: &Camera,
        desired_from_camera: &Pose,
        s: f64,
        t: f64,
    ) -> Option<nalgebra::Vector2<f64>> {
        let x = desired_from_camera
            .inverse()
            .transform(&(self.origin + s * self.edge_s + t * self.edge_t));
        camera.project(&x)
    }

    /// The face coordinates (s, t) seen at pixel `p` from `desired_from_camera`, if the ray
    /// meets the face in front of the camera.
    pub fn coordinates_at(
        &self,
        camera: &Camera,
        desired_from_camera: &Pose,
        p: &nalgebra::Vector2<f64>,
    ) -> Option<(f64, f64)> {
        let g = self
            .face_to_image(camera, &desired_from_camera.inverse())
            .try_inverse()?;
        let q = g * Vec3::new(p.x, p.y, 1.0);
        (q.z > 0.0)
            .then(|| (q.x / q.z, q.y / q.z))
            .filter(|(s, t)| (0.0..=1.0).contains(s) && (0.0..=1.0).contains(t))
    }
}

/// A box (cuboid) with a random texture on each face, for corner features (a `[[render.boxes]]`
/// entry of a scenario).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Centre in the desired camera's frame Fd (metres).
    pub centre: [f64; 3],
    /// Width (x), height (y) and depth (z) before the yaw (metres).
    pub size: [f64; 3],
    /// Rotation about the vertical axis y of Fd (degrees).
    #[serde(default)]
    pub yaw_deg: f64,
    /// Size of a texel of the random texture (millimetres); the texture is smooth at twice it.
    #[serde(default = "default_texel_mm")]
    pub texel_mm: f64,
}

fn default_texel_mm() -> f64 {
    1.0
}

/// Most texels of one face (memory bound: 16 MB of f32).
const MAX_FACE_TEXELS: f64 = 4e6;

impl BoxSpec {
    /// A box of `size` at `centre` turned by `yaw_deg`, with 1 mm texels.
    pub fn new(centre: [f64; 3], size: [f64; 3], yaw_deg: f64) -> Self {
        BoxSpec {
            centre,
            size,
            yaw_deg,
            texel_mm: default_texel_mm(),
        }
    }

    /// Why the box cannot be rendered, if it cannot (a `boxes` setting).
    pub fn validate(&self) -> Result<(), SettingError> {
        if !self.centre.iter().all(|x| x.is_finite()) {
            return invalid(
                "boxes",
                format!("centre must be finite (got {:?})", self.centre),
            );
        }
        if !self.size.iter().all(|x| x.is_finite() && *x > 0.0) {
            return invalid(
                "boxes",
                format!("size must be positive and finite (got {:?})", self.size),
            );
        }
        if !self.yaw_deg.is_finite() {
            return invalid(
                "boxes",
                format!("yaw_deg must be finite (got {})", self.yaw_deg),
            );
        }
        if !(self.texel_mm.is_finite() && (0.1..=100.0).contains(&self.texel_mm)) {
            return invalid(
                "boxes",
                format!("texel_mm must be in [0.1, 100] (got {})", self.texel_mm),
            );
        }
        let [w, h, d] = self.size.map(|x| x * 1000.0 / self.texel_mm);
        if w * h.max(d) > MAX_FACE_TEXELS || h * d > MAX_FACE_TEXELS {
            return invalid("boxes", format!(
                "a face of {:?} m holds more than {MAX_FACE_TEXELS} texels of {} mm: use larger texel_mm",
                self.size, self.texel_mm
            ));
        }
        Ok(())
    }

    /// Its six faces, textures drawn from `seed` (each face its own stream).
    pub fn faces(&self, seed: u64) -> Vec<TexturedFace> {
        let c = Vec3::from(self.centre);
        let r = Rotation3::new(Vec3::new(0.0, self.yaw_deg.to_radians(), 0.0));
        let [a, b, d] = self.size.map(|x| 0.5 * x);
        let at = |x: f64, y: f64, z: f64| c + r * Vec3::new(x, y, z);
        let along = |x: f64, y: f64, z: f64| r * Vec3::new(x, y, z);
        let texture = |w: f64, h: f64, k: u64| {
            Texture::random(
                ((w * 1000.0 / self.texel_mm) as usize).max(2),
                ((h * 1000.0 / self.texel_mm) as usize).max(2),
                2.0,
                seed.wrapping_add(k),
            )
        };
        let front_back = |z: f64, k: u64| TexturedFace {
            origin: at(-a, -b, z),
            edge_s: along(2.0 * a, 0.0, 0.0),
            edge_t: along(0.0, 2.0 * b, 0.0),
            texture: texture(2.0 * a, 2.0 * b, k),
            outward: Some(along(0.0, 0.0, z.signum())),
        };
        let side = |x: f64, k: u64| TexturedFace {
            origin: at(x, -b, -d),
            edge_s: along(0.0, 0.0, 2.0 * d),
            edge_t: along(0.0, 2.0 * b, 0.0),
            texture: texture(2.0 * d, 2.0 * b, k),
            outward: Some(along(x.signum(), 0.0, 0.0)),
        };
        let top_bottom = |y: f64, k: u64| TexturedFace {
            origin: at(-a, y, -d),
            edge_s: along(2.0 * a, 0.0, 0.0),
            edge_t: along(0.0, 0.0, 2.0 * d),
            texture: texture(2.0 * a, 2.0 * d, k),
            outward: Some(along(0.0, y.signum(), 0.0)),
        };
        // front (−z), sides (∓x), top (−y: y points down), then the back and the bottom
        vec![
            front_back(-d, 0),
            side(-a, 1),
            side(a, 2),
            top_bottom(-b, 3),
            front_back(d, 4),
            top_bottom(b, 5),
        ]
    }
}

/// `v` rounded to the nearest integer (halves away from zero, as `f32::round`) and clamped to
/// 0..=255, without libm.
#[inline]
fn grey(v: f32) -> u8 {
    let v = v.clamp(-1.0, 256.0);
    let i = v as i32; // truncation
    let frac = v - i as f32; // exact
    let r = if frac >= 0.5 {
        i + 1
    } else if frac <= -0.5 {
        i - 1
    } else {
        i
    };
    r.clamp(0, 255) as u8
}

/// Renders `faces` seen from `desired_from_camera` over a uniform `background` (nearest face
/// wins; each pixel takes the texture at its centre's ray).
pub fn render_faces(
    camera: &Camera,
    desired_from_camera: &Pose,
    faces: &[TexturedFace],
    background: u8,
    out: &mut GrayImage,
    depth: &mut Vec<f32>,
) {
    let (w, h) = (camera.width, camera.height);
    if out.dimensions() != (w, h) {
        *out = GrayImage::new(w, h);
    }
    out.fill(background);
    depth.clear();
    depth.resize((w * h) as usize, f32::INFINITY);
    let camera_from_desired = desired_from_camera.inverse();
    let buf: &mut [u8] = out;
    let centre = desired_from_camera.translation;
    for face in faces {
        if face
            .outward
            .is_some_and(|n| n.dot(&(centre - face.origin)) <= 0.0)
        {
            continue; // a face of a solid seen from behind
        }
        let hm = face.face_to_image(camera, &camera_from_desired);
        let Some(g) = hm.try_inverse() else { continue };
        // bounding box of the corners in front of the camera (a face crossing the camera plane
        // is drawn over the whole image and clipped by the depth and range tests)
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
        let mut bbox = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        let mut all_in_front = true;
        for (s, t) in corners {
            let q = hm * Vec3::new(s, t, 1.0);
            if q.z <= 0.0 {
                all_in_front = false;
                continue;
            }
            let (u, v) = (q.x / q.z, q.y / q.z);
            bbox = (bbox.0.min(u), bbox.1.min(v), bbox.2.max(u), bbox.3.max(v));
        }
        let (x0, y0, x1, y1) = if all_in_front {
            let clip = |x: f64, n: u32| x.clamp(0.0, n as f64) as u32;
            (
                clip(bbox.0.floor() - 1.0, w),
                clip(bbox.1.floor() - 1.0, h),
                clip(bbox.2.ceil() + 2.0, w),
                clip(bbox.3.ceil() + 2.0, h),
            )
        } else {
            (0, 0, w, h)
        };
        // the homogeneous texture coordinates along a row change by g's first column a pixel
        let step = g.column(0).into_owned();
        for y in y0..y1 {
            // the pixels of the row where the face can be: q.z > 0 and 0 ≤ q.x, q.y ≤ q.z, each
            // linear in x (one pixel of slack each side; the exact test is per pixel)
            let r = g * Vec3::new(0.0, y as f64, 1.0);
            let (mut lo, mut hi) = (x0 as f64, x1 as f64 - 1.0);
            for (a, b) in [
                (step.z, r.z),
                (step.x, r.x),
                (step.y, r.y),
                (step.z - step.x, r.z - r.x),
                (step.z - step.y, r.z - r.y),
            ] {
                // a x + b ≥ 0
                if a > 0.0 {
                    lo = lo.max(-b / a - 1.0);
                } else if a < 0.0 {
                    hi = hi.min(-b / a + 1.0);
                } else if b < 0.0 {
                    hi = lo - 1.0;
                }
            }
            if lo.is_nan() || hi.is_nan() || lo > hi {
                continue;
            }
            let (xs, xe) = (
                lo.ceil().max(x0 as f64) as u32,
                (hi.floor() as u32 + 1).min(x1),
            );
            let mut q = g * Vec3::new(xs as f64, y as f64, 1.0);
            let row = (y * w) as usize;
            for x in xs..xe {
                let here = q;
                q += step;
                if here.z <= 0.0 {
                    continue;
                }
                let z = 1.0 / here.z;
                let (s, t) = (here.x * z, here.y * z);
                if !((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t)) {
                    continue;
                }
                let k = row + x as usize;
                let zf = z as f32;
                if zf < depth[k] {
                    depth[k] = zf;
                    buf[k] = grey(face.texture.sample(s, t));
                }
            }
        }
    }
}
