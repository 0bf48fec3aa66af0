//! Demonstration preprocessing for real motion-capture data.
//!
//! Pure functions over `(t, p, q)` — times (s), positions (m) and orientations; the
//! orientation slice may be empty when only positions are recorded. The usual pipeline
//! ([`prepare_demonstration`]) is:
//!
//! 1. [`remove_duplicates`] — mocap systems repeat frames: drop every sample whose time
//!    does not increase over the last kept sample, and every exact duplicate (bit-equal
//!    position and orientation) of the last kept sample.
//! 2. [`resample`] to a fixed period (linear interpolation for positions, slerp for
//!    orientations) — the filter needs uniform sampling.
//! 3. [`lowpass_positions`] / [`lowpass_orientations`] — zero-phase low-pass: a 2nd-order
//!    Butterworth run forward and backward ([`filtfilt`], like `scipy.signal.filtfilt`
//!    with its default odd-reflection padding of `3 * max(len(a), len(b)) = 9` samples and
//!    steady-state initial conditions), so the filtered signal has no lag and an
//!    effective 4th-order magnitude response `|H|²`.
//! 4. [`select_segment`] `[start, end]` — after filtering, so the segment edges carry no
//!    filter transients. [`find_transfer_segment`] finds it automatically.
//! 5. [`central_differences`] / [`angular_differences`] — velocities and accelerations
//!    (3-point Lagrange derivatives, second order in the interior, valid for non-uniform
//!    spacing).
//!
//! ## Automatic segment: "from rest to transfer"
//!
//! [`find_transfer_segment`] takes the object's speed profile (filtered!) and optionally a
//! force magnitude signal with its own time stamps (e.g. the receiver's grip force):
//!
//! * rest threshold `v_rest = max(rest_fraction * v_peak, rest_speed)` (defaults 5 % of
//!   the peak and 0.02 m/s);
//! * with a force signal: `t_force` = first upward crossing of `force_threshold` inside
//!   the search window; the main motion peak is the maximum speed before `t_force`, and
//!   the segment ends at `t_force` (the receiver has gripped the object);
//! * without one (or if the force never crosses the threshold after the peak): the peak is
//!   the global maximum of the speed inside the window, and the segment ends at the first
//!   sample after the peak whose speed is below `v_rest` (or the window's end);
//! * start = the last sample before the peak whose speed is below `v_rest` (or the
//!   window's start).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::derivatives::{angular_differences, central_differences};
use super::error::{
    check_finite_quats, check_finite_scalars, check_finite_vectors, check_len, check_times,
    DmpError, Result,
};
use super::learn::Demonstration;
use super::quaternion::slerp;

/// Time-stamped poses; `q` is empty when there is no orientation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// Times (s).
    pub t: Vec<f64>,
    /// Positions (m).
    pub p: Vec<Vector3<f64>>,
    /// Orientations (empty or same length as `t`).
    pub q: Vec<UnitQuaternion<f64>>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

fn check_inputs(t: &[f64], p: &[Vector3<f64>], q: &[UnitQuaternion<f64>]) -> Result<()> {
    if t.is_empty() {
        return Err(DmpError::EmptyDemonstration);
    }
    check_len("positions vs times", t.len(), p.len())?;
    if !q.is_empty() {
        check_len("orientations vs times", t.len(), q.len())?;
    }
    check_finite_scalars("times", t)?;
    check_finite_vectors("positions", p)?;
    check_finite_quats("orientations", q)?;
    Ok(())
}

