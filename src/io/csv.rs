//! Fast fixed-precision number formatting for the CSV files the suite writes (DMP roll-outs:
//! millions of floats). `format!("{:.6}", x)` costs about 90 ns a number; [`push_fixed`]
//! writes the same text in a fraction of that by integer arithmetic.

/// Appends `x` with `decimals` digits after the point, exactly as `format!("{x:.decimals$}")`
/// writes it (sign of negative values kept, `NaN`, `inf`). `format!` rounds the exact binary
/// value; the integer path here agrees with it except within a rounding error of a half, and
/// those values (and scaled magnitudes above 1e8, NaN, infinities) go to `format!` itself.
pub fn push_fixed(out: &mut Vec<u8>, x: f64, decimals: usize) {
    const POW10: [f64; 10] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
    let raw = if decimals < POW10.len() {
        (x * POW10[decimals]).abs()
    } else {
        f64::INFINITY
    };
    // |raw - exact| <= 1e8 * 2^-53 ~ 1.1e-8, well inside the 1e-7 tie window
    let near_tie = (raw - raw.floor() - 0.5).abs() < 1e-7;
    let scaled = raw.round();
    if !raw.is_finite() || raw >= 1e8 || near_tie {
        use std::io::Write;
        let _ = write!(out, "{x:.decimals$}");
        return;
    }
    if x.is_sign_negative() && !x.is_nan() {
        out.push(b'-');
    }
    let n = scaled.abs() as u64;
    let div = POW10[decimals] as u64;
    push_u64(out, n / div);
    if decimals > 0 {
        out.push(b'.');
        // the fraction, zero-padded on the left to `decimals` digits
        let mut frac = n % div;
        let mut buf = [b'0'; 9];
        for d in buf[..decimals].iter_mut().rev() {
            *d = b'0' + (frac % 10) as u8;
            frac /= 10;
        }
        out.extend_from_slice(&buf[..decimals]);
    }
}

/// Appends the decimal digits of `n`.
pub fn push_u64(out: &mut Vec<u8>, mut n: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: usize) -> String {
        let mut v = Vec::new();
        push_fixed(&mut v, x, d);
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn writes_what_format_writes() {
        for (x, d) in [
            (0.0, 6),
            (-0.0, 6),
            (1.5, 4),
            (-0.000_000_4, 6),
            (123.456_789_1, 6),
            (0.000_054, 6),
            (-0.886_253, 6),
            (7.0, 0),
            (1e300, 6),
            (f64::NAN, 6),
            (f64::NEG_INFINITY, 6),
            (2.675, 2),
        ] {
            assert_eq!(fixed(x, d), format!("{x:.d$}"), "{x} with {d} decimals");
        }
    }

    #[test]
    fn agrees_with_format_on_random_values_and_exact_ties() {
        let mut rng = crate::rng::Rng::new(7);
        for _ in 0..200_000 {
            for (x, d) in [
                (rng.range(-10.0, 10.0), 6),
                (rng.range(-100.0, 100.0), 4),
                // halves of the last digit, where the binary value decides
                ((rng.range(-1e5, 1e5)).round() / 1e4 + 5e-5, 4),
            ] {
                assert_eq!(fixed(x, d), format!("{x:.d$}"), "{x:e} with {d} decimals");
            }
        }
    }
}
