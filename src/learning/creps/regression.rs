//! Weighted ridge regression of the policy mean and the weighted residual covariance.

use nalgebra::{DMatrix, DVector};

use super::sums::{axpy, dot3};

/// `B = argmin Σ d_i |omega_i - B^T phi_i|² + lambda |B - B_prior|²_F`, i.e.
/// `(Φ^T D Φ + lambda s I) B = Φ^T D Ω + lambda s B_prior`, with the weights normalised to
/// `Σ d = 1` and `s` the mean diagonal of `Φ^T D Φ` (so `lambda` is scale-free).
/// `phi` is `N x m`, `omega` `N x n`; returns `m x n`, `None` if singular.
pub fn weighted_ridge(
    phi: &DMatrix<f64>,
    omega: &DMatrix<f64>,
    d: &DVector<f64>,
    lambda: f64,
    prior: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let sum = d.sum();
    let m = phi.ncols();
    let mut dphi = phi.clone();
    for i in 0..phi.nrows() {
        dphi.row_mut(i).scale_mut(d[i] / sum);
    }
    let mut pdp = dphi.tr_mul(phi);
    let mut pdo = dphi.tr_mul(omega);
    let s = (pdp.trace() / m as f64).max(1e-300);
    for j in 0..m {
        pdp[(j, j)] += lambda * s;
    }
    pdo += prior * (lambda * s);
    let chol = pdp.clone().cholesky();
    match chol {
        Some(c) => Some(c.solve(&pdo)),
        None => pdp.lu().solve(&pdo),
    }
    .filter(|b| b.iter().all(|v| v.is_finite()))
}

/// [`weighted_ridge`] with a structure: output `j` may only use the features `f` with
/// `mask[j][f]` (the other coefficients are 0). `mask` is `n x m`.
pub fn weighted_ridge_masked(
    phi: &DMatrix<f64>,
    omega: &DMatrix<f64>,
    d: &DVector<f64>,
    lambda: f64,
    prior: &DMatrix<f64>,
    mask: &[Vec<bool>],
) -> Option<DMatrix<f64>> {
    let (m, n) = (phi.ncols(), omega.ncols());
    let mut out = DMatrix::zeros(m, n);
    for (j, allowed) in mask.iter().enumerate().take(n) {
        let cols: Vec<usize> = (0..m).filter(|f| allowed[*f]).collect();
        if cols.is_empty() {
            continue;
        }
        let sub = phi.select_columns(cols.iter());
        let prior_j = DMatrix::from_fn(cols.len(), 1, |r, _| prior[(cols[r], j)]);
        let b = weighted_ridge(&sub, &omega.columns(j, 1).into_owned(), d, lambda, &prior_j)?;
        for (r, f) in cols.iter().enumerate() {
            out[(*f, j)] = b[(r, 0)];
        }
    }
    Some(out)
}

/// `Σ d_i r_i r_i^T / Z`, `r_i = omega_i - B^T phi_i`, `Z = ((Σd)² - Σd²) / Σd` (the
/// unbiased weighted estimate, spec §1), normalised by `Σd`.
pub fn weighted_covariance(
    phi: &DMatrix<f64>,
    omega: &DMatrix<f64>,
    d: &DVector<f64>,
    b: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (rows, n) = (omega.nrows(), omega.ncols());
    let sum = d.sum();
    let sum2: f64 = d.iter().map(|v| v * v).sum();
    let z = ((sum * sum - sum2) / sum).max(1e-300);
    // Residual columns r_j = omega_j - Φ b_j (contiguous), then the lower triangle of
    // Σ d_i r_i r_i^T, one weighted dot product per entry.
    let mut resid = omega.clone();
    for j in 0..n {
        let r = resid.column_mut(j);
        let r = r.data.into_slice_mut();
        for f in 0..phi.ncols() {
            axpy(r, -b[(f, j)], phi.column(f).as_slice());
        }
    }
    let col = |j: usize| &resid.as_slice()[j * rows..(j + 1) * rows];
    let w = d.as_slice();
    let mut cov = DMatrix::zeros(n, n);
    for a in 0..n {
        for c in 0..=a {
            let v = dot3(w, col(a), col(c)) / z;
            cov[(a, c)] = v;
            cov[(c, a)] = v;
        }
    }
    cov
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_linear_map_and_its_noise() {
        let n = 200;
        let mut rng = crate::rng::Rng::new(5);
        let phi = DMatrix::from_fn(n, 2, |_, j| if j == 0 { 1.0 } else { rng.normal() });
        let b_true = DMatrix::from_row_slice(2, 1, &[0.5, -2.0]);
        let omega = &phi * &b_true;
        let d = DVector::from_element(n, 1.0);
        let b = weighted_ridge(&phi, &omega, &d, 0.0, &DMatrix::zeros(2, 1)).unwrap();
        assert!((&b - &b_true).amax() < 1e-10);
        assert!(weighted_covariance(&phi, &omega, &d, &b).amax() < 1e-18);
        // Unit-variance noise: the unbiased estimate with equal weights is the sample
        // variance with N - 1.
        let noise = DMatrix::from_fn(n, 1, |i, _| if i % 2 == 0 { 1.0 } else { -1.0 });
        let c = weighted_covariance(&phi, &(&omega + &noise), &d, &b_true);
        assert!((c[(0, 0)] - n as f64 / (n as f64 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn ridge_pulls_toward_the_prior_not_zero() {
        let phi = DMatrix::from_element(3, 1, 1.0);
        let omega = DMatrix::from_element(3, 1, 10.0);
        let d = DVector::from_element(3, 1.0);
        let prior = DMatrix::from_element(1, 1, 10.0);
        let b = weighted_ridge(&phi, &omega, &d, 5.0, &prior).unwrap();
        assert!((b[(0, 0)] - 10.0).abs() < 1e-12);
    }
}
