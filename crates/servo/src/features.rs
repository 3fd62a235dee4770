//! Tensor features (§4): the auxiliary tensor Q (eq. 17–18), the normalization of eq. (24)–(25),
//! the sign of an estimated tensor, and the choice of the system errors (Algorithm 2, eq. 31).
//!
//! The sign: an estimated tensor is known up to a scale λ of either sign (eq. 11), and eq. (25)
//! only removes |λ|. A sign flip would flip every feature and the controller with it, so each
//! estimate is signed by a cheirality test on the points: for a line l through m_d that is not
//! the epipolar line, (Σ_j m*(j) T(j)) l = (dt*ᵀ l) (Z_c / Z*) m_c (a consequence of eq. 1 and
//! Z_d m_d = Z* dR* m* + dt*). With l the component of dt* orthogonal to m_d, dt*ᵀ l ≥ 0, so for
//! the correctly signed tensor m_cᵀ (Σ_j m*(j) T(j)) l has the sign of Z* (known from Algorithm 1)
//! for every point in front of the current camera.

use crate::{SetupError, StepError};
use geometry::{skew, Mat3, Pose, TrifocalTensor, Vec3};
use nalgebra::{Matrix3, SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Eq. (18): Q(j) = T(j) [dR*(j)]×, with dR*(j) the j-th column of dR*.
pub fn auxiliary_tensor(t: &TrifocalTensor, dr_star: &Mat3) -> TrifocalTensor {
    let mk = |j: usize| t.t[j] * skew(&dr_star.column(j).into_owned());
    TrifocalTensor {
        t: [mk(0), mk(1), mk(2)],
    }
}

/// The per-point cheirality test that fixes the sign of estimated tensors (see the module doc).
#[derive(Debug, Clone)]
pub struct SignTest {
    /// (m*_k, unit line l_k through m_d,k, sign of Z*_k); weight 0 when l_k is undefined.
    terms: Vec<(Vec3, Vec3, f64)>,
}

impl SignTest {
    /// The test of the reference points m*, the desired points m_d, dt* and the sign of each point's depth Z* (±1, 0 when unknown).
    pub fn new(reference: &[Vec3], desired: &[Vec3], dt_star: &Vec3, depth_sign: Vec<f64>) -> Self {
        let terms = reference
            .iter()
            .zip(desired)
            .zip(depth_sign)
            .map(|((ms, md), s)| {
                let l = dt_star - md * (md.dot(dt_star) / md.norm_squared());
                let n = l.norm();
                if n > 1e-9 * dt_star.norm() {
                    (*ms, l / n, s)
                } else {
                    (*ms, Vec3::zeros(), 0.0)
                }
            })
            .collect();
        SignTest { terms }
    }

    /// Σ_k sign(Z*_k) m̂_cᵀ (Σ_j m*_k(j) T(j)) l_k over the measured points (m̂_c = m_c/‖m_c‖),
    /// relative to ‖T‖: positive for a correctly signed tensor, and how many points agree.
    pub fn score(&self, t: &TrifocalTensor, current: &[Option<Vec3>]) -> (f64, usize, usize) {
        let (mut sum, mut agree, mut total) = (0.0, 0, 0);
        for ((ms, l, w), mc) in self.terms.iter().zip(current) {
            let Some(mc) = mc else { continue };
            if *w == 0.0 {
                continue;
            }
            let v = w * mc.dot(&(t.contract(ms) * l)) / mc.norm();
            sum += v;
            total += 1;
            if v > 0.0 {
                agree += 1;
            }
        }
        (sum / t.norm_squared().sqrt().max(1e-300), agree, total)
    }
}

/// The normalized tensors T and Q of eq. (25) (eq. 26 in terms of poses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensorFeatures {
    /// T normalized by eq. (25).
    pub t: TrifocalTensor,
    /// Q (the auxiliary tensor of eq. 18) normalized by eq. (25).
    pub q: TrifocalTensor,
    /// The divisor of eq. (25), √(½ Σ Q_λ²) = |λ| d*.
    pub scale: f64,
    /// The sign applied to the raw estimate (+1 or −1).
    pub sign: f64,
}

