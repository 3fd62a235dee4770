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
    texels: Vec<f32>,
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
        let texels = smooth
            .iter()
            .map(|&x| 20.0 + 215.0 * (x - lo) / (hi - lo).max(1e-6))
            .collect();
        Texture { w, h, texels }
    }

    /// The grey level at texture coordinates (s, t) ∈ [0, 1]² (bilinear, wrapping).
    pub fn sample(&self, s: f64, t: f64) -> f32 {
        let x = s * self.w as f64 - 0.5;
        let y = t * self.h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (ax, ay) = ((x - x0) as f32, (y - y0) as f32);
        let at = |xi: f64, yi: f64| {
            let xi = (xi as isize).rem_euclid(self.w as isize) as usize;
            let yi = (yi as isize).rem_euclid(self.h as isize) as usize;
            self.texels[yi * self.w + xi]
        };
        let top = at(x0, y0) + ax * (at(x0 + 1.0, y0) - at(x0, y0));
        let bottom = at(x0, y0 + 1.0) + ax * (at(x0 + 1.0, y0 + 1.0) - at(x0, y0 + 1.0));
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
        };
        let side = |x: f64, k: u64| TexturedFace {
            origin: at(x, -b, -d),
            edge_s: along(0.0, 0.0, 2.0 * d),
            edge_t: along(0.0, 2.0 * b, 0.0),
            texture: texture(2.0 * d, 2.0 * b, k),
        };
        let top_bottom = |y: f64, k: u64| TexturedFace {
            origin: at(-a, y, -d),
            edge_s: along(2.0 * a, 0.0, 0.0),
            edge_t: along(0.0, 0.0, 2.0 * d),
            texture: texture(2.0 * a, 2.0 * d, k),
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

/// Renders `faces` seen from `desired_from_camera` over a uniform `background` (nearest face
/// wins; each pixel takes the texture at its centre's ray).
pub fn render_faces(
    camera: &Camera,
    desired_from_camera: &Pose,
    faces: &[TexturedFace],
    background: u8,
    out: &mut GrayImage,
    depth: &mut Vec<f64>,
) {
    let (w, h) = (camera.width, camera.height);
    if out.dimensions() != (w, h) {
        *out = GrayImage::new(w, h);
    }
    out.fill(background);
    depth.clear();
    depth.resize((w * h) as usize, f64::INFINITY);
    let camera_from_desired = desired_from_camera.inverse();
    let buf: &mut [u8] = out;
    for face in faces {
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
        for y in y0..y1 {
            for x in x0..x1 {
                let q = g * Vec3::new(x as f64, y as f64, 1.0);
                if q.z <= 0.0 {
                    continue;
                }
                let (s, t) = (q.x / q.z, q.y / q.z);
                if !((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t)) {
                    continue;
                }
                let z = 1.0 / q.z;
                let k = (y * w + x) as usize;
                if z < depth[k] {
                    depth[k] = z;
                    buf[k] = face.texture.sample(s, t).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}
