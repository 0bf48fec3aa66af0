//! Reproduction and smoothness metrics.
//!
//! * [`rmse`], [`max_error`] — between two trajectories with the same sampling.
//! * [`pwtd`] — point-wise trajectory difference: both trajectories are re-sampled
//!   (linear interpolation over normalised time `s = k / (n - 1)`) to the same number of
//!   samples `n = max(len_a, len_b)`, then the mean Euclidean distance is taken. It
//!   compares paths independent of their duration.
//! * [`dlj`] — dimensionless log jerk (Hogan & Sternad 2009, "Sensitivity of smoothness
//!   measures to movement duration, amplitude, and arrests", J. Motor Behavior 41(6);
//!   Balasubramanian, Melendez-Calderon, Roby-Brami, Burdet 2015, "On the analysis of
//!   movement smoothness", J. NeuroEng. Rehab. 12:112, eq. LDLJ-V):
//!   `DLJ = -ln( (T³ / v_peak²) ∫ |d²v/dt²|² dt )` with `T = t_end - t_0`,
//!   `v_peak = max |v|`, the jerk from 3-point second differences of the velocity and the
//!   integral by the trapezoidal rule. Larger (less negative) is smoother; a
//!   minimum-jerk point-to-point motion gives `-ln(720 / 1.875²) = -5.32`.
//! * [`sal`] — spectral arc length of the speed profile (Balasubramanian, Melendez-Calderon,
//!   Burdet 2012, IEEE TBME 59(8); with the adaptive cut-off of the 2015 "SPARC" paper):
//!   the magnitude spectrum of the speed, zero-padded to
//!   `2^(ceil(log2 N) + pad_level)` points (`pad_level = 4`), normalised to its DC value,
//!   restricted to `f <= fc` (10 Hz) and then to the band between the first and last bins
//!   whose magnitude is `>= amp_th` (0.05);
//!   `SAL = -Σ sqrt( (Δf / (f_last - f_first))² + (ΔM)² )`. Larger (closer to 0) is
//!   smoother; a minimum-jerk profile gives about −1.4.

use nalgebra::Vector3;

use super::error::{
    check_finite_scalars, check_finite_vectors, check_len, check_times, DmpError, Result,
};