/// Samples with `start <= t <= end` (at least two must remain).
pub fn select_segment(
    t: &[f64],
    p: &[Vector3<f64>],
    q: &[UnitQuaternion<f64>],
    start: f64,
    end: f64,
) -> Result<Samples> {
    check_inputs(t, p, q)?;
    if !(start.is_finite() && end.is_finite() && start < end) {
        return Err(DmpError::InvalidParameter {
            name: "segment start",
            value: start,
            reason: "segment needs finite start < end",
        });
    }
    let mut out = Samples::default();
    for k in 0..t.len() {
        if t[k] >= start && t[k] <= end {
            out.t.push(t[k]);
            out.p.push(p[k]);
            if !q.is_empty() {
                out.q.push(q[k]);
            }
        }
    }
    match out.len() {
        0 => Err(DmpError::EmptyDemonstration),
        1 => Err(DmpError::SingleSample),
        _ => Ok(out),
    }
}

/// Drops samples whose time does not increase over the last kept sample and exact
/// repeats of the last kept sample (mocap duplicate frames). Returns the cleaned samples
/// and the number removed.
pub fn remove_duplicates(
    t: &[f64],
    p: &[Vector3<f64>],
    q: &[UnitQuaternion<f64>],
) -> Result<(Samples, usize)> {
    check_inputs(t, p, q)?;
    let has_q = !q.is_empty();
    let mut out = Samples {
        t: vec![t[0]],
        p: vec![p[0]],
        q: if has_q { vec![q[0]] } else { Vec::new() },
    };
    let mut removed = 0;
    let mut last = 0;
    for k in 1..t.len() {
        let dup = p[k] == p[last] && (!has_q || q[k].coords == q[last].coords);
        if t[k] <= t[last] || dup {
            removed += 1;
            continue;
        }
        out.t.push(t[k]);
        out.p.push(p[k]);
        if has_q {
            out.q.push(q[k]);
        }
        last = k;
    }
    Ok((out, removed))
}

/// Resamples to `t0, t0 + period, ...` up to the last time (linear positions, slerp
/// orientations). Times must be strictly increasing.
pub fn resample(
    t: &[f64],
    p: &[Vector3<f64>],
    q: &[UnitQuaternion<f64>],
    period: f64,
) -> Result<Samples> {
    check_inputs(t, p, q)?;
    check_times(t)?;
    super::error::check_dt(period)?;
    let t0 = t[0];
    let span = t[t.len() - 1] - t0;
    let n = super::rollout::num_steps(span, period)?;
    let n = if n as f64 * period > span * (1.0 + 1e-12) + 1e-12 {
        n - 1
    } else {
        n
    };
    let has_q = !q.is_empty();
    let mut out = Samples {
        t: Vec::with_capacity(n + 1),
        p: Vec::with_capacity(n + 1),
        q: Vec::with_capacity(if has_q { n + 1 } else { 0 }),
    };
    let mut j = 0;
    for k in 0..=n {
        let tk = (t0 + k as f64 * period).min(t[t.len() - 1]);
        while j + 2 < t.len() && t[j + 1] < tk {
            j += 1;
        }
        let (ta, tb) = (t[j], t[j + 1]);
        let s = ((tk - ta) / (tb - ta)).clamp(0.0, 1.0);
        out.t.push(tk);
        out.p.push(p[j] + (p[j + 1] - p[j]) * s);
        if has_q {
            out.q.push(slerp(&q[j], &q[j + 1], s));
        }
    }
    Ok(out)
}

/// Coefficients `(b, a)` (with `a[0] = 1`) of a 2nd-order Butterworth low-pass with
/// cut-off `fc` Hz at sample rate `fs` Hz (bilinear transform with pre-warping; same
/// as `scipy.signal.butter(2, fc / (fs / 2))`).
pub fn butterworth2(fc: f64, fs: f64) -> Result<([f64; 3], [f64; 3])> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(DmpError::InvalidParameter {
            name: "sample rate fs",
            value: fs,
            reason: "must be finite and > 0",
        });
    }
    if !(fc.is_finite() && fc > 0.0 && fc < 0.5 * fs) {
        return Err(DmpError::InvalidParameter {
            name: "cut-off fc",
            value: fc,
            reason: "must be in (0, fs/2)",
        });
    }
    let w = (std::f64::consts::PI * fc / fs).tan();
    let s2 = std::f64::consts::SQRT_2;
    let d = 1.0 + s2 * w + w * w;
    let b0 = w * w / d;
    Ok((
        [b0, 2.0 * b0, b0],
        [1.0, 2.0 * (w * w - 1.0) / d, (1.0 - s2 * w + w * w) / d],
    ))
}

