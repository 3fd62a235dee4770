//! Window sums in independent partial sums: a running total is a chain of dependent
//! additions (one every four cycles or so), eight interleaved ones are not, and the compiler
//! turns their lanes into SIMD instructions. The order of summation differs from a plain loop,
//! so the last bits do too.

/// Lanes of the f32 sums.
const LANES: usize = 8;

/// The f32 lanes are flushed into the f64 total every this many samples, so that no lane
/// adds up more than a short stretch of the window.
const FLUSH: usize = 32 * LANES;

/// Σ a·b over the common length, in eight f32 lanes flushed into f64.
pub(super) fn dot(a: &[f32], b: &[f32]) -> f64 {
    let mut total = 0.0f64;
    for (a, b) in a.chunks(FLUSH).zip(b.chunks(FLUSH)) {
        let mut lanes = [0.0f32; LANES];
        let (ea, eb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
        let (ra, rb) = (ea.remainder(), eb.remainder());
        for (x, y) in ea.zip(eb) {
            for l in 0..LANES {
                lanes[l] += x[l] * y[l];
            }
        }
        for (x, y) in ra.iter().zip(rb) {
            lanes[0] += x * y;
        }
        total += lanes.iter().map(|&v| v as f64).sum::<f64>();
    }
    total
}

/// Σ a over the slice, in eight f32 lanes flushed into f64.
pub(super) fn sum(a: &[f32]) -> f64 {
    let mut total = 0.0f64;
    for a in a.chunks(FLUSH) {
        let mut lanes = [0.0f32; LANES];
        let ea = a.chunks_exact(LANES);
        let ra = ea.remainder();
        for x in ea {
            for l in 0..LANES {
                lanes[l] += x[l];
            }
        }
        lanes[0] += ra.iter().sum::<f32>();
        total += lanes.iter().map(|&v| v as f64).sum::<f64>();
    }
    total
}

/// (Σ i, Σ i², Σ i·t) over the common length, in f64 (four lanes each): the ZNCC near 1
/// needs more than f32 sums resolve.
pub(super) fn moments(i: &[f32], t: &[f32]) -> (f64, f64, f64) {
    let (mut s, mut ss, mut st) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let (ei, et) = (i.chunks_exact(4), t.chunks_exact(4));
    let (ri, rt) = (ei.remainder(), et.remainder());
    for (x, y) in ei.zip(et) {
        for l in 0..4 {
            let (x, y) = (x[l] as f64, y[l] as f64);
            s[l] += x;
            ss[l] += x * x;
            st[l] += x * y;
        }
    }
    for (&x, &y) in ri.iter().zip(rt) {
        let (x, y) = (x as f64, y as f64);
        s[0] += x;
        ss[0] += x * x;
        st[0] += x * y;
    }
    let total = |v: [f64; 4]| (v[0] + v[1]) + (v[2] + v[3]);
    (total(s), total(ss), total(st))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_sums_match_plain_sums() {
        for n in [0usize, 1, 7, 8, 9, 225, 257, 4225] {
            let a: Vec<f32> = (0..n).map(|k| (k % 13) as f32 - 6.0).collect();
            let b: Vec<f32> = (0..n).map(|k| (k % 7) as f32 * 0.5).collect();
            let plain_dot: f64 = a.iter().zip(&b).map(|(x, y)| (x * y) as f64).sum();
            assert_eq!(dot(&a, &b), plain_dot);
            assert_eq!(sum(&a), a.iter().map(|&x| x as f64).sum::<f64>());
            let (s, ss, st) = moments(&a, &b);
            assert_eq!(s, sum(&a));
            assert_eq!(ss, a.iter().map(|&x| (x * x) as f64).sum::<f64>());
            assert_eq!(st, plain_dot);
        }
    }
}
