//! Where trifocal-fov puts the virtual reference view F* (Algorithm 1, step 3): dR* = dRi as §6
//! does, dt* on the far side of Fd from Fi as §6 does, but at a distance set by the scene instead
//! of by ‖dti‖, and tilted when Algorithm 2 would be ill-conditioned there.
//!
//! The distance matters because the normalized features measure translations in units of d*
//! (eq. 26): with §6's dt* = −½ dti, a start 2 cm from the goal makes every centimetre of a
//! detour a unit of eT, so a path around the scene is long in feature space and slow to follow.
//! With d* a fraction of the scene's depth, eT measures translations relative to the depth, as the
//! image does.

use crate::features::TensorFeatures;
use geometry::{Pose, Vec3};

/// Algorithm 2's margin for F* at `desired_from_reference`: the largest min(a1, a2, |a1 − a2|)
/// over (l1, l2), a1 = ‖Qd(1l1)‖², a2 = ‖Qd(2l2)‖² (eq. 29; Algorithm 2 needs it clearly
/// positive, [`crate::features::ErrorSelection::choose`] refuses it below 1e-3).
pub fn algorithm2_margin(desired_from_reference: &Pose) -> f64 {
    let qd = TensorFeatures::from_poses(desired_from_reference, desired_from_reference);
    let mut best = f64::NEG_INFINITY;
    for l1 in 0..3 {
        for l2 in 0..3 {
            let a1 = qd.q_col(0, l1).norm_squared();
            let a2 = qd.q_col(1, l2).norm_squared();
            best = best.max(a1.min(a2).min((a1 - a2).abs()));
        }
    }
    best
}

/// Algorithm 2's margin above which §6's direction of dt* is kept.
pub const GOOD_MARGIN: f64 = 0.05;

/// F* with dR* = dRi at `distance` from Fd (in the scale of `desired_from_initial`), along −dti;
/// when Algorithm 2's margin is below [`GOOD_MARGIN`] there (a translation along an axis of a
/// frame near dRi gives a1 = a2), the direction within 73° of −dti that conditions Algorithm 2
/// best among a few tilted ones.
pub fn place(desired_from_initial: &Pose, distance: f64) -> Pose {
    let away = -desired_from_initial.translation.normalize();
    let at = |u: Vec3| Pose::new(desired_from_initial.rotation, u.normalize() * distance);
    let paper = at(away);
    let mut best = (algorithm2_margin(&paper), paper);
    if best.0 >= GOOD_MARGIN {
        return paper;
    }
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            for tilt in [0.3, 0.6, 1.0] {
                let u = away + Vec3::ith(axis, sign * tilt);
                if u.norm() < 1e-6 || u.normalize().dot(&away) < 0.3 {
                    continue;
                }
                let candidate = at(u);
                let margin = algorithm2_margin(&candidate);
                if margin > best.0 {
                    best = (margin, candidate);
                }
            }
        }
    }
    best.1
}
