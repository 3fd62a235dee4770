//! Summary statistics of the studies.

use serde::{Deserialize, Serialize};

/// Mean and median of a sample (NaN values, from runs that could not be set up, left out).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanMedian {
    pub mean: f64,
    pub median: f64,
}

impl MeanMedian {
    pub fn of(values: impl IntoIterator<Item = f64>) -> MeanMedian {
        let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
        if v.is_empty() {
            return MeanMedian {
                mean: f64::NAN,
                median: f64::NAN,
            };
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        MeanMedian {
            mean: v.iter().sum::<f64>() / n as f64,
            median,
        }
    }
}

/// Successes over trials in one bin of a convergence-domain study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinRate {
    /// The bin [lo, hi).
    pub lo: f64,
    pub hi: f64,
    pub trials: usize,
    pub successes: usize,
    /// successes / trials (NaN, written null, for an empty bin).
    pub rate: f64,
}

impl BinRate {
    pub fn new(lo: f64, hi: f64, trials: usize, successes: usize) -> BinRate {
        BinRate {
            lo,
            hi,
            trials,
            successes,
            rate: if trials == 0 {
                f64::NAN
            } else {
                successes as f64 / trials as f64
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_median() {
        let m = MeanMedian::of([3.0, 1.0, 2.0, f64::NAN, 10.0]);
        assert_eq!(m.mean, 4.0);
        assert_eq!(m.median, 2.5);
        let m = MeanMedian::of([5.0, 1.0, 3.0]);
        assert_eq!((m.mean, m.median), (3.0, 3.0));
        assert!(MeanMedian::of([]).mean.is_nan());
    }

    #[test]
    fn bin_rates() {
        assert_eq!(BinRate::new(0.0, 15.0, 4, 3).rate, 0.75);
        assert!(BinRate::new(0.0, 15.0, 0, 0).rate.is_nan());
    }
}
