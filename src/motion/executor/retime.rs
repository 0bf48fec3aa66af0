//! Slowing a sampled path down where the limits demand it, and only there.
//!
//! Each segment of the path (nominally `dt` long) gets a speed multiplier `w <= 1` no larger
//! than its [`SpeedCaps`](crate::motion::limiters::SpeedCaps) cap. The multiplier changes
//! at most `rate` per second of real time, in both directions (a backward pass slows down
//! *before* a slow zone, a forward pass speeds up after it), so the velocity stays
//! continuous and the extra acceleration is bounded by `rate · v`. A motion that starts
//! moving (a replan mid-motion) keeps `w = 1` on its first segment and lowers it no faster
//! than the rate, so it starts at the running velocity (continuity wins over a cap the
//! running motion already met); from rest any multiplier starts continuously. A segment
//! lasts `dt / w`: the path is unchanged, only its timing.

/// Speed multiplier per segment for `caps` on segments of nominal durations `dt`;
/// `moving_start`: the first segment keeps the nominal speed.
pub fn multipliers(dt: &[f64], caps: &[f64], rate: f64, moving_start: bool) -> Vec<f64> {
    let n = caps.len();
    let mut w: Vec<f64> = caps
        .iter()
        .map(|c| {
            if c.is_finite() {
                c.clamp(1e-6, 1.0)
            } else {
                1e-6
            }
        })
        .collect();
    if n == 0 {
        return w;
    }
    // backward: never arrive at a slower segment faster than the rate allows
    for k in (0..n - 1).rev() {
        let after = w[k + 1] + rate * dt[k + 1] / w[k + 1];
        w[k] = w[k].min(after);
    }
    // forward: speed up no faster than the rate allows, starting from w = 1; from a moving
    // start also slow down no faster than it
    let mut prev = 1.0;
    let mut prev_dt = 0.0;
    for k in 0..n {
        let up = prev + rate * prev_dt;
        w[k] = w[k].min(up);
        if moving_start {
            w[k] = w[k].max((prev - rate * prev_dt).max(1e-6));
        }
        prev = w[k];
        prev_dt = dt[k] / w[k];
    }
    w
}

/// The times of the points after the slow-down: `t[0]`, then each segment `dt / w` long.
pub fn retimed(t: &[f64], w: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(t.len());
    let Some(&first) = t.first() else {
        return out;
    };
    out.push(first);
    for k in 1..t.len() {
        let d = (t[k] - t[k - 1]) / w[k - 1];
        out.push(out[k - 1] + d);
    }
    out
}

/// Velocity at the inner point `k` of a path sampled at non-uniform times: the derivative
/// of the quadratic through points `k - 1`, `k`, `k + 1`.
pub fn velocity_at<T>(t: &[f64], x: &[T], k: usize) -> T
where
    T: Copy
        + std::ops::Sub<Output = T>
        + std::ops::Mul<f64, Output = T>
        + std::ops::Add<Output = T>,
{
    let (h1, h2) = (t[k] - t[k - 1], t[k + 1] - t[k]);
    let back = (x[k] - x[k - 1]) * (1.0 / h1);
    let fwd = (x[k + 1] - x[k]) * (1.0 / h2);
    back * (h2 / (h1 + h2)) + fwd * (h1 / (h1 + h2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multipliers_meet_the_caps_and_change_at_the_rate() {
        let dt = vec![0.01; 400];
        let mut caps = vec![1.0; 400];
        for c in &mut caps[200..300] {
            *c = 0.4;
        }
        let w = multipliers(&dt, &caps, 2.0, false);
        for (wk, ck) in w.iter().zip(&caps) {
            assert!(*wk <= *ck + 1e-12);
        }
        assert_eq!(w[0], 1.0);
        // it slows down before the slow zone and speeds up after it
        assert!(w[199] < 1.0 && w[199] >= 0.4);
        assert!(w[300] < 1.0);
        assert_eq!(w[399], 1.0);
        // change per second of real time within the rate
        let t = retimed(&(0..=400).map(|k| k as f64 * 0.01).collect::<Vec<_>>(), &w);
        for k in 1..w.len() {
            let dtau = t[k] - t[k - 1];
            assert!(
                (w[k] - w[k - 1]).abs() <= 2.0 * dtau.max(t[k + 1] - t[k]) + 1e-9,
                "{k}"
            );
        }
        // the slowed zone lasts 1 / 0.4 of its nominal time
        assert!((t[300] - t[200] - 1.0 / 0.4).abs() < 1e-9);
    }

    #[test]
    fn a_tight_first_cap_is_met_at_once_from_rest_and_gradually_in_motion() {
        let w = multipliers(&[0.01; 3], &[0.5, 1.0, 1.0], 1.0, false);
        assert_eq!(w[0], 0.5);
        assert!(w[1] > 0.5 && w[1] <= 0.52 + 1e-12, "{w:?}");
        let w = multipliers(&[0.01; 40], &[0.5; 40], 1.0, true);
        assert_eq!(w[0], 1.0);
        assert!((w[1] - 0.99).abs() < 1e-12, "{w:?}");
        assert!(w.windows(2).all(|p| p[1] <= p[0]));
    }

    #[test]
    fn velocity_of_a_quadratic_is_exact_at_any_spacing() {
        let t = [0.0, 0.1, 0.35];
        let x: Vec<f64> = t.iter().map(|t| 3.0 * t * t + t).collect();
        assert!((velocity_at(&t, &x, 1) - (6.0 * 0.1 + 1.0)).abs() < 1e-12);
    }
}
