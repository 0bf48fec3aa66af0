//! NumPy `.npy` files (format version 1.0) of a float64 matrix, for people who post-process
//! roll-outs in Python: `numpy.load("rollout.npy")` gives the array with no parsing, at the
//! speed of reading the file (the CSV of 2,000 roll-outs is 23 MB of text to parse).
//!
//! Layout: the magic `\x93NUMPY`, version 1.0, a little-endian `u16` header length, the
//! header (a Python dict literal: `descr` `<f8`, C order, the shape), padded with spaces
//! and ended by a newline so the data starts at a multiple of 64 bytes, then the values
//! row by row as little-endian `f64`.

use std::io::Write;

/// Data starts at a multiple of this (what NumPy itself writes).
const ALIGN: usize = 64;

/// The header of a `rows × cols` float64 array in C order.
pub fn header(rows: usize, cols: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // magic (6) + version (2) + header length (2) + dict + padding + '\n'
    let unpadded = 10 + dict.len() + 1;
    let padded = unpadded.div_ceil(ALIGN) * ALIGN;
    let header_len = padded - 10;
    let mut out = Vec::with_capacity(padded);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header_len as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.resize(padded - 1, b' ');
    out.push(b'\n');
    out
}

/// Writes `rows` rows of `cols` values each as an `.npy` array to `w`. `rows` must yield
/// exactly `n_rows` rows of `cols` values (the shape is in the header, before the data).
pub fn write_f64<W: Write>(
    w: &mut W,
    n_rows: usize,
    cols: usize,
    rows: impl Iterator<Item = impl AsRef<[f64]>>,
) -> std::io::Result<()> {
    let h = header(n_rows, cols);
    if h.len() - 10 > u16::MAX as usize {
        return Err(std::io::Error::other("npy header too long"));
    }
    w.write_all(&h)?;
    let mut written = 0;
    let mut buf = Vec::with_capacity(cols * 8);
    for row in rows {
        let row = row.as_ref();
        if row.len() != cols || written == n_rows {
            return Err(std::io::Error::other(format!(
                "npy row {written}: {} values for {cols} columns (of {n_rows} rows)",
                row.len()
            )));
        }
        buf.clear();
        for v in row {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&buf)?;
        written += 1;
    }
    if written != n_rows {
        return Err(std::io::Error::other(format!(
            "npy: {written} rows written for a header of {n_rows}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_what_numpy_writes() {
        let h = header(3, 9);
        assert_eq!(h.len() % ALIGN, 0);
        assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
        assert_eq!(u16::from_le_bytes([h[8], h[9]]) as usize, h.len() - 10);
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert!(text.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 9), }"));
        assert!(text.ends_with(" \n"));
    }

    #[test]
    fn a_wrong_row_count_or_width_is_an_error() {
        let mut out = Vec::new();
        assert!(write_f64(&mut out, 2, 2, [[1.0, 2.0]].iter()).is_err());
        let mut out = Vec::new();
        assert!(write_f64(&mut out, 1, 2, [vec![1.0]].iter()).is_err());
        let mut out = Vec::new();
        write_f64(&mut out, 1, 2, [[1.5, -2.0]].iter()).unwrap();
        let h = header(1, 2).len();
        assert_eq!(h, 128, "71 bytes of header padded to 2 x 64");
        assert_eq!(out.len(), h + 16);
        assert_eq!(&out[h..h + 8], &1.5f64.to_le_bytes());
    }

    /// NumPy itself reads what this writes (Python numpy comes with the test command's
    /// `rosbags`).
    #[test]
    fn numpy_loads_it() {
        let path = std::env::temp_dir().join(format!("hsr_npy_{}.npy", std::process::id()));
        let rows: Vec<[f64; 3]> = (0..5)
            .map(|i| [i as f64, 0.5 * i as f64, -1e-300])
            .collect();
        let mut f = std::fs::File::create(&path).unwrap();
        write_f64(&mut f, rows.len(), 3, rows.iter()).unwrap();
        drop(f);
        let out = std::process::Command::new("python3")
            .args([
                "-c",
                "import sys, numpy as np; a = np.load(sys.argv[1]); \
                 print(a.shape, a.dtype, a[4, 1], a[4, 2])",
            ])
            .arg(&path)
            .output()
            .expect("python3 runs (scripts/test.sh installs numpy with rosbags)");
        let _ = std::fs::remove_file(&path);
        assert!(
            out.status.success(),
            "numpy: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).trim(),
            "(5, 3) float64 2.0 -1e-300"
        );
    }
}