/// Direct-form-II-transposed filter of order 2 with initial state `zi`.
fn lfilter2(b: &[f64; 3], a: &[f64; 3], x: &[f64], zi: [f64; 2]) -> Vec<f64> {
    let (mut z0, mut z1) = (zi[0], zi[1]);
    x.iter()
        .map(|&xi| {
            let y = b[0] * xi + z0;
            z0 = b[1] * xi - a[1] * y + z1;
            z1 = b[2] * xi - a[2] * y;
            y
        })
        .collect()
}

/// Steady-state initial conditions for a unit step (`scipy.signal.lfilter_zi`).
fn lfilter_zi2(b: &[f64; 3], a: &[f64; 3]) -> Result<[f64; 2]> {
    let den = 1.0 + a[1] + a[2];
    if den.abs() < 1e-300 {
        return Err(DmpError::Numerical("filter has a pole at z = 1".into()));
    }
    let b1 = b[1] - a[1] * b[0];
    let b2 = b[2] - a[2] * b[0];
    let z0 = (b1 + b2) / den;
    Ok([z0, b2 - a[2] * z0])
}

/// Padding length used by [`filtfilt`] (scipy's default `3 * max(len(a), len(b))`).
pub const FILTFILT_PADLEN: usize = 9;

/// Zero-phase forward–backward filtering with a 2nd-order IIR filter `(b, a)` (`a[0]` = 1),
/// odd-reflection padding of [`FILTFILT_PADLEN`] samples at both ends and steady-state
/// initial conditions — the behaviour of `scipy.signal.filtfilt(b, a, x)`.
/// Needs more than [`FILTFILT_PADLEN`] samples.
pub fn filtfilt(b: &[f64; 3], a: &[f64; 3], x: &[f64]) -> Result<Vec<f64>> {
    check_finite_scalars("filter input", x)?;
    let n = x.len();
    let pad = FILTFILT_PADLEN;
    if n <= pad {
        return Err(DmpError::TooShort {
            what: "filtfilt (odd padding)",
            len: n,
            needed: pad,
        });
    }
    if (a[0] - 1.0).abs() > 1e-12 {
        return Err(DmpError::InvalidParameter {
            name: "a[0]",
            value: a[0],
            reason: "filter coefficients must be normalised (a[0] = 1)",
        });
    }
    let mut ext = Vec::with_capacity(n + 2 * pad);
    for k in (1..=pad).rev() {
        ext.push(2.0 * x[0] - x[k]);
    }
    ext.extend_from_slice(x);
    for k in 1..=pad {
        ext.push(2.0 * x[n - 1] - x[n - 1 - k]);
    }
    let zi = lfilter_zi2(b, a)?;
    let y = lfilter2(b, a, &ext, [zi[0] * ext[0], zi[1] * ext[0]]);
    let mut rev: Vec<f64> = y.into_iter().rev().collect();
    let r0 = rev[0];
    rev = lfilter2(b, a, &rev, [zi[0] * r0, zi[1] * r0]);
    rev.reverse();
    Ok(rev[pad..pad + n].to_vec())
}

/// Zero-phase 2nd-order Butterworth low-pass of a uniformly sampled signal.
pub fn lowpass(x: &[f64], fs: f64, fc: f64) -> Result<Vec<f64>> {
    let (b, a) = butterworth2(fc, fs)?;
    filtfilt(&b, &a, x)
}

