//! Gaussian basis functions over the phase and the forcing term they span.
//!
//! `psi_i(x) = exp(-h_i (x - c_i)^2)`, `i = 0..n`, with centres spaced evenly in **time**
//! over the nominal movement: `c_i = exp(-alpha_x i / (n - 1))` (so `c_0 = 1` at `t = 0`
//! and `c_{n-1} = x(tau)`), and widths from the neighbouring centre so that a basis
//! function has the value `overlap` at its neighbour's centre:
//! `h_i = -ln(overlap) / (c_{i+1} - c_i)^2`, the last one copying its predecessor
//! (as in `movement_primitives`).
//!
//! The forcing term is the normalised, phase-gated mixture
//! `f(x) = x * sum_i psi_i(x) w_i / sum_i psi_i(x)`.
//!
//! The normalisation is evaluated with a running minimum of the exponents (an "online
//! soft-max"): `psi_i / sum psi` is computed as `exp(-(e_i - m)) / sum exp(-(e_j - m))`
//! with `m = min e_j`, which never underflows to 0/0 — even for 150 narrow basis
//! functions and phases far past the last centre — in a single allocation-free pass
//! that starts at the centre nearest to the phase and stops on each side where the
//! relative activation falls below `exp(-50)` (far below `f64::EPSILON`), so only the ~15
//! basis functions around the phase are evaluated, whatever their number.

use nalgebra::{DMatrix, Vector3};

use super::error::{DmpError, Result};

/// Exponent difference beyond which a basis function's normalised activation
/// (`< exp(-25)` ≈ 1.4e-11 relative to the largest) is skipped in the forcing term: it
/// changes a roll-out by far less than a nanometre and saves a sixth of the basis evaluations.
const NEGLIGIBLE: f64 = 25.0;

/// Centres and widths of the basis functions.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisFunctions {
    centres: Vec<f64>,
    widths: Vec<f64>,
    alpha_x: f64,
}

