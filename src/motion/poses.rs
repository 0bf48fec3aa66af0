//! The HSR's named poses: where a hand-over starts from.
//!
//! - `carry`: the suite's own, the object held in front of the chest (the retreat ends here).
//! - `go` and `neutral`: hsrb_interface's `whole_body.move_to_go()` ("a suitable pose for
//!   moving a mobile base", what HSR programs drive in, typically right after the grasp of the
//!   object to deliver) and `move_to_neutral()`, with the values of hsrb_interface's
//!   `joint_group.py`: arm_lift 0, arm_flex 0, arm_roll −1.57 (`go`) or 0 (`neutral`),
//!   wrist_flex −1.57, wrist_roll 0, head 0/0.
//!
//! The fake HSR starts in one (`initial_pose: go`), `handover demo --start-pose go` too; the
//! executor reconfigures from any of them, or from anywhere else
//! ([`transition`](super::executor::transition)).

use std::str::FromStr;

use super::kinematics::ARM_JOINTS;

/// The head joints, in this order.
pub const HEAD_JOINTS: [&str; 2] = ["head_pan_joint", "head_tilt_joint"];

/// A named start pose of the HSR.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NamedPose {
    Carry,
    Go,
    Neutral,
}

impl NamedPose {
    pub const ALL: [NamedPose; 3] = [NamedPose::Carry, NamedPose::Go, NamedPose::Neutral];

    pub fn name(self) -> &'static str {
        match self {
            NamedPose::Carry => "carry",
            NamedPose::Go => "go",
            NamedPose::Neutral => "neutral",
        }
    }

    /// The arm joints ([`ARM_JOINTS`] order: lift m, flex, roll, wrist flex, wrist roll rad).
    pub fn arm(self) -> [f64; 5] {
        match self {
            NamedPose::Carry => [0.05, -0.7, 0.0, -0.87, 0.0],
            NamedPose::Go => [0.0, 0.0, -1.57, -1.57, 0.0],
            NamedPose::Neutral => [0.0, 0.0, 0.0, -1.57, 0.0],
        }
    }

    /// The head joints ([`HEAD_JOINTS`] order, rad): the carry pose looks down at the hand.
    pub fn head(self) -> [f64; 2] {
        match self {
            NamedPose::Carry => [0.0, -0.3],
            NamedPose::Go | NamedPose::Neutral => [0.0, 0.0],
        }
    }

    /// Joint name → position for every arm and head joint.
    pub fn joints(self) -> impl Iterator<Item = (&'static str, f64)> {
        ARM_JOINTS
            .into_iter()
            .zip(self.arm())
            .chain(HEAD_JOINTS.into_iter().zip(self.head()))
    }
}

impl std::fmt::Display for NamedPose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for NamedPose {
    type Err = String;
    fn from_str(s: &str) -> Result<NamedPose, String> {
        NamedPose::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown pose {s:?} (known: carry, go, neutral)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_the_poses_are_within_the_urdf_limits() {
        let kin = crate::motion::kinematics::HsrKinematics::default_model();
        for p in NamedPose::ALL {
            assert_eq!(p.name().parse::<NamedPose>(), Ok(p));
            let q = crate::motion::kinematics::whole_body([0.0; 3], p.arm());
            assert!(kin.within_limits(&q, 0.0), "{p}");
        }
        assert!("home"
            .parse::<NamedPose>()
            .unwrap_err()
            .contains("carry, go, neutral"));
        // go and neutral differ by the arm roll only (hsrb_interface)
        let (g, n) = (NamedPose::Go.arm(), NamedPose::Neutral.arm());
        assert_eq!((g[2], n[2]), (-1.57, 0.0));
        assert_eq!([g[0], g[1], g[3], g[4]], [n[0], n[1], n[3], n[4]]);
    }
}
