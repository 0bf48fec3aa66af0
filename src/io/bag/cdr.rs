//! CDR payloads: the 4-byte encapsulation header and the XCDR1 body.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Encapsulation header of a little-endian CDR payload (what ROS 2 writes).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Errors of CDR encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Fewer than 4 bytes: not even the encapsulation header.
    #[error("CDR payload of {len} bytes is shorter than the 4-byte encapsulation header")]
    TooShort {
        /// Length of the payload.
        len: usize,
    },
    /// An encapsulation other than plain CDR.
    #[error(
        "unsupported CDR encapsulation header {:02x} {:02x} {:02x} {:02x}: only plain CDR \
         (00 00 = big endian, 00 01 = little endian) is supported, not XCDR2 or parameter lists",
        header[0], header[1], header[2], header[3]
    )]
    BadHeader {
        /// The four header bytes.
        header: [u8; 4],
    },
    /// The body does not decode as the requested type.
    #[error("malformed CDR body: {0}")]
    Malformed(#[source] cdr_encoding::Error),
    /// The body decoded but more than padding is left: probably the wrong type.
    #[error("{extra} bytes left over after the message (at most 3 zero padding bytes are allowed): is it the right message type?")]
    TrailingBytes {
        /// Unread bytes after the message.
        extra: usize,
    },
    /// Serialization failed (only custom `Serialize` impls can do that).
    #[error("CDR encoding failed: {0}")]
    Encode(#[source] cdr_encoding::Error),
}

/// Decodes a CDR payload (4-byte encapsulation header + body) as `T`.
///
/// Accepts plain CDR in either byte order (`00 00`, `00 01`); anything else (XCDR2, parameter
/// lists) is a [`CdrError::BadHeader`]. At most 3 zero padding bytes may follow the message.
pub fn cdr_decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let Some((header, body)) = payload.split_first_chunk::<4>() else {
        return Err(CdrError::TooShort { len: payload.len() });
    };
    let result = match (header[0], header[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body),
        _ => return Err(CdrError::BadHeader { header: *header }),
    };
    let (value, consumed) = result.map_err(CdrError::Malformed)?;
    let rest = body.get(consumed..).unwrap_or_default();
    if rest.len() > 3 || rest.iter().any(|&b| b != 0) {
        return Err(CdrError::TrailingBytes { extra: rest.len() });
    }
    Ok(value)
}

/// Encodes `value` as a little-endian CDR payload with the `00 01 00 00` header.
pub fn cdr_encode<T: Serialize>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut out, value)
        .map_err(CdrError::Encode)?;
    Ok(out)
}

pub(super) fn check_cdr_header(payload: &[u8]) -> Result<(), CdrError> {
    match payload.first_chunk::<4>() {
        None => Err(CdrError::TooShort { len: payload.len() }),
        Some(h) if h[0] == 0 && h[1] <= 1 => Ok(()),
        Some(h) => Err(CdrError::BadHeader { header: *h }),
    }
}