/// [`lowpass`] of each coordinate of uniformly sampled positions.
pub fn lowpass_positions(p: &[Vector3<f64>], fs: f64, fc: f64) -> Result<Vec<Vector3<f64>>> {
    check_finite_vectors("positions", p)?;
    let mut out = vec![Vector3::zeros(); p.len()];
    for d in 0..3 {
        let c: Vec<f64> = p.iter().map(|v| v[d]).collect();
        let f = lowpass(&c, fs, fc)?;
        for (o, v) in out.iter_mut().zip(f) {
            o[d] = v;
        }
    }
    Ok(out)
}

/// Low-pass of uniformly sampled orientations: signs made continuous (`q` vs `-q`), each
/// quaternion component filtered with [`lowpass`], then renormalised. Accurate for the
/// small rotations between neighbouring samples of mocap data.
pub fn lowpass_orientations(
    q: &[UnitQuaternion<f64>],
    fs: f64,
    fc: f64,
) -> Result<Vec<UnitQuaternion<f64>>> {
    check_finite_quats("orientations", q)?;
    let mut c: Vec<nalgebra::Vector4<f64>> = Vec::with_capacity(q.len());
    for (k, qk) in q.iter().enumerate() {
        let mut v = qk.coords;
        if k > 0 && v.dot(&c[k - 1]) < 0.0 {
            v = -v;
        }
        c.push(v);
    }
    let mut comps = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for (d, comp) in comps.iter_mut().enumerate() {
        let s: Vec<f64> = c.iter().map(|v| v[d]).collect();
        *comp = lowpass(&s, fs, fc)?;
    }
    (0..q.len())
        .map(|k| {
            let v = nalgebra::Vector4::new(comps[0][k], comps[1][k], comps[2][k], comps[3][k]);
            let n = v.norm();
            if n < 1e-9 || !n.is_finite() {
                return Err(DmpError::Numerical(format!(
                    "filtered quaternion {k} has norm {n}"
                )));
            }
            Ok(UnitQuaternion::new_unchecked(Quaternion::from(v / n)))
        })
        .collect()
}

/// Parameters of [`find_transfer_segment`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentParams {
    /// Rest threshold as a fraction of the peak speed (default 0.05).
    pub rest_fraction: f64,
    /// Absolute rest threshold (m/s, default 0.02); the larger of the two is used.
    pub rest_speed: f64,
    /// Force magnitude (N) above which the receiver holds the object (default 2 N).
    pub force_threshold: f64,
    /// Optional search window `[from, to]` (s).
    pub window: Option<(f64, f64)>,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self {
            rest_fraction: 0.05,
            rest_speed: 0.02,
            force_threshold: 2.0,
            window: None,
        }
    }
}

/// Result of [`find_transfer_segment`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start time (s).
    pub start: f64,
    /// End time (s).
    pub end: f64,
    /// Time of the main speed peak (s).
    pub peak_time: f64,
    /// Peak speed (m/s).
    pub peak_speed: f64,
    /// Rest threshold used (m/s).
    pub threshold: f64,
    /// True when the end is the force rise, false when it is the speed criterion.
    pub end_by_force: bool,
}

