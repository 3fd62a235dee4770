//! The camera path trifocal-fov follows: Algorithm 1's reconstruction of the scene (in the
//! scale of dti), candidate paths from the initial to the desired pose, the image of the scene
//! predicted along each, and the choice of the shortest that keeps every point inside the image
//! with a margin.
//!
//! A candidate path ([`Shape`]) rotates the camera along the geodesic from dRi to the identity
//! (or the other way round, through the half turn), while a pivot point moves on the straight
//! line between its positions in the initial and desired camera frames: the scene's centre
//! (the classic object-centred path: the centre's image moves on a straight line and the scene
//! turns about it), the desired camera centre, or halfway; optionally the camera backs away along
//! its optical axis in the middle of the path (a retreat, which shrinks the image).

use geometry::{thetau_of, triangulate_depths, Camera, Pose, Vec3};
use nalgebra::Rotation3;
use std::f64::consts::PI;

/// Intervals a path is sampled with (the virtual goals are its SAMPLES + 1 poses).
pub const SAMPLES: usize = 200;

/// Candidate pivots (fractions of the way from the desired camera centre to the scene's centre).
const PIVOTS: [f64; 3] = [0.0, 0.5, 1.0];
/// Candidate retreats (fractions of the scene centre's depth, at mid-path).
const RETREATS: [f64; 4] = [0.0, 0.25, 0.5, 1.0];
/// Rotations below this angle are not tried the long way round.
const LONG_WAY_FROM: f64 = PI / 2.0;
/// The margin required along a path rises from the initial one to the target over this
/// fraction of the path (a start near the border must move inwards, not stay there).
const RAMP: f64 = 0.2;

/// The scene reconstructed in Fd from the initial and desired images, in the scale of
/// `desired_from_initial` (Algorithm 1's, ‖dti‖ = 1): X_d = Z_d m_d with Z_d m_d = Z_i dRi m_i +
/// dti. None when a point does not triangulate in front of both views.
pub fn reconstruct(
    desired_from_initial: &Pose,
    initial: &[Vec3],
    desired: &[Vec3],
) -> Option<Vec<Vec3>> {
    let r = desired_from_initial.rotation_matrix();
    let t = desired_from_initial.translation;
    initial
        .iter()
        .zip(desired)
        .map(|(mi, md)| {
            let (zi, zd) = triangulate_depths(&r, &t, mi, md)?;
            (zi > 0.0 && zd > 0.0 && zd.is_finite()).then(|| md * zd)
        })
        .collect()
}

/// The shape of a candidate path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// The rotation goes the long way round (through the half turn).
    pub long_way: bool,
    /// The point `pivot · C` of Fd (C: the scene's centre) moves on a straight line in the
    /// camera frame: 1 turns the scene about its centre, 0 about the desired camera centre.
    pub pivot: f64,
    /// At mid-path the camera is this fraction of the centre's depth farther back along its
    /// optical axis (r sin πσ along the path).
    pub retreat: f64,
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pivot {} of the way to the scene's centre, retreat {}, rotation the {} way",
            self.pivot,
            self.retreat,
            if self.long_way { "long" } else { "short" }
        )
    }
}

/// The pose `desired_from_camera` at σ ∈ [0, 1] of the path of `shape` from `initial`
/// (desired_from_initial) to the identity, for a scene of centre `centre` (Fd).
pub fn pose_at(initial: &Pose, centre: &Vec3, shape: Shape, sigma: f64) -> Pose {
    let rotation = initial.rotation * Rotation3::new(turn(initial, shape.long_way) * sigma);
    pose_with(initial, centre, shape, sigma, rotation)
}

/// The rotation vector from dRi to the identity: θu(dRiᵀ) (the geodesic), or the same axis the
/// other way round (angle θ − 2π); R(σ) = dRi exp(σ · it).
fn turn(initial: &Pose, long_way: bool) -> Vec3 {
    let tu = thetau_of(&initial.rotation.inverse());
    let angle = tu.norm();
    if long_way && angle > 1e-9 {
        tu * ((angle - 2.0 * PI) / angle)
    } else {
        tu
    }
}

