//! Every type survives a CDR round trip (sample values with every sequence filled, and the
//! default), and the bytes follow the XCDR1 rules (alignment relative to the payload start).

use crate::common::{decode, encode, Sample};
use hsr_handover_msgs::builtin_interfaces::Time;
use hsr_handover_msgs::geometry_msgs::{PoseWithCovariance, Quaternion};
use hsr_handover_msgs::std_msgs::Header;
use hsr_handover_msgs::visualization_msgs::Marker;
use hsr_handover_msgs::RosMessage;

fn round_trip<T: RosMessage + Sample + Default + PartialEq + std::fmt::Debug>() {
    for value in [T::sample(), T::default()] {
        let bytes = encode(&value);
        let (back, rest): (T, usize) = decode(&bytes);
        assert_eq!(back, value, "{}", T::TYPE_NAME);
        assert_eq!(rest, 0, "{}: unread bytes", T::TYPE_NAME);
        // Every truncation fails cleanly (no panic, no bogus success).
        for cut in 4..bytes.len() {
            let r = cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&bytes[4..cut]);
            assert!(
                r.is_err(),
                "{}: decoded from {cut} of {} bytes",
                T::TYPE_NAME,
                bytes.len()
            );
        }
    }
}

#[test]
fn every_type_round_trips() {
    macro_rules! rt {
        ($t:ty) => {
            round_trip::<$t>()
        };
    }
    for_all_types!(rt);
}

#[test]
fn header_bytes() {
    let h = Header::new("ab", Time::new(1, 2));
    assert_eq!(
        encode(&h),
        [0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, b'a', b'b', 0]
    );
}

#[test]
fn float64_after_string_is_aligned_to_8() {
    // Header with a 1-char frame: 4+4+4+2 = 14 bytes, then the pose's f64 starts at 16.
    let p = PoseWithCovariance::default();
    let bytes = encode(&hsr_handover_msgs::geometry_msgs::PoseStamped {
        header: Header::new("m", Time::new(0, 0)),
        pose: p.pose,
    });
    assert_eq!(bytes.len(), 4 + 16 + 7 * 8);
    assert_eq!(&bytes[4 + 14..4 + 16], &[0, 0], "padding");
    // Quaternion default is the identity (w = 1), as in ROS 2.
    assert_eq!(Quaternion::default().w, 1.0);
    let w = f64::from_le_bytes(bytes[bytes.len() - 8..].try_into().expect("8 bytes"));
    assert_eq!(w, 1.0);
}

#[test]
fn covariance_is_a_fixed_array_without_length() {
    let bytes = encode(&PoseWithCovariance::default());
    assert_eq!(bytes.len(), 4 + 7 * 8 + 36 * 8);
}

#[test]
fn marker_type_field_and_bools() {
    let m = Marker {
        r#type: Marker::LINE_STRIP,
        frame_locked: true,
        ..Default::default()
    };
    let bytes = encode(&m);
    // header (4+4+4+1 = 13, pad to 16) + ns (4+1 = 21, pad 24) + id + type
    let ty = i32::from_le_bytes(bytes[4 + 28..4 + 32].try_into().expect("4 bytes"));
    assert_eq!(ty, 4);
    let (back, rest): (Marker, usize) = decode(&bytes);
    assert_eq!(rest, 0);
    assert_eq!(back, m);
}

#[test]
fn big_endian_decodes_too() {
    let h = Header::new("xyz", Time::new(-5, 7));
    let body = cdr_encoding::to_vec::<_, byteorder::BigEndian>(&h).expect("encode");
    let (back, n) =
        cdr_encoding::from_bytes::<Header, byteorder::BigEndian>(&body).expect("decode");
    assert_eq!(n, body.len());
    assert_eq!(back, h);
}