/// Finds the "from rest to transfer" segment of a demonstration (see the module docs).
/// `force` is `(times, magnitudes)`.
pub fn find_transfer_segment(
    t: &[f64],
    speed: &[f64],
    force: Option<(&[f64], &[f64])>,
    params: &SegmentParams,
) -> Result<Segment> {
    check_times(t)?;
    check_len("speed vs times", t.len(), speed.len())?;
    check_finite_scalars("speed", speed)?;
    for (name, v) in [
        ("rest_fraction", params.rest_fraction),
        ("rest_speed", params.rest_speed),
        ("force_threshold", params.force_threshold),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(DmpError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite and >= 0",
            });
        }
    }
    let (w0, w1) = params.window.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    if w0.is_nan() || w1.is_nan() || w0 >= w1 {
        return Err(DmpError::InvalidParameter {
            name: "window start",
            value: w0,
            reason: "window needs start < end",
        });
    }
    let idx: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= w0 && t[k] <= w1).collect();
    if idx.len() < 2 {
        return Err(DmpError::SegmentNotFound(
            "fewer than two samples in the search window".into(),
        ));
    }
    let (first, last) = (idx[0], idx[idx.len() - 1]);

    // force rise
    let t_force = match force {
        None => None,
        Some((tf, f)) => {
            check_len("force vs force times", tf.len(), f.len())?;
            check_finite_scalars("force times", tf)?;
            check_finite_scalars("force", f)?;
            (1..tf.len()).find_map(|k| {
                let inside = tf[k] >= w0 && tf[k] <= w1;
                (inside && f[k] >= params.force_threshold && f[k - 1] < params.force_threshold)
                    .then_some(tf[k])
            })
        }
    };

    let peak_of = |hi: usize| -> usize {
        (first..=hi).fold(first, |b, k| if speed[k] > speed[b] { k } else { b })
    };
    let mut peak = peak_of(last);
    if let Some(tf) = t_force {
        if let Some(hi) = (first..=last).rev().find(|&k| t[k] <= tf) {
            peak = peak_of(hi);
        }
    }
    let v_peak = speed[peak];
    let thr = (params.rest_fraction * v_peak).max(params.rest_speed);
    if v_peak <= thr {
        return Err(DmpError::SegmentNotFound(format!(
            "peak speed {v_peak:.4} m/s does not exceed the rest threshold {thr:.4} m/s"
        )));
    }
    let start_k = (first..peak)
        .rev()
        .find(|&k| speed[k] < thr)
        .unwrap_or(first);
    let speed_end = (peak + 1..=last).find(|&k| speed[k] < thr).unwrap_or(last);
    let (end, end_by_force) = match t_force {
        Some(tf) if tf > t[peak] => (tf, true),
        _ => (t[speed_end], false),
    };
    Ok(Segment {
        start: t[start_k],
        end,
        peak_time: t[peak],
        peak_speed: v_peak,
        threshold: thr,
        end_by_force,
    })
}

/// Options of [`prepare_demonstration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreprocessOptions {
    /// Segment `[start, end]` (s, in the input's time base) to keep; `None` = everything.
    pub segment: Option<(f64, f64)>,
    /// Resampling period (s), default 0.01.
    pub period: f64,
    /// Low-pass cut-off (Hz), default `Some(6.0)`; `None` = no filtering.
    pub cutoff_hz: Option<f64>,
    /// Shift times so the demonstration starts at 0 (default true).
    pub rebase_time: bool,
}

impl Default for PreprocessOptions {
    fn default() -> Self {
        Self {
            segment: None,
            period: 0.01,
            cutoff_hz: Some(6.0),
            rebase_time: true,
        }
    }
}

