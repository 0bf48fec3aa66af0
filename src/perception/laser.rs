//! The base laser's scans (`sensor_msgs/LaserScan`) read as REP 117 says, without DDS.
//!
//! Each beam is a return at a range, no return within `range_max` (`+inf`, or a value above
//! it), an object closer than `range_min` (`-inf`, or a value below it: too close to
//! measure, so *near*, never free space), or invalid (NaN: nothing known). A scan whose
//! geometry cannot be right is refused whole, with the reason: a non-finite or non-positive
//! increment, a beam count that does not match the angles (or the laser the robot has), no
//! beams, bad range limits, intensities of another length.

use hsr_handover_msgs::sensor_msgs::LaserScan;

/// Where the HSR-B's base laser sits in `base_link` (m): `base_range_sensor_link`'s fixed
/// joint in Toyota's URDF (hsrb_description), not turned against the base.
pub const HSR_LASER_MOUNT: [f64; 3] = [0.1675, 0.0, 0.1844];
/// The HSR-B's base laser's beam count (hsr_ros2_doc: ±2.1 rad at 0.005833 rad).
pub const HSR_LASER_BEAMS: usize = 721;

/// One beam's reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// Something at this range (m).
    Return(f64),
    /// Nothing within `range_max`.
    NoReturn,
    /// Something closer than `range_min`.
    TooClose,
    /// Not measured (NaN).
    Invalid,
}

/// A checked scan, in the laser's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    pub frame: String,
    pub range_min: f64,
    pub range_max: f64,
    /// `(angle, reading)` per beam.
    pub beams: Vec<(f64, Reading)>,
}

/// Why a scan was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScanError {
    #[error("angle_increment {0} is not a positive finite angle")]
    Increment(f64),
    #[error("angle_min {min} / angle_max {max} are not finite or not increasing")]
    Angles { min: f64, max: f64 },
    #[error("{got} beams, but angle_min..angle_max at angle_increment make {want}")]
    BeamCount { got: usize, want: usize },
    #[error("{got} beams, but this laser has {want}")]
    NotThisLaser { got: usize, want: usize },
    #[error("range_min {min} / range_max {max} are not finite, 0 <= min < max")]
    Limits { min: f64, max: f64 },
    #[error("{got} intensities for {beams} beams (must be none or one per beam)")]
    Intensities { got: usize, beams: usize },
    #[error("an empty scan")]
    Empty,
}