fn check_pair(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Result<()> {
    if a.is_empty() || b.is_empty() {
        return Err(DmpError::EmptyDemonstration);
    }
    check_finite_vectors("trajectory a", a)?;
    check_finite_vectors("trajectory b", b)?;
    Ok(())
}

/// Root-mean-square Euclidean error between two equally sampled trajectories.
pub fn rmse(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Result<f64> {
    check_pair(a, b)?;
    check_len("trajectory lengths", a.len(), b.len())?;
    let s: f64 = a.iter().zip(b).map(|(p, q)| (p - q).norm_squared()).sum();
    Ok((s / a.len() as f64).sqrt())
}

/// Maximum Euclidean error between two equally sampled trajectories.
pub fn max_error(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Result<f64> {
    check_pair(a, b)?;
    check_len("trajectory lengths", a.len(), b.len())?;
    Ok(a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max))
}

/// Linear re-sampling of a sequence to `n` samples over normalised time.
pub fn resample_normalised(a: &[Vector3<f64>], n: usize) -> Result<Vec<Vector3<f64>>> {
    if a.is_empty() {
        return Err(DmpError::EmptyDemonstration);
    }
    if n == 0 {
        return Err(DmpError::InvalidParameter {
            name: "number of samples",
            value: 0.0,
            reason: "must be >= 1",
        });
    }
    if a.len() == 1 || n == 1 {
        return Ok(vec![a[0]; n]);
    }
    let m = a.len() - 1;
    Ok((0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64 * m as f64;
            let i = (s.floor() as usize).min(m - 1);
            let u = s - i as f64;
            a[i] + (a[i + 1] - a[i]) * u
        })
        .collect())
}

/// Point-wise trajectory difference: mean Euclidean distance after re-sampling both to
/// `max(len_a, len_b)` samples over normalised time.
pub fn pwtd(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Result<f64> {
    pwtd_n(a, b, a.len().max(b.len()))
}

/// [`pwtd`] with an explicit number of samples `n`.
pub fn pwtd_n(a: &[Vector3<f64>], b: &[Vector3<f64>], n: usize) -> Result<f64> {
    check_pair(a, b)?;
    let ra = resample_normalised(a, n)?;
    let rb = resample_normalised(b, n)?;
    Ok(ra.iter().zip(&rb).map(|(p, q)| (p - q).norm()).sum::<f64>() / n as f64)
}

/// Dimensionless log jerk of a velocity profile `vel` sampled at times `t` (see the module
/// docs). Needs at least 3 samples and a non-zero peak speed.
pub fn dlj(t: &[f64], vel: &[Vector3<f64>]) -> Result<f64> {
    check_times(t)?;
    check_len("velocities vs times", t.len(), vel.len())?;
    check_finite_vectors("velocities", vel)?;
    let n = t.len();
    if n < 3 {
        return Err(DmpError::TooShort {
            what: "dimensionless jerk",
            len: n,
            needed: 2,
        });
    }
    let v_peak = vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    if v_peak <= 0.0 {
        return Err(DmpError::InvalidParameter {
            name: "peak speed",
            value: v_peak,
            reason: "the dimensionless jerk needs a moving trajectory",
        });
    }
    // jerk = second derivative of velocity
    let (_, jerk) = super::derivatives::central_differences(t, vel)?;
    let mut integral = 0.0;
    for k in 1..n {
        integral += 0.5 * (jerk[k].norm_squared() + jerk[k - 1].norm_squared()) * (t[k] - t[k - 1]);
    }
    let dur = t[n - 1] - t[0];
    let dj = dur.powi(3) / (v_peak * v_peak) * integral;
    if dj <= 0.0 {
        return Err(DmpError::Numerical("zero jerk: DLJ is +infinity".into()));
    }
    Ok(-dj.ln())
}

/// Parameters of [`sal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SalParams {
    /// Zero-padding level: FFT length `2^(ceil(log2 N) + pad_level)` (default 4).
    pub pad_level: u32,
    /// Maximum frequency considered (Hz, default 10).
    pub fc: f64,
    /// Amplitude threshold for the adaptive cut-off (default 0.05).
    pub amp_th: f64,
}

impl Default for SalParams {
    fn default() -> Self {
        Self {
            pad_level: 4,
            fc: 10.0,
            amp_th: 0.05,
        }
    }
}

/// Spectral arc length of a (non-negative) speed profile sampled uniformly at `fs` Hz.
pub fn sal(speed: &[f64], fs: f64, params: &SalParams) -> Result<f64> {
    if speed.is_empty() {
        return Err(DmpError::EmptyDemonstration);
    }
    check_finite_scalars("speed", speed)?;
    if let Some(i) = speed.iter().position(|v| *v < 0.0) {
        return Err(DmpError::InvalidParameter {
            name: "speed",
            value: speed[i],
            reason: "a speed profile is non-negative",
        });
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(DmpError::InvalidParameter {
            name: "sample rate fs",
            value: fs,
            reason: "must be finite and > 0",
        });
    }
    if !(params.fc.is_finite() && params.fc > 0.0) {
        return Err(DmpError::InvalidParameter {
            name: "SAL cut-off fc",
            value: params.fc,
            reason: "must be finite and > 0",
        });
    }
    if !(params.amp_th.is_finite() && params.amp_th > 0.0 && params.amp_th < 1.0) {
        return Err(DmpError::InvalidParameter {
            name: "SAL amplitude threshold",
            value: params.amp_th,
            reason: "must be in (0, 1)",
        });
    }
    let n = speed.len();
    let exp2 = (n as f64).log2().ceil() as u32 + params.pad_level;
    if exp2 > 30 {
        return Err(DmpError::InvalidParameter {
            name: "SAL FFT length exponent",
            value: exp2 as f64,
            reason: "signal too long for the requested padding",
        });
    }
    let nfft = 1usize << exp2;
    let df = fs / nfft as f64;
    let kmax = ((params.fc / df).floor() as usize).min(nfft - 1);
    let dc: f64 = speed.iter().sum();
    if dc <= 0.0 {
        return Err(DmpError::InvalidParameter {
            name: "speed sum",
            value: dc,
            reason: "SAL needs a moving trajectory",
        });
    }
    // For a non-negative signal the DC bin is the spectrum's maximum.
    let mag: Vec<f64> = (0..=kmax)
        .map(|k| {
            let w = -2.0 * std::f64::consts::PI * k as f64 / nfft as f64;
            let (sw, cw) = w.sin_cos();
            let (mut pr, mut pi) = (1.0f64, 0.0f64);
            let (mut re, mut im) = (0.0, 0.0);
            for &v in speed {
                re += v * pr;
                im += v * pi;
                let npr = pr * cw - pi * sw;
                pi = pr * sw + pi * cw;
                pr = npr;
            }
            (re * re + im * im).sqrt() / dc
        })
        .collect();
    let first = mag.iter().position(|m| *m >= params.amp_th).unwrap_or(0);
    let last = mag.iter().rposition(|m| *m >= params.amp_th).unwrap_or(0);
    if last <= first {
        return Ok(0.0);
    }
    let span = (last - first) as f64 * df;
    let mut arc = 0.0;
    for k in first + 1..=last {
        let dm = mag[k] - mag[k - 1];
        arc += ((df / span).powi(2) + dm * dm).sqrt();
    }
    Ok(-arc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_jerk(
        n: usize,
        dur: f64,
        amp: Vector3<f64>,
    ) -> (Vec<f64>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let t: Vec<f64> = (0..n).map(|k| dur * k as f64 / (n - 1) as f64).collect();
        let p = t
            .iter()
            .map(|&tk| {
                let s = tk / dur;
                amp * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5))
            })
            .collect();
        let v = t
            .iter()
            .map(|&tk| {
                let s = tk / dur;
                amp * (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / dur
            })
            .collect();
        (t, p, v)
    }

    #[test]
    fn errors_and_pwtd() {
        let a = vec![Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let b = vec![Vector3::new(0.0, 0.1, 0.0), Vector3::new(1.0, 0.1, 0.0)];
        assert!((rmse(&a, &b).unwrap() - 0.1).abs() < 1e-12);
        assert!((max_error(&a, &b).unwrap() - 0.1).abs() < 1e-12);
        // same path, different sampling
        let c: Vec<Vector3<f64>> = (0..11)
            .map(|k| Vector3::new(k as f64 / 10.0, 0.0, 0.0))
            .collect();
        assert!(pwtd(&a, &c).unwrap() < 1e-12);
        assert!((pwtd(&b, &c).unwrap() - 0.1).abs() < 1e-12);
        assert!(matches!(
            rmse(&a, &c),
            Err(DmpError::DimensionMismatch { .. })
        ));
        assert!(matches!(rmse(&[], &[]), Err(DmpError::EmptyDemonstration)));
        let nan = vec![Vector3::new(f64::NAN, 0.0, 0.0); 2];
        assert!(matches!(pwtd(&a, &nan), Err(DmpError::NonFinite { .. })));
    }

    #[test]
    fn dlj_of_minimum_jerk_is_analytic() {
        let (t, _, v) = min_jerk(1501, 1.5, Vector3::new(0.3, 0.2, -0.1));
        let d = dlj(&t, &v).unwrap();
        let expected = -(720.0f64 / (1.875 * 1.875)).ln();
        assert!((d - expected).abs() < 0.01, "DLJ {d} vs {expected}");
        // duration- and amplitude-invariant
        let (t2, _, v2) = min_jerk(3001, 3.0, Vector3::new(0.03, 0.0, 0.0));
        assert!((dlj(&t2, &v2).unwrap() - expected).abs() < 0.01);
        // a tremor makes it less smooth
        let vn: Vec<Vector3<f64>> = t
            .iter()
            .zip(&v)
            .map(|(tk, vk)| {
                vk + Vector3::new(
                    0.02 * (2.0 * std::f64::consts::PI * 8.0 * tk).sin(),
                    0.0,
                    0.0,
                )
            })
            .collect();
        assert!(dlj(&t, &vn).unwrap() < d - 1.0);
        assert!(dlj(&t[..2], &v[..2]).is_err());
    }

    #[test]
    fn sal_orders_smoothness() {
        let (t, _, v) = min_jerk(151, 1.5, Vector3::new(0.3, 0.2, -0.1));
        let s: Vec<f64> = v.iter().map(|x| x.norm()).collect();
        let smooth = sal(&s, 100.0, &SalParams::default()).unwrap();
        assert!(smooth < -1.2 && smooth > -1.8, "SAL {smooth}");
        // same value for another duration and amplitude (dimensionless)
        let (_, _, v2) = min_jerk(301, 3.0, Vector3::new(0.03, 0.0, 0.0));
        let s2: Vec<f64> = v2.iter().map(|x| x.norm()).collect();
        let smooth2 = sal(&s2, 100.0, &SalParams::default()).unwrap();
        assert!((smooth - smooth2).abs() < 0.05, "{smooth} vs {smooth2}");
        // two sub-movements are less smooth
        let bumpy: Vec<f64> = t
            .iter()
            .map(|&tk| {
                let a = (-(tk - 0.4f64).powi(2) / 0.01).exp();
                let b = (-(tk - 1.1f64).powi(2) / 0.01).exp();
                a + b
            })
            .collect();
        let rough = sal(&bumpy, 100.0, &SalParams::default()).unwrap();
        assert!(rough < smooth - 0.3, "{rough} vs {smooth}");
        assert!(sal(&[-1.0, 1.0], 100.0, &SalParams::default()).is_err());
        assert!(sal(&[0.0, 0.0], 100.0, &SalParams::default()).is_err());
    }
}