impl BasisFunctions {
    /// `n >= 2` basis functions evenly spaced in time for the decay `alpha_x`, with
    /// neighbouring activation `overlap` in (0, 1).
    pub fn new(n: usize, alpha_x: f64, overlap: f64) -> Result<Self> {
        if n < 2 {
            return Err(DmpError::InvalidParameter {
                name: "num_basis",
                value: n as f64,
                reason: "at least 2 basis functions are needed",
            });
        }
        if !(alpha_x.is_finite() && alpha_x > 0.0) {
            return Err(DmpError::InvalidParameter {
                name: "alpha_x",
                value: alpha_x,
                reason: "must be finite and > 0",
            });
        }
        if !(overlap.is_finite() && overlap > 0.0 && overlap < 1.0) {
            return Err(DmpError::InvalidParameter {
                name: "overlap",
                value: overlap,
                reason: "must be in (0, 1)",
            });
        }
        let log_overlap = -overlap.ln();
        let centres: Vec<f64> = (0..n)
            .map(|i| (-alpha_x * i as f64 / (n - 1) as f64).exp())
            .collect();
        let mut widths = vec![0.0; n];
        for i in 0..n - 1 {
            let d = centres[i + 1] - centres[i];
            widths[i] = log_overlap / (d * d);
        }
        widths[n - 1] = widths[n - 2];
        Ok(Self {
            centres,
            widths,
            alpha_x,
        })
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false (at least two basis functions exist).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Centres `c_i` (phase values, decreasing from 1).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// Widths `h_i`.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Regression features at phase `x`: `out[i] = x psi_i(x) / sum_j psi_j(x)`.
    /// `out.len()` must equal [`Self::len`].
    pub fn features_into(&self, x: f64, out: &mut [f64]) -> Result<()> {
        if out.len() != self.len() {
            return Err(DmpError::DimensionMismatch {
                what: "basis feature buffer".into(),
                expected: self.len(),
                got: out.len(),
            });
        }
        let mut m = f64::INFINITY;
        for (o, (&c, &h)) in out.iter_mut().zip(self.centres.iter().zip(&self.widths)) {
            let d = x - c;
            *o = h * d * d;
            m = m.min(*o);
        }
        let mut s = 0.0;
        for o in out.iter_mut() {
            *o = (m - *o).exp();
            s += *o;
        }
        let scale = x / s;
        for o in out.iter_mut() {
            *o *= scale;
        }
        Ok(())
    }

    /// Forcing term `f(x)` of a 3-row weight matrix (`3 x len`).
    #[inline]
    pub fn forcing(&self, x: f64, w: &DMatrix<f64>) -> Vector3<f64> {
        self.forcing_impl(x, w.as_slice(), None).0
    }

    /// Forcing terms of two 3-row weight matrices sharing the phase (position and
    /// orientation of a Cartesian DMP) in one pass.
    #[inline]
    pub fn forcing_pair(
        &self,
        x: f64,
        w1: &DMatrix<f64>,
        w2: &DMatrix<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        self.forcing_impl(x, w1.as_slice(), Some(w2.as_slice()))
    }

    /// Index of the centre nearest to `x` in log-phase (time): `round(-ln(x) (n-1) / alpha_x)`.
    #[inline]
    fn nearest(&self, x: f64) -> usize {
        let n = self.len();
        if x >= 1.0 {
            0
        } else if x > 0.0 {
            let i = (-x.ln() * (n - 1) as f64 / self.alpha_x).round();
            if i >= (n - 1) as f64 {
                n - 1
            } else {
                i as usize
            }
        } else {
            n - 1
        }
    }

    /// Column-major `3 x n` slices: column `i` is `w[3i..3i+3]`. Callers guarantee the
    /// shapes (the DMP types validate them on construction).
    ///
    /// Starts at the centre nearest to `x` and walks outwards on both sides until the
    /// exponent exceeds the running minimum by [`NEGLIGIBLE`]: `e_i = h_i (x - c_i)^2` grows
    /// monotonically away from its minimum (the centres are geometric and the widths follow
    /// the spacing), so everything beyond is negligible too. The cost is independent of the
    /// number of basis functions.
    #[inline]
    fn forcing_impl(&self, x: f64, w1: &[f64], w2: Option<&[f64]>) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.len().min(w1.len() / 3);
        if n == 0 || !x.is_finite() {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let mut acc = Accumulator::new();
        let i0 = self.nearest(x).min(n - 1);
        for i in (0..=i0).rev() {
            if !acc.add(self, x, i, w1, w2) {
                break;
            }
        }
        for i in i0 + 1..n {
            if !acc.add(self, x, i, w1, w2) {
                break;
            }
        }
        acc.finish(x)
    }
}

/// Running (online soft-max) sums of the normalised basis mixture.
struct Accumulator {
    m: f64,
    s: f64,
    a: [f64; 3],
    b: [f64; 3],
}

impl Accumulator {
    #[inline]
    fn new() -> Self {
        Self {
            m: f64::INFINITY,
            s: 0.0,
            a: [0.0; 3],
            b: [0.0; 3],
        }
    }

    /// Adds basis function `i`; false when it is negligible (stop walking this side).
    #[inline]
    fn add(
        &mut self,
        bf: &BasisFunctions,
        x: f64,
        i: usize,
        w1: &[f64],
        w2: Option<&[f64]>,
    ) -> bool {
        let d = x - bf.centres[i];
        let e = bf.widths[i] * d * d;
        let p = if e < self.m {
            // rescale the running sums to the new minimum
            let r = (e - self.m).exp();
            self.s *= r;
            for k in 0..3 {
                self.a[k] *= r;
                self.b[k] *= r;
            }
            self.m = e;
            1.0
        } else {
            let de = self.m - e;
            if de < -NEGLIGIBLE {
                return false;
            }
            de.exp()
        };
        self.s += p;
        for (a, c) in self.a.iter_mut().zip(&w1[3 * i..3 * i + 3]) {
            *a += p * c;
        }
        if let Some(w2) = w2 {
            for (b, c) in self.b.iter_mut().zip(&w2[3 * i..3 * i + 3]) {
                *b += p * c;
            }
        }
        true
    }