impl Scan {
    /// Reads a scan; `beams`: the count the robot's laser has (None = any).
    pub fn read(msg: &LaserScan, beams: Option<usize>) -> Result<Scan, ScanError> {
        let (min, max, inc) = (
            msg.angle_min as f64,
            msg.angle_max as f64,
            msg.angle_increment as f64,
        );
        let n = msg.ranges.len();
        if n == 0 {
            return Err(ScanError::Empty);
        }
        if !(inc.is_finite() && inc > 0.0) {
            return Err(ScanError::Increment(inc));
        }
        if !(min.is_finite() && max.is_finite() && max >= min) {
            return Err(ScanError::Angles { min, max });
        }
        // drivers round: one beam either way is the angles' float precision
        let want = ((max - min) / inc).round() as usize + 1;
        if n.abs_diff(want) > 1 {
            return Err(ScanError::BeamCount { got: n, want });
        }
        if let Some(want) = beams.filter(|w| *w != n) {
            return Err(ScanError::NotThisLaser { got: n, want });
        }
        let (rmin, rmax) = (msg.range_min as f64, msg.range_max as f64);
        if !(rmin.is_finite() && rmax.is_finite() && rmin >= 0.0 && rmax > rmin) {
            return Err(ScanError::Limits {
                min: rmin,
                max: rmax,
            });
        }
        if !msg.intensities.is_empty() && msg.intensities.len() != n {
            return Err(ScanError::Intensities {
                got: msg.intensities.len(),
                beams: n,
            });
        }
        let beams = msg
            .ranges
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let r = *r as f64;
                let reading = if r.is_nan() {
                    Reading::Invalid
                } else if r < rmin {
                    Reading::TooClose
                } else if r > rmax {
                    Reading::NoReturn
                } else {
                    Reading::Return(r)
                };
                (min + i as f64 * inc, reading)
            })
            .collect();
        Ok(Scan {
            frame: msg.header.frame_id.clone(),
            range_min: rmin,
            range_max: rmax,
            beams,
        })
    }

    /// The share of beams that measured something (a return, nothing within range, or
    /// something too close), not NaN.
    pub fn measured_share(&self) -> f64 {
        let n = self.beams.len().max(1) as f64;
        self.beams
            .iter()
            .filter(|(_, r)| *r != Reading::Invalid)
            .count() as f64
            / n
    }

    /// How far each beam saw free space (m): up to its return, `range_max` for no return,
    /// nothing for one too close or not measured.
    pub fn free_ranges(&self) -> Vec<f64> {
        self.beams
            .iter()
            .map(|(_, r)| match r {
                Reading::Return(d) => *d,
                Reading::NoReturn => self.range_max,
                Reading::TooClose | Reading::Invalid => 0.0,
            })
            .collect()
    }

    /// The returns as points `(x, y)` in the laser frame (m); a too-close beam counts as a
    /// point at `range_min` (something is there, nearer than that).
    pub fn points(&self) -> Vec<[f64; 2]> {
        self.beams
            .iter()
            .filter_map(|(a, r)| {
                let d = match r {
                    Reading::Return(d) => *d,
                    Reading::TooClose => self.range_min,
                    _ => return None,
                };
                Some([d * a.cos(), d * a.sin()])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The HSR's base laser (hsr_ros2_doc): ±2.1 rad, 721 beams, 0.05–60 m.
    fn hsr_scan(ranges: Vec<f32>) -> LaserScan {
        LaserScan {
            angle_min: -2.1,
            angle_max: 2.1,
            angle_increment: 4.2 / 720.0,
            range_min: 0.05,
            range_max: 60.0,
            ranges,
            ..Default::default()
        }
    }

    #[test]
    fn rep_117_readings_and_refusals_by_name() {
        let mut r = vec![f32::INFINITY; 721];
        r[360] = 1.5; // straight ahead
        r[0] = f32::NEG_INFINITY;
        r[1] = f32::NAN;
        r[2] = 0.01; // below range_min: too close
        r[3] = 70.0; // above range_max: no return
        let s = Scan::read(&hsr_scan(r.clone()), Some(721)).unwrap();
        assert_eq!(s.beams[360].1, Reading::Return(1.5));
        assert!(s.beams[360].0.abs() < 1e-6);
        assert_eq!(s.beams[0].1, Reading::TooClose);
        assert_eq!(s.beams[1].1, Reading::Invalid);
        assert_eq!(s.beams[2].1, Reading::TooClose);
        assert_eq!(s.beams[3].1, Reading::NoReturn);
        assert_eq!(s.beams[700].1, Reading::NoReturn);
        let pts = s.points();
        assert_eq!(pts.len(), 3);
        assert!(pts
            .iter()
            .any(|p| (p[0] - 1.5).abs() < 1e-6 && p[1].abs() < 1e-5));
        // refusals
        let bad = |f: &dyn Fn(&mut LaserScan)| {
            let mut m = hsr_scan(r.clone());
            f(&mut m);
            Scan::read(&m, Some(721)).unwrap_err()
        };
        assert!(matches!(
            bad(&|m| m.angle_increment = 0.0),
            ScanError::Increment(_)
        ));
        assert!(matches!(
            bad(&|m| m.angle_increment = -0.01),
            ScanError::Increment(_)
        ));
        assert!(matches!(
            bad(&|m| m.angle_increment = f32::NAN),
            ScanError::Increment(_)
        ));
        assert!(matches!(
            bad(&|m| m.ranges.truncate(600)),
            ScanError::BeamCount { .. }
        ));
        assert!(matches!(
            bad(&|m| m.angle_max = f32::INFINITY),
            ScanError::Angles { .. }
        ));
        assert!(matches!(
            bad(&|m| m.range_max = 0.0),
            ScanError::Limits { .. }
        ));
        assert!(matches!(
            bad(&|m| m.intensities = vec![1.0; 3]),
            ScanError::Intensities { .. }
        ));
        assert!(matches!(bad(&|m| m.ranges.clear()), ScanError::Empty));
        // a consistent scan of another laser is not this robot's
        let mut other = hsr_scan(vec![1.0; 361]);
        other.angle_increment = 4.2 / 360.0;
        assert_eq!(
            Scan::read(&other, Some(721)).unwrap_err(),
            ScanError::NotThisLaser {
                got: 361,
                want: 721
            }
        );
        assert!(Scan::read(&other, None).is_ok());
    }
}
