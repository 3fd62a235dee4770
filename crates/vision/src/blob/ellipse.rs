//! vpDot2's shape test: a blob fills the ellipse of its second moments and background
//! surrounds it, so that a dot merged with another region, or a region that is not a dot,
//! fails.

use super::segment::{Fill, Measure, Segmenter};

/// The inner ellipse of the shape test at this fraction of the moment ellipse (vpDot2's
/// ellipsoid shape precision, 0.65), the outer one at 2 − this.
pub(super) const ELLIPSE_INNER: f64 = 0.65;
/// Points of each ellipse (of 20) that may fail the shape test.
pub(super) const ELLIPSE_BAD: usize = 1;

/// (cos, sin) of the 20 points on the blob's moment ellipse tested by
/// [`Segmenter::ellipse_fits`], every 18°.
const ELLIPSE_ANGLES: [(f64, f64); 20] = {
    // cos and sin of k·18° for k = 0..5 (the rest by symmetry)
    const C: [f64; 6] = [
        1.0,
        0.951_056_516_295_153_5,
        0.809_016_994_374_947_5,
        0.587_785_252_292_473_1,
        0.309_016_994_374_947_5,
        0.0,
    ];
    let mut out = [(0.0, 0.0); 20];
    let mut k = 0;
    while k < 20 {
        // quadrant q, step j within it: angle = 90°·q + 18°·j, j < 5
        let (q, j) = (k / 5, k % 5);
        let (c, s) = (C[j], C[5 - j]);
        out[k] = match q {
            0 => (c, s),
            1 => (-s, c),
            2 => (-c, -s),
            _ => (s, -c),
        };
        k += 1;
    }
    out
};

/// `x.round() as i64` (halves away from zero) for |x| < 2⁵², without the call into the maths
/// library that `round` is on the baseline x86-64 target (the test rounds 80 points a dot).
#[inline]
fn round(x: f64) -> i64 {
    let whole = x as i64;
    // exact: x and its whole part are within one binade's spacing
    let frac = x - whole as f64;
    whole + (frac >= 0.5) as i64 - (frac <= -0.5) as i64
}

impl Segmenter {
    /// vpDot2's shape test on the component of `fill`: the points of its moment ellipse shrunk
    /// to `inner` of its size lie in the component, those of the ellipse grown to 2 − `inner`
    /// (plus a pixel) lie outside it (beyond the image counts as outside); at most `bad` of
    /// each may fail. A blob that merged with another region, or that is not an ellipse,
    /// fails; a separate blob nearby does not count (vpDot2 tests grey levels only, so it
    /// also loses a dot that comes close to another).
    pub fn ellipse_fits(&self, fill: &Fill, m: &Measure, inner: f64, bad: usize) -> bool {
        let (w, h) = self.size();
        let (w, h) = (w as i64, h as i64);
        let (l1, l2) = m.eigen();
        let (cxx, cyy, cxy) = m.cov;
        let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
        // semi-axes of the uniform ellipse with these second moments
        let (a, b) = (2.0 * l1.sqrt(), 2.0 * l2.sqrt());
        let (ca, sa) = (angle.cos(), angle.sin());
        let ours = |r_a: f64, r_b: f64, ct: f64, st: f64| -> Option<bool> {
            let x = m.centre.x + r_a * ca * ct - r_b * sa * st;
            let y = m.centre.y + r_a * sa * ct + r_b * ca * st;
            let (xi, yi) = (round(x), round(y));
            (xi >= 0 && yi >= 0 && xi < w && yi < h)
                .then(|| self.stamp_at(xi as usize, yi as usize) == fill.label)
        };
        let (mut bad_in, mut bad_out) = (0, 0);
        let (ia, ib) = (inner * (a - 1.0).max(0.0), inner * (b - 1.0).max(0.0));
        let outer = 2.0 - inner;
        let (oa, ob) = (outer * (a + 1.0), outer * (b + 1.0));
        for &(ct, st) in &ELLIPSE_ANGLES {
            if ours(ia, ib, ct, st) == Some(false) {
                bad_in += 1;
            }
            if ours(oa, ob, ct, st) == Some(true) {
                bad_out += 1;
            }
        }
        bad_in <= bad && bad_out <= bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_is_the_standard_rounding() {
        let mut x: f64 = -400.0;
        while x <= 400.0 {
            // every quarter (ties included) and points beside them
            for v in [x, x.next_up(), x.next_down(), x + 0.123_456_789] {
                assert_eq!(round(v), v.round() as i64, "{v}");
            }
            x += 0.25;
        }
        assert_eq!(round(0.499_999_999_999_999_94), 0);
        assert_eq!(round(f64::NAN), 0);
    }

    #[test]
    fn ellipse_angles_are_every_18_degrees() {
        for (k, &(c, s)) in ELLIPSE_ANGLES.iter().enumerate() {
            let t = (18.0 * k as f64).to_radians();
            assert!(
                (c - t.cos()).abs() < 1e-15 && (s - t.sin()).abs() < 1e-15,
                "{k}"
            );
        }
    }
}