    #[inline]
    fn finish(&self, x: f64) -> (Vector3<f64>, Vector3<f64>) {
        if self.s > 0.0 {
            let g = x / self.s;
            (
                Vector3::new(self.a[0] * g, self.a[1] * g, self.a[2] * g),
                Vector3::new(self.b[0] * g, self.b[1] * g, self.b[2] * g),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn centres_are_even_in_time_and_widths_give_overlap() {
        let alpha_x = -(0.01f64).ln();
        let b = BasisFunctions::new(11, alpha_x, 0.5).unwrap();
        assert!((b.centres()[0] - 1.0).abs() < 1e-15);
        assert!((b.centres()[10] - 0.01).abs() < 1e-12);
        for i in 0..10 {
            let d = b.centres()[i + 1] - b.centres()[i];
            let psi = (-b.widths()[i] * d * d).exp();
            assert!((psi - 0.5).abs() < 1e-12);
        }
        assert_eq!(b.widths()[10], b.widths()[9]);
    }

    #[test]
    fn features_are_normalised_and_forcing_matches() {
        let b = BasisFunctions::new(150, 4.6, 0.5).unwrap();
        let mut w = DMatrix::zeros(3, 150);
        for i in 0..150 {
            w[(0, i)] = 1.0;
            w[(1, i)] = i as f64;
            w[(2, i)] = -2.0;
        }
        let mut feat = vec![0.0; 150];
        for &x in &[1.0, 0.5, 0.01, 1e-6, 0.0] {
            b.features_into(x, &mut feat).unwrap();
            let s: f64 = feat.iter().sum();
            assert!((s - x).abs() < 1e-12, "sum {s} at x {x}");
            let f = b.forcing(x, &w);
            assert!((f[0] - x).abs() < 1e-12);
            assert!((f[2] + 2.0 * x).abs() < 1e-12);
            let f1: f64 = (0..150).map(|i| feat[i] * i as f64).sum();
            assert!((f[1] - f1).abs() < 1e-9 * (1.0 + f1.abs()));
            let (p, q) = b.forcing_pair(x, &w, &w);
            assert_eq!(p, f);
            assert_eq!(q, f);
            assert!(f.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn windowed_forcing_equals_full_sum() {
        for &n in &[2usize, 3, 7, 50, 150, 400] {
            for &overlap in &[0.05, 0.5, 0.95] {
                let b = BasisFunctions::new(n, 4.605, overlap).unwrap();
                let mut w = DMatrix::zeros(3, n);
                for i in 0..n {
                    w[(0, i)] = (i as f64 * 0.37).sin();
                    w[(1, i)] = 1.0 + (i % 5) as f64;
                    w[(2, i)] = -(i as f64).sqrt();
                }
                let mut feat = vec![0.0; n];
                for k in 0..=2000 {
                    let x = if k == 2000 {
                        0.0
                    } else {
                        (-(k as f64) * 0.004).exp()
                    };
                    b.features_into(x, &mut feat).unwrap();
                    let f = b.forcing(x, &w);
                    for d in 0..3 {
                        let full: f64 = (0..n).map(|i| feat[i] * w[(d, i)]).sum();
                        // each skipped basis weighs < exp(-NEGLIGIBLE) of the sum
                        let skipped = n as f64 * (-NEGLIGIBLE).exp();
                        let scale = 1e-12 * (1.0 + full.abs()) + skipped * x * w.row(d).abs().max();
                        assert!(
                            (f[d] - full).abs() < scale,
                            "n {n} overlap {overlap} x {x}: {} vs {full}",
                            f[d]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(BasisFunctions::new(1, 4.6, 0.5).is_err());
        assert!(BasisFunctions::new(10, -1.0, 0.5).is_err());
        assert!(BasisFunctions::new(10, 4.6, 1.0).is_err());
        let b = BasisFunctions::new(10, 4.6, 0.5).unwrap();
        assert!(b.features_into(0.5, &mut [0.0; 3]).is_err());
    }
}
