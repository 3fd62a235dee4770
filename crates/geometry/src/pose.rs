//! Rigid transformations on SE(3) and twists, with ViSP's conventions: rotations as θu vectors,
//! twists `[v; ω]` expressed in the moving (camera) frame, and the exact exponential map used by
//! `vpExponentialMap::direct` / `vpSimulatorCamera`.

use crate::{Mat3, Vec3};
use nalgebra::{Rotation3, UnitQuaternion, Vector6};

/// `[v]×`, the skew-symmetric matrix with `[v]× w = v × w` (notation of §2.1).
#[inline]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A camera velocity screw `[v; ω]` in the camera frame (m/s, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity v (m/s).
    pub v: Vec3,
    /// Angular velocity ω (rad/s).
    pub w: Vec3,
}

impl Twist {
    /// No motion.
    pub const ZERO: Twist = Twist {
        v: Vec3::new(0.0, 0.0, 0.0),
        w: Vec3::new(0.0, 0.0, 0.0),
    };

    /// The twist [v; ω].
    pub fn new(v: Vec3, w: Vec3) -> Self {
        Twist { v, w }
    }

    /// [v; ω] as one 6-vector.
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z)
    }

    /// The twist of a 6-vector [v; ω].
    pub fn from_vector6(x: &Vector6<f64>) -> Self {
        Twist {
            v: Vec3::new(x[0], x[1], x[2]),
            w: Vec3::new(x[3], x[4], x[5]),
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.v.iter().chain(self.w.iter()).all(|x| x.is_finite())
    }

    /// Scales the whole twist (direction kept) so that |v| ≤ v_max and |ω| ≤ w_max.
    pub fn saturated(&self, v_max: f64, w_max: f64) -> Twist {
        let nv = self.v.norm();
        let nw = self.w.norm();
        let mut s: f64 = 1.0;
        if nv > v_max {
            s = s.min(v_max / nv);
        }
        if nw > w_max {
            s = s.min(w_max / nw);
        }
        Twist {
            v: self.v * s,
            w: self.w * s,
        }
    }
}

/// A rigid transformation `a_from_b`: `X_a = R X_b + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// R of X_a = R X_b + t.
    pub rotation: Rotation3<f64>,
    /// t of X_a = R X_b + t.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity (the two frames coincide).
    pub fn identity() -> Self {
        Pose {
            rotation: Rotation3::identity(),
            translation: Vec3::zeros(),
        }
    }

    /// The pose X_a = R X_b + t.
    pub fn new(rotation: Rotation3<f64>, translation: Vec3) -> Self {
        Pose {
            rotation,
            translation,
        }
    }

    /// From a translation and a θu rotation vector (radians): R = exp(\[θu\]×).
    pub fn from_thetau(translation: Vec3, thetau: Vec3) -> Self {
        Pose {
            rotation: Rotation3::new(thetau),
            translation,
        }
    }

    /// The rotation as a θu vector (radians), |θ| ∈ [0, π]; robust near π (quaternion log).
    pub fn thetau(&self) -> Vec3 {
        thetau_of(&self.rotation)
    }

    /// R as a matrix.
    pub fn rotation_matrix(&self) -> Mat3 {
        *self.rotation.matrix()
    }

    /// `b_from_a` from `a_from_b`.
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.inverse();
        Pose {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// `a_from_c = a_from_b ∘ b_from_c`.
    pub fn compose(&self, b_from_c: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * b_from_c.rotation,
            translation: self.rotation * b_from_c.translation + self.translation,
        }
    }

    /// `X_a = R X_b + t`.
    #[inline]
    pub fn transform(&self, x_b: &Vec3) -> Vec3 {
        self.rotation * x_b + self.translation
    }

    /// The exponential map of SE(3): the displacement of a frame moving for `dt` seconds with the
    /// constant twist `[v; ω]` expressed in that frame (ViSP's `vpExponentialMap::direct`):
    /// R = exp([ω dt]×), t = (sinc θ I + (1−cos θ)/θ² \[u\]× + (θ−sin θ)/θ³ u uᵀ) v dt, u = ω dt.
    ///
    /// ```
    /// use geometry::{Pose, Twist, Vec3};
    ///
    /// // Half a turn about z in 2 s, moving 0.1 m/s along x of the moving frame.
    /// let twist = Twist::new(Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    /// let p = Pose::exp(&twist, 2.0);
    /// assert!((p.thetau() - Vec3::new(0.0, 0.0, std::f64::consts::PI)).norm() < 1e-9);
    /// // The pieces of a constant twist compose into the whole.
    /// let half = Pose::exp(&twist, 1.0);
    /// let whole = half.compose(&half);
    /// assert!((whole.translation - p.translation).norm() < 1e-12);
    /// ```
    pub fn exp(twist: &Twist, dt: f64) -> Pose {
        let u = twist.w * dt;
        let vd = twist.v * dt;
        let theta = u.norm();
        let (sinc, mcosc, msinc) = if theta < 1e-8 {
            // Taylor expansions around 0 (the same limits ViSP's vpMath uses).
            (
                1.0 - theta * theta / 6.0,
                0.5 - theta * theta / 24.0,
                1.0 / 6.0 - theta * theta / 120.0,
            )
        } else {
            let (s, c) = theta.sin_cos();
            (
                s / theta,
                (1.0 - c) / (theta * theta),
                (1.0 - s / theta) / (theta * theta),
            )
        };
        let v_mat = Mat3::identity() * sinc + skew(&u) * mcosc + u * u.transpose() * msinc;
        Pose {
            rotation: Rotation3::new(u),
            translation: v_mat * vd,
        }
    }

    /// Translation distance and rotation angle (radians) between two poses.
    pub fn distance_to(&self, other: &Pose) -> (f64, f64) {
        let d = self.inverse().compose(other);
        (
            (self.translation - other.translation).norm(),
            d.thetau().norm(),
        )
    }

    /// Whether the rotation and the translation are finite.
    pub fn is_finite(&self) -> bool {
        self.translation.iter().all(|x| x.is_finite())
            && self.rotation.matrix().iter().all(|x| x.is_finite())
    }
}

