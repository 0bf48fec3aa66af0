//! The small dense kernels of the update: dot products with independent accumulators
//! (a single running sum is one long chain of dependent adds and does not vectorise) and
//! `axpy`, over contiguous slices (feature and output columns of the pool matrices).

/// `y += a x`.
pub fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

/// `Σ a_i b_i` with four independent accumulators (no single add chain; vectorises).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `Σ w_i a_i b_i`, as [`dot`].
pub fn dot3(w: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (cw, ca, cb) = (w.chunks_exact(4), a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = cw
        .remainder()
        .iter()
        .zip(ca.remainder())
        .zip(cb.remainder())
        .map(|((w, x), y)| w * x * y)
        .sum();
    for ((w, x), y) in cw.zip(ca).zip(cb) {
        for l in 0..4 {
            acc[l] += w[l] * x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_plain_sums_for_every_tail_length() {
        for len in 0..11 {
            let a: Vec<f64> = (0..len).map(|i| 0.5 + i as f64).collect();
            let b: Vec<f64> = (0..len).map(|i| 1.0 - 0.25 * i as f64).collect();
            let w: Vec<f64> = (0..len).map(|i| (i % 3) as f64).collect();
            let d: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let d3: f64 = w.iter().zip(&a).zip(&b).map(|((w, x), y)| w * x * y).sum();
            assert!((dot(&a, &b) - d).abs() < 1e-12, "len {len}");
            assert!((dot3(&w, &a, &b) - d3).abs() < 1e-12, "len {len}");
            let mut y = b.clone();
            axpy(&mut y, 2.0, &a);
            for i in 0..len {
                assert_eq!(y[i], b[i] + 2.0 * a[i]);
            }
        }
    }
}
