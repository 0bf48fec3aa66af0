//! Numerical derivatives of sampled trajectories: 3-point differences for positions and
//! rotation vectors (exact for quadratics, any sample spacing).

use nalgebra::{UnitQuaternion, Vector3};

use super::error::{check_finite_quats, check_finite_vectors, check_len, check_times, Result};
use super::quaternion::{log_rv, rot_diff};

/// First and second time derivatives of a sampled 3-D signal.
pub type Derivatives = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// Weights of the first and second derivative at node `j` of the quadratic through
/// `(ts[i], f_i)`, `i = 0..3`.
fn lagrange3(ts: [f64; 3], j: usize) -> ([f64; 3], [f64; 3]) {
    let mut d1 = [0.0; 3];
    let mut d2 = [0.0; 3];
    for i in 0..3 {
        let (l, m) = ((i + 1) % 3, (i + 2) % 3);
        let den = (ts[i] - ts[l]) * (ts[i] - ts[m]);
        // L_i(t) = (t - t_l)(t - t_m) / den
        d1[i] = ((ts[j] - ts[l]) + (ts[j] - ts[m])) / den;
        d2[i] = 2.0 / den;
    }
    (d1, d2)
}

/// Indices of the 3-point stencil around sample `k` of `n >= 3`, and `k`'s place in it.
fn stencil(k: usize, n: usize) -> ([usize; 3], usize) {
    if k == 0 {
        ([0, 1, 2], 0)
    } else if k == n - 1 {
        ([n - 3, n - 2, n - 1], 2)
    } else {
        ([k - 1, k, k + 1], 1)
    }
}

fn derivs3(t: &[f64], f: &[Vector3<f64>]) -> Derivatives {
    let n = t.len();
    if n == 2 {
        let v = (f[1] - f[0]) / (t[1] - t[0]);
        return (vec![v; 2], vec![Vector3::zeros(); 2]);
    }
    let mut d1 = Vec::with_capacity(n);
    let mut d2 = Vec::with_capacity(n);
    for k in 0..n {
        let (idx, j) = stencil(k, n);
        let (w1, w2) = lagrange3([t[idx[0]], t[idx[1]], t[idx[2]]], j);
        d1.push(f[idx[0]] * w1[0] + f[idx[1]] * w1[1] + f[idx[2]] * w1[2]);
        d2.push(f[idx[0]] * w2[0] + f[idx[1]] * w2[1] + f[idx[2]] * w2[2]);
    }
    (d1, d2)
}

/// Velocities and accelerations by 3-point differences (central in the interior,
/// one-sided at the ends; exact for quadratics, any spacing). Times strictly increasing.
pub fn central_differences(t: &[f64], p: &[Vector3<f64>]) -> Result<Derivatives> {
    check_times(t)?;
    check_len("positions vs times", t.len(), p.len())?;
    check_finite_vectors("positions", p)?;
    Ok(derivs3(t, p))
}

/// Angular velocities (fixed frame, rad/s; `dq/dt = 1/2 omega * q`) and angular
/// accelerations: the 3-point derivative of the rotation vectors `r(q_i q̄_k)` of the
/// stencil relative to the sample `k`, then 3-point differences of `omega`.
pub fn angular_differences(t: &[f64], q: &[UnitQuaternion<f64>]) -> Result<Derivatives> {
    check_times(t)?;
    check_len("orientations vs times", t.len(), q.len())?;
    check_finite_quats("orientations", q)?;
    let n = t.len();
    let omega: Vec<Vector3<f64>> = if n == 2 {
        let w = rot_diff(&q[1], &q[0]) / (t[1] - t[0]);
        vec![w; 2]
    } else {
        (0..n)
            .map(|k| {
                let (idx, j) = stencil(k, n);
                let (w1, _) = lagrange3([t[idx[0]], t[idx[1]], t[idx[2]]], j);
                let qk = q[k];
                (0..3).fold(Vector3::zeros(), |acc, i| {
                    acc + log_rv(&(q[idx[i]] * qk.inverse())) * w1[i]
                })
            })
            .collect()
    };
    let (alpha, _) = derivs3(t, &omega);
    Ok((omega, alpha))
}

/// Speed `|dp/dt|` by 3-point differences.
pub fn speed(t: &[f64], p: &[Vector3<f64>]) -> Result<Vec<f64>> {
    Ok(central_differences(t, p)?
        .0
        .iter()
        .map(|v| v.norm())
        .collect())
}