/// The whole pipeline: remove duplicates, resample, zero-phase low-pass, select the
/// segment, estimate derivatives. `q` may be empty.
pub fn prepare_demonstration(
    t: &[f64],
    p: &[Vector3<f64>],
    q: &[UnitQuaternion<f64>],
    opts: &PreprocessOptions,
) -> Result<Demonstration> {
    let (clean, _) = remove_duplicates(t, p, q)?;
    let mut s = resample(&clean.t, &clean.p, &clean.q, opts.period)?;
    if let Some(fc) = opts.cutoff_hz {
        let fs = 1.0 / opts.period;
        s.p = lowpass_positions(&s.p, fs, fc)?;
        if !s.q.is_empty() {
            s.q = lowpass_orientations(&s.q, fs, fc)?;
        }
    }
    if let Some((a, b)) = opts.segment {
        s = select_segment(&s.t, &s.p, &s.q, a, b)?;
    }
    if opts.rebase_time {
        let t0 = s.t[0];
        s.t.iter_mut().for_each(|v| *v -= t0);
    }
    let (vel, acc) = central_differences(&s.t, &s.p)?;
    let (ang_vel, ang_acc) = if s.q.is_empty() {
        (None, None)
    } else {
        let (w, a) = angular_differences(&s.t, &s.q)?;
        (Some(w), Some(a))
    };
    Ok(Demonstration {
        t: s.t,
        pos: s.p,
        vel: Some(vel),
        acc: Some(acc),
        rot: if s.q.is_empty() { None } else { Some(s.q) },
        ang_vel,
        ang_acc,
    })
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn butterworth_matches_scipy() {
        // the DC gain is 1 and the gain at fc is 1/sqrt(2)
        let (b, a) = butterworth2(6.0, 100.0).unwrap();
        let dc = (b[0] + b[1] + b[2]) / (a[0] + a[1] + a[2]);
        assert!((dc - 1.0).abs() < 1e-12);
        let w = 2.0 * PI * 6.0 / 100.0;
        let (c1, s1, c2, s2) = (w.cos(), -w.sin(), (2.0 * w).cos(), -(2.0 * w).sin());
        let num = nalgebra::Complex::new(b[0] + b[1] * c1 + b[2] * c2, b[1] * s1 + b[2] * s2);
        let den = nalgebra::Complex::new(a[0] + a[1] * c1 + a[2] * c2, a[1] * s1 + a[2] * s2);
        assert!(((num / den).norm() - 0.5f64.sqrt()).abs() < 1e-12);
        // reference values from scipy 1.17.1: butter(2, 5 / 50)
        let (b, a) = butterworth2(5.0, 100.0).unwrap();
        let (rb, ra) = (
            [0.02008337, 0.04016673, 0.02008337],
            [1.0, -1.56101808, 0.64135154],
        );
        for i in 0..3 {
            assert!((b[i] - rb[i]).abs() < 1e-8 && (a[i] - ra[i]).abs() < 1e-8);
        }
        assert!(butterworth2(60.0, 100.0).is_err());
        assert!(butterworth2(0.0, 100.0).is_err());
    }

    #[test]
    fn filtfilt_of_a_sine_has_zero_phase_lag() {
        let fs = 100.0;
        let n = 500;
        let f0 = 1.0;
        let x: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * f0 * k as f64 / fs).sin())
            .collect();
        let y = lowpass(&x, fs, 5.0).unwrap();
        // least-squares fit y ~ a sin + b cos on the interior: phase = atan2(b, a)
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 50..n - 50 {
            let th = 2.0 * PI * f0 * k as f64 / fs;
            let (s, c) = th.sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += y[k] * s;
            yc += y[k] * c;
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        let phase = b.atan2(a);
        assert!(phase.abs() < 1e-3, "phase {phase} rad");
        // gain = |H|^2 of the 2nd-order Butterworth at 1 Hz with fc = 5 Hz
        let gain = (a * a + b * b).sqrt();
        assert!(
            (gain - 1.0 / (1.0 + (0.2f64).powi(4))).abs() < 2e-3,
            "gain {gain}"
        );
        // a single forward pass lags
        let (bb, aa) = butterworth2(5.0, fs).unwrap();
        let fwd = lfilter2(&bb, &aa, &x, [0.0, 0.0]);
        let lag_err: f64 = (50..n - 50)
            .map(|k| (fwd[k] - x[k]).abs())
            .fold(0.0, f64::max);
        let zero_err: f64 = (50..n - 50)
            .map(|k| (y[k] - x[k]).abs())
            .fold(0.0, f64::max);
        assert!(zero_err < 0.01 && lag_err > 0.1, "{zero_err} {lag_err}");
        // a constant passes unchanged (steady-state initial conditions), a ramp nearly so
        // (odd padding continues it through the ends)
        let c = vec![0.7; 50];
        for v in lowpass(&c, fs, 5.0).unwrap() {
            assert!((v - 0.7).abs() < 1e-12);
        }
        let lin: Vec<f64> = (0..50).map(|k| 0.3 + 0.01 * k as f64).collect();
        let fl = lowpass(&lin, fs, 5.0).unwrap();
        let ramp_err = lin
            .iter()
            .zip(&fl)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // scipy.signal.filtfilt gives the same end transient: 0.0030745601519598
        assert!(
            (ramp_err - 0.0030745601519598).abs() < 1e-12,
            "ramp error {ramp_err}"
        );
        // a non-trivial signal against scipy 1.17.1's filtfilt(b, a, x)
        let x2: Vec<f64> = (0..40)
            .map(|k| (2.0 * PI * 1.3 * k as f64 / 100.0).sin() + 0.1 * (k as f64).powf(1.5) / 40.0)
            .collect();
        let y2 = lowpass(&x2, fs, 5.0).unwrap();
        let reference = [
            (0, -0.011812069778),
            (1, 0.076326177756),
            (5, 0.423123433164),
            (20, 1.217484957736),
            (38, 0.611739181535),
            (39, 0.555972214968),
        ];
        for (k, v) in reference {
            assert!((y2[k] - v).abs() < 1e-11, "y[{k}] = {} vs scipy {v}", y2[k]);
        }
        assert!(matches!(
            lowpass(&lin[..9], fs, 5.0),
            Err(DmpError::TooShort { .. })
        ));
    }

    #[test]
    fn duplicates_and_non_monotonic_samples_are_removed() {
        let t = vec![0.0, 0.01, 0.02, 0.02, 0.015, 0.03, 0.04, 0.05];
        let p: Vec<Vector3<f64>> = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.2, 0.0, 0.0),
            Vector3::new(0.25, 0.0, 0.0), // same time as previous
            Vector3::new(0.15, 0.0, 0.0), // time goes back
            Vector3::new(0.2, 0.0, 0.0),  // duplicate frame of the last kept sample
            Vector3::new(0.4, 0.0, 0.0),
            Vector3::new(0.5, 0.0, 0.0),
        ];
        let (s, removed) = remove_duplicates(&t, &p, &[]).unwrap();
        assert_eq!(removed, 3);
        assert_eq!(s.t, vec![0.0, 0.01, 0.02, 0.04, 0.05]);
        assert_eq!(s.p[3], Vector3::new(0.4, 0.0, 0.0));
        assert!(s.q.is_empty());
        assert!(check_times(&s.t).is_ok());
        // with orientations, a repeated position with a new orientation is kept
        let q: Vec<UnitQuaternion<f64>> = (0..8)
            .map(|k| UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1 * k as f64))
            .collect();
        let (s2, removed2) = remove_duplicates(&t, &p, &q).unwrap();
        assert_eq!(removed2, 2);
        assert_eq!(s2.q.len(), s2.t.len());
        assert!(matches!(
            remove_duplicates(&t, &p[..3], &[]),
            Err(DmpError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn resample_and_segment() {
        let t = vec![0.0, 0.013, 0.021, 0.04, 0.052];
        let p: Vec<Vector3<f64>> = t.iter().map(|&x| Vector3::new(2.0 * x, -x, 1.0)).collect();
        let q: Vec<UnitQuaternion<f64>> = t
            .iter()
            .map(|&x| UnitQuaternion::from_euler_angles(0.0, 0.0, 10.0 * x))
            .collect();
        let s = resample(&t, &p, &q, 0.01).unwrap();
        assert_eq!(s.t.len(), 6);
        for k in 0..6 {
            assert!((s.t[k] - 0.01 * k as f64).abs() < 1e-12);
            assert!((s.p[k] - Vector3::new(2.0 * s.t[k], -s.t[k], 1.0)).norm() < 1e-12);
            let e = UnitQuaternion::from_euler_angles(0.0, 0.0, 10.0 * s.t[k]);
            assert!(s.q[k].angle_to(&e) < 1e-9);
        }
        let seg = select_segment(&s.t, &s.p, &s.q, 0.015, 0.045).unwrap();
        assert_eq!(seg.t.len(), 3);
        assert!(matches!(
            select_segment(&s.t, &s.p, &s.q, 0.015, 0.025),
            Err(DmpError::SingleSample)
        ));
        assert!(matches!(
            resample(&[0.0, 0.0], &p[..2], &[], 0.01),
            Err(DmpError::NonMonotonicTime { .. })
        ));
        assert!(matches!(
            resample(&t, &p, &q, 0.0),
            Err(DmpError::NonPositiveDt(_))
        ));
    }

    #[test]
    fn finite_differences_are_exact_for_quadratics() {
        let t = vec![0.0, 0.01, 0.025, 0.03, 0.05, 0.07];
        let p: Vec<Vector3<f64>> = t
            .iter()
            .map(|&x| Vector3::new(3.0 * x * x + x, -x * x, 0.5))
            .collect();
        let (v, a) = central_differences(&t, &p).unwrap();
        for k in 0..t.len() {
            assert!((v[k] - Vector3::new(6.0 * t[k] + 1.0, -2.0 * t[k], 0.0)).norm() < 1e-10);
            assert!((a[k] - Vector3::new(6.0, -2.0, 0.0)).norm() < 1e-8);
        }
        // constant angular velocity about a fixed axis
        let w = Vector3::new(0.3, -0.5, 1.0);
        let q: Vec<UnitQuaternion<f64>> = t
            .iter()
            .map(|&x| {
                UnitQuaternion::from_scaled_axis(w * x)
                    * UnitQuaternion::from_euler_angles(0.2, 0.1, 0.0)
            })
            .collect();
        let (om, al) = angular_differences(&t, &q).unwrap();
        for k in 0..t.len() {
            assert!((om[k] - w).norm() < 1e-9, "{}", om[k]);
            assert!(al[k].norm() < 1e-6);
        }
    }

    #[test]
    fn transfer_segment_from_speed_and_force() {
        // rest until 1.0 s, bell-shaped motion 1.0..2.0 s, rest; a second, faster motion later
        let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let bell = |x: f64, a: f64, b: f64, peak: f64| {
            if x <= a || x >= b {
                0.0
            } else {
                let s = (x - a) / (b - a);
                peak * 16.0 * s * s * (1.0 - s) * (1.0 - s)
            }
        };
        let speed: Vec<f64> = t
            .iter()
            .map(|&x| 0.005 + bell(x, 1.0, 2.0, 0.5) + bell(x, 3.5, 4.0, 0.8))
            .collect();
        // speed only, window on the first motion
        let p = SegmentParams {
            window: Some((0.0, 3.0)),
            ..Default::default()
        };
        let s = find_transfer_segment(&t, &speed, None, &p).unwrap();
        assert!((s.peak_time - 1.5).abs() < 0.011);
        assert!((s.threshold - 0.05 * 0.505).abs() < 1e-9, "{s:?}");
        assert!(s.start > 1.0 && s.start < 1.15, "{s:?}");
        assert!(s.end > 1.85 && s.end < 2.0, "{s:?}");
        assert!(!s.end_by_force);
        // without window the global maximum (second motion) is taken
        let g = find_transfer_segment(&t, &speed, None, &SegmentParams::default()).unwrap();
        assert!((g.peak_time - 3.75).abs() < 0.011);
        // with a grip force rising at 1.8 s: the first motion, cut at the grip
        let tf: Vec<f64> = (0..1000).map(|k| k as f64 * 0.005).collect();
        let f: Vec<f64> = tf
            .iter()
            .map(|&x| if x >= 1.8 { 10.0 } else { 0.3 })
            .collect();
        let h =
            find_transfer_segment(&t, &speed, Some((&tf, &f)), &SegmentParams::default()).unwrap();
        assert!((h.peak_time - 1.5).abs() < 0.011, "{h:?}");
        assert!((h.end - 1.8).abs() < 1e-9 && h.end_by_force);
        assert!(h.start > 1.0 && h.start < 1.15);
        // no motion
        let flat = vec![0.001; 500];
        assert!(matches!(
            find_transfer_segment(&t, &flat, None, &SegmentParams::default()),
            Err(DmpError::SegmentNotFound(_))
        ));
    }
}