impl TensorFeatures {
    /// Sign (cheirality, or continuity with `previous` when the test is inconclusive), then
    /// eq. (18) and eq. (25).
    pub fn from_estimate(
        raw: &TrifocalTensor,
        dr_star: &Mat3,
        sign_test: &SignTest,
        current: &[Option<Vec3>],
        previous: Option<&TensorFeatures>,
    ) -> Result<Self, StepError> {
        let (score, _, _) = sign_test.score(raw, current);
        let sign = if score.abs() > 1e-9 {
            score.signum()
        } else if let Some(p) = previous {
            if raw.dot(&p.t) >= 0.0 {
                1.0
            } else {
                -1.0
            }
        } else {
            return Err(StepError::Degenerate {
                reason: "the sign of the estimated tensor is undetermined".into(),
            });
        };
        Self::from_signed(&raw.scaled(sign), dr_star, sign)
    }

    /// Eq. (18) and eq. (25) on a tensor whose sign is already right.
    pub fn from_signed(t: &TrifocalTensor, dr_star: &Mat3, sign: f64) -> Result<Self, StepError> {
        let q = auxiliary_tensor(t, dr_star);
        // Eq. (24): Σ Q_λ² = 2 λ² d*², so the divisor is |λ| d*.
        let scale = (0.5 * q.norm_squared()).sqrt();
        if !(scale.is_finite() && scale > 1e-300) {
            return Err(StepError::Degenerate {
                reason: "Σ Q² vanishes: the tensor cannot be normalized (eq. 25)".into(),
            });
        }
        Ok(TensorFeatures {
            t: t.scaled(1.0 / scale),
            q: q.scaled(1.0 / scale),
            scale,
            sign,
        })
    }

    /// Eq. (26): the normalized tensors of the true poses, T(j) = (cR*(j) dt*ᵀ − ct* dR*ᵀ(j)) / d*.
    pub fn from_poses(current_from_reference: &Pose, desired_from_reference: &Pose) -> Self {
        let t = TrifocalTensor::from_poses(current_from_reference, desired_from_reference);
        let d = desired_from_reference.translation.norm();
        let q = auxiliary_tensor(&t, &desired_from_reference.rotation_matrix());
        TensorFeatures {
            t: t.scaled(1.0 / d),
            q: q.scaled(1.0 / d),
            scale: d,
            sign: 1.0,
        }
    }

    /// T(jl), the l-th column of T(j) (0-based j, l).
    #[inline]
    pub fn t_col(&self, j: usize, l: usize) -> Vec3 {
        self.t.t[j].column(l).into_owned()
    }

    /// Q(jl), the l-th column of Q(j) (0-based j, l).
    #[inline]
    pub fn q_col(&self, j: usize, l: usize) -> Vec3 {
        self.q.t[j].column(l).into_owned()
    }
}

/// The elements chosen by Algorithm 2 (0-based): eT from T(1l), eQ from Q(1l1) and Q(2l2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ErrorSelection {
    /// l of T(1l), the element of eT.
    pub l: usize,
    /// l1 of Q(1l1), the first element of eQ.
    pub l1: usize,
    /// l2 of Q(2l2), the second element of eQ.
    pub l2: usize,
}

/// How Algorithm 2 picks the elements of the errors (`[trifocal] selection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelectionRule {
    /// This project's choice (the default): among the admissible elements, the best-conditioned
    /// ones ([`ErrorSelection::choose`]).
    #[default]
    BestConditioned,
    /// Algorithm 2 as the paper writes it: the first admissible l, then the first admissible
    /// (l1, l2) in loop order (l1 outer, l2 inner), with the same tolerances
    /// ([`ErrorSelection::choose_first`]).
    Paper,
}

/// The tolerance of Algorithm 2's "≠ 0" tests (|dR*(l1)|, a1, a2 and |a1 − a2|).
pub const SELECTION_TOLERANCE: f64 = 1e-3;

impl ErrorSelection {
    /// Algorithm 2 by `rule`.
    pub fn choose_by(
        rule: SelectionRule,
        desired: &TensorFeatures,
        dr_star: &Mat3,
    ) -> Result<Self, SetupError> {
        match rule {
            SelectionRule::BestConditioned => ErrorSelection::choose(desired, dr_star),
            SelectionRule::Paper => ErrorSelection::choose_first(desired, dr_star),
        }
    }

