//! Joint limits of every actuated URDF joint, as the controllers enforce them.

use std::collections::BTreeMap;

use crate::robot::controller::JointLimit;

/// The HSR's ros2_control config caps arm and head joints at this velocity (rad/s or m/s is
/// left to the URDF for prismatic joints).
pub const CONTROLLER_VELOCITY_CAP: f64 = 1.0;

/// Why limits could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LimitsError {
    #[error("URDF does not parse: {0}")]
    Urdf(String),
    #[error("joint {joint}: {reason}")]
    Joint { joint: String, reason: String },
}

/// Position and velocity limits of every revolute/prismatic joint of a URDF, with revolute
/// velocities capped at [`CONTROLLER_VELOCITY_CAP`]. Mimic joints are left out (not commanded).
pub fn from_urdf(urdf: &str) -> Result<BTreeMap<String, JointLimit>, LimitsError> {
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| LimitsError::Urdf(e.to_string()))?;
    let mut out = BTreeMap::new();
    for j in &robot.joints {
        let revolute = matches!(j.joint_type, urdf_rs::JointType::Revolute);
        if !(revolute || matches!(j.joint_type, urdf_rs::JointType::Prismatic)) || j.mimic.is_some()
        {
            continue;
        }
        let l = &j.limit;
        // A joint pinned by equal limits (e.g. the official model's force-sensor frame) is fixed.
        if l.lower == l.upper {
            continue;
        }
        if !(l.lower.is_finite() && l.upper.is_finite() && l.lower <= l.upper && l.velocity > 0.0) {
            return Err(LimitsError::Joint {
                joint: j.name.clone(),
                reason: format!(
                    "bad limits lower={} upper={} velocity={}",
                    l.lower, l.upper, l.velocity
                ),
            });
        }
        let velocity = if revolute {
            l.velocity.min(CONTROLLER_VELOCITY_CAP)
        } else {
            l.velocity
        };
        out.insert(
            j.name.clone(),
            JointLimit {
                name: j.name.clone(),
                lower: l.lower,
                upper: l.upper,
                velocity,
            },
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_urdf_has_the_spec_limits() {
        let l = from_urdf(include_str!("../../urdf/hsrb.urdf")).unwrap();
        let lift = &l["arm_lift_joint"];
        assert_eq!((lift.lower, lift.upper, lift.velocity), (0.0, 0.69, 0.2));
        let flex = &l["arm_flex_joint"];
        assert_eq!((flex.lower, flex.upper, flex.velocity), (-2.62, 0.0, 1.0));
        assert!(
            !l.contains_key("torso_lift_joint"),
            "mimic joints are not commanded"
        );
        assert!(l.contains_key("head_pan_joint") && l.contains_key("head_tilt_joint"));
    }

    #[test]
    fn official_urdf_loads_too() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/reference/hsrb_description/hsrb4s.urdf"
        ))
        .expect(
            "the official HSR URDF must be at ../shared/reference/hsrb_description/hsrb4s.urdf",
        );
        let l = from_urdf(&text).unwrap();
        assert_eq!(l["wrist_roll_joint"].upper, 3.67);
    }
}
