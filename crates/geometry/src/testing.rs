//! Random scenes and poses for tests (feature `testing`; always in this crate's own unit tests):
//! a small deterministic generator, so that a failing case can be replayed from its seed.

use crate::{Pose, Vec3};

/// A small deterministic generator for property tests (SplitMix64).
#[derive(Debug, Clone)]
pub struct Gen(pub u64);
impl Gen {
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
    /// Each component uniform in [−r, r).
    pub fn vec3(&mut self, r: f64) -> Vec3 {
        Vec3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
    /// A translation with components in [−t, t) and a rotation of at most `angle` (rad) about a
    /// random axis.
    pub fn pose(&mut self, t: f64, angle: f64) -> Pose {
        let axis = self.vec3(1.0).normalize();
        Pose::from_thetau(self.vec3(t), axis * self.uniform(0.0, angle))
    }
}

/// A random non-planar scene in front of the world frame (world = third view).
pub fn scene(g: &mut Gen, n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            Vec3::new(
                g.uniform(-0.3, 0.3),
                g.uniform(-0.3, 0.3),
                g.uniform(0.7, 1.3),
            )
        })
        .collect()
}

/// The normalized image (eq. 2) of `x` by a camera at `p` (X_c = p · x).
pub fn project(p: &Pose, x: &Vec3) -> Vec3 {
    let c = p.transform(x);
    c / c.z
}

/// Poses of the first and second views relative to the third one (the world) and `n`
/// points, None unless every point is in front of all three cameras.
pub fn setup(seed: u64, n: usize) -> Option<(Pose, Pose, Vec<Vec3>)> {
    let mut g = Gen(seed);
    let first_from_third = g.pose(0.4, 0.6);
    let second_from_third = g.pose(0.4, 0.6);
    let pts = scene(&mut g, n);
    let ok = pts
        .iter()
        .all(|x| first_from_third.transform(x).z > 0.2 && second_from_third.transform(x).z > 0.2);
    ok.then_some((first_from_third, second_from_third, pts))
}