    /// Algorithm 2 as written (lines 1–13): the first l ∈ 1, 2, 3 with dR*(l1) ≠ 0, then the
    /// first l1, and for it the first l2, with Qd(1l1)ᵀQd(1l1) ≠ Qd(2l2)ᵀQd(2l2) and both ≠ 0;
    /// "≠ 0" means larger than [`SELECTION_TOLERANCE`] in magnitude.
    pub fn choose_first(desired: &TensorFeatures, dr_star: &Mat3) -> Result<Self, SetupError> {
        const TOL: f64 = SELECTION_TOLERANCE;
        let l = (0..3)
            .find(|&l| dr_star[(l, 0)].abs() > TOL)
            .ok_or_else(|| SetupError::Degenerate {
                reason: "Algorithm 2: no admissible dR*(l1)".into(),
            })?;
        for l1 in 0..3 {
            for l2 in 0..3 {
                let a1 = desired.q_col(0, l1).norm_squared();
                let a2 = desired.q_col(1, l2).norm_squared();
                if (a1 - a2).abs() > TOL && a1 > TOL && a2 > TOL {
                    return Ok(ErrorSelection { l, l1, l2 });
                }
            }
        }
        Err(SetupError::Degenerate {
            reason: "Algorithm 2: no admissible pair Q(1l1), Q(2l2); choose another dt* or dR*"
                .into(),
        })
    }

    /// Algorithm 2 with tolerances, choosing the best-conditioned admissible elements:
    /// l maximizes |dR*(l1)| (the divisor of eq. 35); (l1, l2) maximizes
    /// min(a1, a2, |a1 − a2|) with a1 = Qd(1l1)ᵀQd(1l1), a2 = Qd(2l2)ᵀQd(2l2) (eq. 47: these must
    /// be non-zero and distinct, and 4·min(a1, a2) bounds the basin Φ of §5.2).
    pub fn choose(desired: &TensorFeatures, dr_star: &Mat3) -> Result<Self, SetupError> {
        const TOL: f64 = SELECTION_TOLERANCE;
        let l = (0..3)
            .max_by(|&a, &b| dr_star[(a, 0)].abs().total_cmp(&dr_star[(b, 0)].abs()))
            .unwrap_or(0);
        if dr_star[(l, 0)].abs() < TOL {
            return Err(SetupError::Degenerate {
                reason: "Algorithm 2: no admissible dR*(l1)".into(),
            });
        }
        let mut best = (f64::NEG_INFINITY, 0, 0);
        for l1 in 0..3 {
            for l2 in 0..3 {
                let a1 = desired.q_col(0, l1).norm_squared();
                let a2 = desired.q_col(1, l2).norm_squared();
                let score = a1.min(a2).min((a1 - a2).abs());
                if score > best.0 {
                    best = (score, l1, l2);
                }
            }
        }
        if best.0 < TOL {
            return Err(SetupError::Degenerate { reason: format!(
                "Algorithm 2: no admissible pair Q(1l1), Q(2l2) (best min(a1, a2, |a1−a2|) = {:.2e}); choose another dt* or dR*",
                best.0
            ) });
        }
        Ok(ErrorSelection {
            l,
            l1: best.1,
            l2: best.2,
        })
    }

    /// Eq. (31): eT = T(1l) − Td(1l), eQ = [Q(1l1) − Qd(1l1); Q(2l2) − Qd(2l2)].
    pub fn errors(&self, f: &TensorFeatures, d: &TensorFeatures) -> (Vec3, SVector<f64, 6>) {
        let et = f.t_col(0, self.l) - d.t_col(0, self.l);
        let e1 = f.q_col(0, self.l1) - d.q_col(0, self.l1);
        let e2 = f.q_col(1, self.l2) - d.q_col(1, self.l2);
        (
            et,
            SVector::<f64, 6>::new(e1.x, e1.y, e1.z, e2.x, e2.y, e2.z),
        )
    }

    /// Eq. (34): LQ = [[Q(1l1)]×; [Q(2l2)]×].
    pub fn interaction_q(&self, f: &TensorFeatures) -> SMatrix<f64, 6, 3> {
        let mut l = SMatrix::<f64, 6, 3>::zeros();
        l.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&skew(&f.q_col(0, self.l1)));
        l.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&skew(&f.q_col(1, self.l2)));
        l
    }
}