/// θu of a rotation matrix, via the unit quaternion q = (cos θ/2, sin θ/2 u): θ = 2 atan2(‖v‖, w)
/// with w ≥ 0, so θ ∈ [0, π] and the axis is well conditioned for every angle, π included
/// (nalgebra's `Rotation3::scaled_axis` is zero at π, and `angle` takes acos of a trace that
/// rounding can push past ±1).
///
/// ```
/// use geometry::{thetau_of, Vec3};
/// use nalgebra::Rotation3;
///
/// let half_turn = Rotation3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI);
/// assert!((thetau_of(&half_turn).norm() - std::f64::consts::PI).abs() < 1e-12);
/// assert_eq!(thetau_of(&Rotation3::identity()), Vec3::zeros());
/// ```
pub fn thetau_of(r: &Rotation3<f64>) -> Vec3 {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let (w, v) = (q.scalar(), q.vector().into_owned());
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let s = v.norm();
    if s < 1e-300 {
        return Vec3::zeros();
    }
    // θ/s → 2 as s → 0 (θ ≈ 2s), so small rotations keep full relative precision.
    v * (2.0 * s.atan2(w) / s)
}

/// The rotation nearest to a 3×3 matrix in the Frobenius sense (polar factor with det +1).
pub fn nearest_rotation(m: &Mat3) -> Rotation3<f64> {
    let svd = m.svd(true, true);
    let u = svd.u.unwrap();
    let vt = svd.v_t.unwrap();
    let mut d = Mat3::identity();
    if (u * vt).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Rotation3::from_matrix_unchecked(u * d * vt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn vec3(r: f64) -> impl Strategy<Value = Vec3> {
        (-r..r, -r..r, -r..r).prop_map(|(a, b, c)| Vec3::new(a, b, c))
    }

    proptest! {
        #[test]
        fn inverse_composes_to_identity(t in vec3(2.0), tu in vec3(1.7)) {
            let p = Pose::from_thetau(t, tu);
            let e = p.compose(&p.inverse());
            prop_assert!(e.translation.norm() < 1e-12);
            prop_assert!(e.thetau().norm() < 1e-12);
        }

        #[test]
        fn thetau_round_trips(tu in vec3(1.8)) {
            prop_assume!(tu.norm() < std::f64::consts::PI - 1e-6);
            let p = Pose::from_thetau(Vec3::zeros(), tu);
            prop_assert!((p.thetau() - tu).norm() < 1e-10);
        }

        /// exp(dt ξ) equals the composition of many small steps of the same twist.
        #[test]
        fn exp_is_a_one_parameter_group(v in vec3(1.0), w in vec3(2.0)) {
            let tw = Twist::new(v, w);
            let whole = Pose::exp(&tw, 0.5);
            let mut acc = Pose::identity();
            let step = Pose::exp(&tw, 0.5 / 64.0);
            for _ in 0..64 { acc = acc.compose(&step); }
            prop_assert!((whole.translation - acc.translation).norm() < 1e-10);
            prop_assert!(whole.inverse().compose(&acc).thetau().norm() < 1e-10);
        }

        /// d/dt of a static point seen from the moving frame is −v − ω × X (eq. 5).
        #[test]
        fn exp_matches_point_kinematics(v in vec3(1.0), w in vec3(2.0), x in vec3(2.0)) {
            let tw = Twist::new(v, w);
            let h = 1e-6;
            // X_new = moved_from_old X_old with moved_from_old = exp(h ξ)^-1
            let x_new = Pose::exp(&tw, h).inverse().transform(&x);
            let fd = (x_new - x) / h;
            let expected = -v - w.cross(&x);
            prop_assert!((fd - expected).norm() < 1e-4);
        }
    }

    #[test]
    fn thetau_near_pi_is_accurate() {
        let tu = Vec3::new(0.0, 0.0, std::f64::consts::PI - 1e-9);
        let p = Pose::from_thetau(Vec3::zeros(), tu);
        assert_relative_eq!(p.thetau(), tu, epsilon = 1e-7);
    }

    #[test]
    fn saturation_keeps_direction() {
        let t = Twist::new(Vec3::new(3.0, 0.0, 4.0), Vec3::new(0.0, 0.2, 0.0));
        let s = t.saturated(1.0, 1.0);
        assert_relative_eq!(s.v.norm(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(s.w, t.w * 0.2, epsilon = 1e-12);
    }
}
