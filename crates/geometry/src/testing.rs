//! Random scenes and poses for tests (feature `testing`; always in this crate's own unit tests):
//! a small deterministic generator, so that a failing case can be replayed from its seed.

mod text_edits;

pub use text_edits::{
    apply_edits, longest_digit_run, number_spans, text_edit, TextEdit, EXTREME_NUMBERS,
};

use crate::{Pose, TrifocalTensor, Vec3};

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
    /// `n` points of a target like Table 1's, in Fd: x in [−0.2, 0.2), y in [−0.15, 0.15),
    /// depth in [0.75, 1.05) m.
    pub fn target_points(&mut self, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|_| {
                let (x, y) = (self.uniform(-0.2, 0.2), self.uniform(-0.15, 0.15));
                Vec3::new(x, y, self.uniform(0.75, 1.05))
            })
            .collect()
    }
    /// A start's camera centre in Fd, drawn in the box ±0.4 × ±0.4 × ±0.3 m: None unless it
    /// lies 0.05 to 0.4 m from the goal.
    pub fn start_centre(&mut self) -> Option<Vec3> {
        let (x, y) = (self.uniform(-0.4, 0.4), self.uniform(-0.4, 0.4));
        let centre = Vec3::new(x, y, self.uniform(-0.3, 0.3));
        (0.05..=0.4).contains(&centre.norm()).then_some(centre)
    }
    /// What a start looks at: near the target's centre, x and y in [−0.05, 0.05), z = 0.9 m.
    pub fn look_target(&mut self) -> Vec3 {
        Vec3::new(self.uniform(-0.05, 0.05), self.uniform(-0.05, 0.05), 0.9)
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

/// ᵈM_c of a camera at `centre` (in Fd) looking at `target`, turned by `tilt` (θu) and rolled
/// by `roll` about its optical axis.
pub fn look_at(centre: Vec3, target: Vec3, roll: f64, tilt: Vec3) -> Pose {
    let z = (target - centre).normalize();
    let x = Vec3::y().cross(&z).normalize();
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]))
        * nalgebra::Rotation3::new(tilt)
        * nalgebra::Rotation3::new(Vec3::new(0.0, 0.0, roll));
    Pose::new(r, centre)
}

/// A 3×3 grid 0.3 m wide around 0.9 m depth, its depths staggered by ±0.15 m (0.75–1.05 m),
/// row by row: the dot target of the image tests.
pub fn staggered_grid() -> Vec<Vec3> {
    let mut pts = Vec::new();
    for (j, y) in [-0.15, 0.0, 0.15].iter().enumerate() {
        for (i, x) in [-0.15, 0.0, 0.15].iter().enumerate() {
            let z = 0.9 + 0.15 * (((i + 2 * j) % 3) as f64 - 1.0);
            pts.push(Vec3::new(*x, *y, z));
        }
    }
    pts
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

/// The tensor of eq. (1) among the views of [`setup`]: the first and second at
/// `first_from_third` and `second_from_third` relative to the third (X_v = pose · X_3).
pub fn tensor_of(first_from_third: &Pose, second_from_third: &Pose) -> TrifocalTensor {
    let third_from_first = first_from_third.inverse();
    TrifocalTensor::from_poses(
        &second_from_third.compose(&third_from_first),
        &third_from_first,
    )
}

/// The images (eq. 2) of `points` (in the third view's frame) in the three views of [`setup`].
pub fn images(
    first_from_third: &Pose,
    second_from_third: &Pose,
    points: &[Vec3],
) -> [Vec<Vec3>; 3] {
    [
        points
            .iter()
            .map(|x| project(first_from_third, x))
            .collect(),
        points
            .iter()
            .map(|x| project(second_from_third, x))
            .collect(),
        points.iter().map(|x| x / x.z).collect(),
    ]
}