/// Eq. (28): the time derivatives of the normalized tensor columns for a camera twist [v; ω]:
/// Ṫ(jl) = dR*(lj)/d* v + [T(jl)]× ω and Q̇(jl) = [Q(jl)]× ω.
pub fn feature_rates(
    f: &TensorFeatures,
    dr_star: &Mat3,
    d_star: f64,
    v: &Vec3,
    w: &Vec3,
) -> ([Matrix3<f64>; 3], [Matrix3<f64>; 3]) {
    let mut td = [Matrix3::zeros(); 3];
    let mut qd = [Matrix3::zeros(); 3];
    for j in 0..3 {
        for l in 0..3 {
            let tc = f.t_col(j, l);
            let qc = f.q_col(j, l);
            td[j].set_column(l, &(v * (dr_star[(l, j)] / d_star) + tc.cross(w)));
            qd[j].set_column(l, &qc.cross(w));
        }
    }
    (td, qd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::Twist;
    use proptest::prelude::*;

    fn pose(t: [f64; 3], tu: [f64; 3]) -> Pose {
        Pose::from_thetau(Vec3::from(t), Vec3::from(tu))
    }

    fn arb_pose(tr: f64, rot: f64) -> impl Strategy<Value = Pose> {
        (
            prop::array::uniform3(-tr..tr),
            prop::array::uniform3(-rot..rot),
        )
            .prop_map(|(t, r)| pose(t, r))
    }

    proptest! {
        /// Eq. (24)–(25): after normalization Σ Q² = 2, whatever the scale and sign of the estimate.
        #[test]
        fn normalized_q_has_sum_of_squares_two(c in arb_pose(0.5, 1.0), d in arb_pose(0.5, 1.0), lambda in -10.0..10.0f64) {
            prop_assume!(lambda.abs() > 1e-3 && d.translation.norm() > 1e-3);
            let raw = TrifocalTensor::from_poses(&c, &d).scaled(lambda);
            let f = TensorFeatures::from_signed(&raw, &d.rotation_matrix(), 1.0).unwrap();
            prop_assert!((f.q.norm_squared() - 2.0).abs() < 1e-9);
            // and the normalized T equals eq. (26) up to the sign of λ
            let truth = TensorFeatures::from_poses(&c, &d);
            let s = lambda.signum();
            for j in 0..3 {
                prop_assert!((f.t.t[j] * s - truth.t.t[j]).norm() < 1e-9);
                prop_assert!((f.q.t[j] * s - truth.q.t[j]).norm() < 1e-9);
            }
        }

        /// Eq. (28) against a finite difference of eq. (26) along the camera motion of eq. (5).
        #[test]
        fn eq28_matches_finite_difference(c in arb_pose(0.5, 1.0), d in arb_pose(0.5, 1.0),
                                          v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64)) {
            prop_assume!(d.translation.norm() > 0.05);
            let (v, w) = (Vec3::from(v), Vec3::from(w));
            let h = 1e-6;
            let f0 = TensorFeatures::from_poses(&c, &d);
            // The camera moves by exp(h ξ) in its own frame: c_new_from_c = exp(h ξ)⁻¹.
            let c1 = Pose::exp(&Twist::new(v, w), h).inverse().compose(&c);
            let f1 = TensorFeatures::from_poses(&c1, &d);
            let (td, qd) = feature_rates(&f0, &d.rotation_matrix(), d.translation.norm(), &v, &w);
            for j in 0..3 {
                let fd_t = (f1.t.t[j] - f0.t.t[j]) / h;
                let fd_q = (f1.q.t[j] - f0.q.t[j]) / h;
                prop_assert!((fd_t - td[j]).norm() < 1e-4 * (1.0 + td[j].norm()), "T({}) {} vs {}", j, fd_t, td[j]);
                prop_assert!((fd_q - qd[j]).norm() < 1e-4 * (1.0 + qd[j].norm()));
            }
        }

        /// Algorithm 2 as written: the chosen l and (l1, l2) are admissible and every one before
        /// them in loop order is not; the best-conditioned choice is admissible too and scores at
        /// least as well.
        #[test]
        fn paper_selection_takes_the_first_admissible_elements(d in arb_pose(0.5, 1.0)) {
            prop_assume!(d.translation.norm() > 0.05);
            let fd = TensorFeatures::from_poses(&d, &d);
            let r = d.rotation_matrix();
            let a = |l1: usize, l2: usize| {
                let (a1, a2) = (fd.q_col(0, l1).norm_squared(), fd.q_col(1, l2).norm_squared());
                (a1 - a2).abs() > SELECTION_TOLERANCE && a1 > SELECTION_TOLERANCE && a2 > SELECTION_TOLERANCE
            };
            let score = |l1: usize, l2: usize| {
                let (a1, a2) = (fd.q_col(0, l1).norm_squared(), fd.q_col(1, l2).norm_squared());
                a1.min(a2).min((a1 - a2).abs())
            };
            match ErrorSelection::choose_first(&fd, &r) {
                Ok(sel) => {
                    prop_assert!(r[(sel.l, 0)].abs() > SELECTION_TOLERANCE);
                    prop_assert!((0..sel.l).all(|l| r[(l, 0)].abs() <= SELECTION_TOLERANCE));
                    prop_assert!(a(sel.l1, sel.l2));
                    let k = 3 * sel.l1 + sel.l2;
                    prop_assert!((0..k).all(|j| !a(j / 3, j % 3)), "an earlier pair was admissible");
                    if let Ok(best) = ErrorSelection::choose(&fd, &r) {
                        prop_assert!(score(best.l1, best.l2) >= score(sel.l1, sel.l2));
                    }
                }
                Err(_) => prop_assert!((0..9).all(|j| !a(j / 3, j % 3))),
            }
        }

        /// Property 1: LQᵀ LQ is symmetric positive definite.
        #[test]
        fn lq_normal_matrix_is_positive_definite(c in arb_pose(0.5, 3.0), d in arb_pose(0.5, 1.0)) {
            prop_assume!(d.translation.norm() > 0.05);
            let fd = TensorFeatures::from_poses(&d, &d);
            // A failed selection never passes: it must be right to fail (no pair clears the
            // tolerance, checked here independently), and then the case is rejected, not
            // counted (proptest still needs its full count of accepted cases).
            let sel = ErrorSelection::choose(&fd, &d.rotation_matrix());
            if sel.is_err() {
                let admissible = (0..3).any(|l1| (0..3).any(|l2| {
                    let (a1, a2) = (fd.q_col(0, l1).norm_squared(), fd.q_col(1, l2).norm_squared());
                    a1.min(a2).min((a1 - a2).abs()) >= SELECTION_TOLERANCE
                }));
                prop_assert!(!admissible, "Algorithm 2 failed with an admissible pair at {:?}", d);
                prop_assume!(false, "no admissible pair at this pose");
            }
            let sel = sel.unwrap();
            let f = TensorFeatures::from_poses(&c, &d);
            let lq = sel.interaction_q(&f);
            let m = lq.transpose() * lq;
            prop_assert!((m - m.transpose()).norm() < 1e-12);
            let eig = m.symmetric_eigen();
            prop_assert!(eig.eigenvalues.min() > 0.0, "eigenvalues {}", eig.eigenvalues);
            // eq. (46): Q(11)ᵀQ(21) = 0 and the norms equal those at the desired pose
            prop_assert!(f.q_col(0, sel.l1).dot(&f.q_col(1, sel.l2)).abs() < 1e-9);
            prop_assert!((f.q_col(0, sel.l1).norm() - fd.q_col(0, sel.l1).norm()).abs() < 1e-9);
        }

        /// The cheirality test signs the tensor of any pose with points in front of the camera.
        #[test]
        fn sign_test_is_positive_for_true_tensor(c in arb_pose(0.3, 0.4), d in arb_pose(0.3, 0.4)) {
            prop_assume!(d.translation.norm() > 0.05);
            // scene in front of Fd
            let pts: Vec<Vec3> = (0..9).map(|k| Vec3::new(0.1 * (k % 3) as f64 - 0.1, 0.1 * (k / 3) as f64 - 0.1, 1.0 + 0.05 * k as f64)).collect();
            let star_from_d = d.inverse();
            let c_from_d = c.compose(&star_from_d);
            let ok = pts.iter().all(|x| star_from_d.transform(x).z > 0.1 && c_from_d.transform(x).z > 0.1);
            prop_assume!(ok);
            let ms: Vec<Vec3> = pts.iter().map(|x| { let p = star_from_d.transform(x); p / p.z }).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mc: Vec<Option<Vec3>> = pts.iter().map(|x| { let p = c_from_d.transform(x); Some(p / p.z) }).collect();
            let test = SignTest::new(&ms, &md, &d.translation, vec![1.0; 9]);
            let t = TrifocalTensor::from_poses(&c, &d);
            let (s, agree, total) = test.score(&t, &mc);
            prop_assert!(s > 0.0 && agree == total);
            let (s2, _, _) = test.score(&t.scaled(-3.0), &mc);
            prop_assert!(s2 < 0.0);
        }
    }

    #[test]
    fn q11_vanishes_when_dr_star_is_identity() {
        let d = pose([0.2, -0.1, 0.3], [0.0, 0.0, 0.0]);
        let f = TensorFeatures::from_poses(&pose([0.1, 0.0, 0.0], [0.1, 0.2, 0.3]), &d);
        assert!(f.q_col(0, 0).norm() < 1e-15);
        let sel =
            ErrorSelection::choose(&TensorFeatures::from_poses(&d, &d), &Mat3::identity()).unwrap();
        assert_ne!(
            sel.l1, 0,
            "Algorithm 2 must not pick the identically zero Q(11)"
        );
    }
}