/// [`pose_at`] with the rotation R(σ) given.
fn pose_with(
    initial: &Pose,
    centre: &Vec3,
    shape: Shape,
    sigma: f64,
    rotation: Rotation3<f64>,
) -> Pose {
    // The pivot q in the camera frame: c(σ) = (1 − σ) c(0) + σ q, and q = R(σ) c(σ) + t(σ).
    let q = centre * shape.pivot;
    let c = initial.inverse().transform(&q) * (1.0 - sigma) + q * sigma;
    let mut t = q - rotation * c;
    if shape.retreat != 0.0 {
        let depth = (rotation.inverse() * (centre - t)).z;
        t -= rotation * Vec3::z() * (shape.retreat * (PI * sigma).sin() * depth);
    }
    Pose::new(rotation, t)
}

/// The smallest distance (pixels) from a point's image to the image border, seen from
/// `desired_from_camera`: negative outside, −∞ for a point behind the camera.
pub fn margin(camera: &Camera, scene: &[Vec3], desired_from_camera: &Pose) -> f64 {
    let camera_from_desired = desired_from_camera.inverse();
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    scene
        .iter()
        .map(|x| {
            let xc = camera_from_desired.transform(x);
            if xc.z <= 0.0 {
                return f64::NEG_INFINITY;
            }
            let p = camera.to_pixel(&xc);
            p.x.min(w - p.x).min(p.y).min(h - p.y)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The chosen path.
#[derive(Debug, Clone)]
pub struct Plan {
    /// `desired_from_camera` at σ = i / SAMPLES, i = 0 … SAMPLES.
    pub poses: Vec<Pose>,
    pub shape: Shape,
    /// The smallest predicted margin along the path (pixels).
    pub min_margin: f64,
    /// The worst shortfall (pixels) from the required margin (0: none).
    pub shortfall: f64,
    /// The path's length in the metric it was chosen by.
    pub length: f64,
}

/// Plans the path from `initial` (desired_from_initial, in the scale of `scene`) to the
/// identity: the shortest candidate by `length` whose predicted margin stays above the required
/// one (rising from the initial margin to `target_margin` over the first fifth of the path), or,
/// when none does, the one that falls short least.
pub fn plan(
    camera: &Camera,
    scene: &[Vec3],
    initial: &Pose,
    target_margin: f64,
    length: &dyn Fn(&[Pose]) -> f64,
) -> Plan {
    let centre = scene.iter().sum::<Vec3>() / scene.len() as f64;
    let start = margin(camera, scene, initial);
    let angle = initial.thetau().norm();
    let mut best: Option<Plan> = None;
    for long_way in [false, true] {
        if long_way && angle < LONG_WAY_FROM {
            continue;
        }
        let turn = turn(initial, long_way);
        let rotations: Vec<Rotation3<f64>> = (0..=SAMPLES)
            .map(|i| initial.rotation * Rotation3::new(turn * (i as f64 / SAMPLES as f64)))
            .collect();
        for pivot in PIVOTS {
            for retreat in RETREATS {
                let shape = Shape {
                    long_way,
                    pivot,
                    retreat,
                };
                let poses: Vec<Pose> = rotations
                    .iter()
                    .enumerate()
                    .map(|(i, r)| pose_with(initial, &centre, shape, i as f64 / SAMPLES as f64, *r))
                    .collect();
                let length = length(&poses);
                // What it must beat: a shorter path that keeps the margin, or a smaller shortfall.
                let (bar, longer) = match &best {
                    Some(b) if b.shortfall <= 0.0 => (0.0, length >= b.length),
                    Some(b) => (b.shortfall, false),
                    None => (f64::INFINITY, false),
                };
                if longer {
                    continue;
                }
                let (mut min_margin, mut shortfall) = (f64::INFINITY, 0.0f64);
                for (i, pose) in poses.iter().enumerate() {
                    let sigma = i as f64 / SAMPLES as f64;
                    let m = margin(camera, scene, pose);
                    let required = target_margin.min(start + target_margin * sigma / RAMP);
                    min_margin = min_margin.min(m);
                    shortfall = shortfall.max(required - m);
                    if shortfall > bar {
                        break;
                    }
                }
                if shortfall > bar {
                    continue;
                }
                let candidate = Plan {
                    length,
                    poses,
                    shape,
                    min_margin,
                    shortfall,
                };
                let better = best.as_ref().is_none_or(|b| {
                    if candidate.shortfall <= 0.0 && b.shortfall <= 0.0 {
                        candidate.length < b.length
                    } else {
                        candidate.shortfall < b.shortfall
                    }
                });
                if better {
                    best = Some(candidate);
                }
            }
        }
    }
    let mut best = best.expect("the short way is always a candidate");
    best.shortfall = best.shortfall.max(0.0);
    best
}
