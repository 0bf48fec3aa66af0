//! Joint limits: the one joint-limit type the planner, the IK and the fake robot's
//! controllers share, and the limits of every actuated URDF joint as the HSR's controllers
//! enforce them.

use std::collections::BTreeMap;

/// The HSR's ros2_control config caps revolute arm and head joints at this velocity
/// (rad/s); prismatic joints keep their URDF velocity.
pub const CONTROLLER_VELOCITY_CAP: f64 = 1.0;

/// Position and velocity limits of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimit {
    pub name: String,
    /// Position limits (m or rad); ±inf for the base's virtual joints.
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit to plan and move with (m/s or rad/s): the URDF value, capped at
    /// [`CONTROLLER_VELOCITY_CAP`] for revolute joints; the configured value for the base.
    pub velocity: f64,
    /// Velocity limit written in the URDF (`None` for joints not in the URDF).
    pub urdf_velocity: Option<f64>,
    /// Effort limit from the URDF (`None` for joints not in the URDF).
    pub effort: Option<f64>,
}

impl JointLimit {
    /// A joint that is not in a URDF (tests, configured joints).
    pub fn new(name: &str, lower: f64, upper: f64, velocity: f64) -> JointLimit {
        JointLimit {
            name: name.to_string(),
            lower,
            upper,
            velocity,
            urdf_velocity: None,
            effort: None,
        }
    }

    /// A joint without position limits (the omni base's virtual joints).
    pub fn unbounded(name: &str, velocity: f64) -> JointLimit {
        JointLimit {
            name: name.to_string(),
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity,
            urdf_velocity: None,
            effort: None,
        }
    }

    /// `true` if `q` lies within `[lower, upper]` (`tol` of slack).
    pub fn contains(&self, q: f64, tol: f64) -> bool {
        q >= self.lower - tol && q <= self.upper + tol
    }
}

/// `initial` (missing entries = 0) clamped into `limits`, one value per limit.
pub fn clamp_into(limits: &[JointLimit], initial: &[f64]) -> Vec<f64> {
    limits
        .iter()
        .enumerate()
        .map(|(i, l)| {
            initial
                .get(i)
                .copied()
                .unwrap_or(0.0)
                .clamp(l.lower, l.upper)
        })
        .collect()
}

/// Why limits could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LimitsError {
    #[error("URDF does not parse: {0}")]
    Urdf(#[from] urdf_rs::UrdfError),
    #[error("joint {joint}: {reason}")]
    Joint { joint: String, reason: String },
}

/// Position and velocity limits of every revolute/prismatic joint of a URDF, with revolute
/// velocities capped at [`CONTROLLER_VELOCITY_CAP`]. Mimic joints are left out (not commanded).
pub fn from_urdf(urdf: &str) -> Result<BTreeMap<String, JointLimit>, LimitsError> {
    let robot = urdf_rs::read_from_string(urdf)?;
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
                urdf_velocity: Some(l.velocity),
                effort: Some(l.effort),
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
