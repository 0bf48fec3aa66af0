//! Why a motion plan was refused. Nothing is commanded for a refused plan.

use nalgebra::Vector3;

use crate::{motion::kinematics::IkError, skill::dmp::DmpError};

/// Why a plan was refused. Nothing is commanded for a refused plan.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("invalid plan: {0}")]
    Invalid(String),
    #[error("workspace limit: hand {axis} = {value:.3} m is outside [{min:.3}, {max:.3}] m (base_footprint)")]
    Workspace {
        axis: char,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("unreachable: IK failed at t = {t:.2} s for hand position ({:.3}, {:.3}, {:.3}) m: {source}", target.x, target.y, target.z)]
    Unreachable {
        t: f64,
        target: Vector3<f64>,
        #[source]
        source: IkError,
    },
    #[error("discontinuous: at t = {t:.2} s the IK solution jumps (the arm would reconfigure, its hand leaving the path by {:.0} mm between two points)", deviation * 1e3)]
    Discontinuous { t: f64, deviation: f64 },
    #[error("joint limit: {joint} would reach {value:.3} outside [{lower:.3}, {upper:.3}]")]
    JointLimit {
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("{limit} limit: the motion would have to be slowed down {scale:.1}x (max {max:.1}x)")]
    TooSlow { limit: String, scale: f64, max: f64 },
    /// The DMP's path cannot be followed from the start and no reconfiguration from it
    /// passes (the receiver would be within reach from the via pose).
    #[error("start pose: the arm cannot leave it for this hand-over: from it, {direct}; reconfiguring through {via}, it {transition}")]
    StartPose {
        direct: String,
        via: String,
        transition: String,
    },
    /// The base's path would come closer than the margin to a scanned return, and a
    /// shortened base path with the arm taking the rest does not reach either.
    #[error("blocked: an obstacle at {distance:.2} m from the base (at ({:.2}, {:.2}) odom) is within the {margin:.2} m margin of the base's path at t = {t:.2} s", at[0], at[1])]
    Blocked {
        /// From the base's footprint at the start to the obstacle (m).
        distance: f64,
        at: [f64; 2],
        margin: f64,
        t: f64,
    },
    /// The base's footprint would move into space the laser has not seen free (its blind
    /// sector behind, or behind a return) and the base has not occupied.
    #[error("blocked: the base would move into space its laser has not seen (its footprint's edge at ({:.2}, {:.2}) odom at t = {t:.2} s; the laser sees ±2.1 rad ahead)", at[0], at[1])]
    Unseen { at: [f64; 2], t: f64 },
    /// A part of the arm would come closer than the margin to the scene or the receiver's
    /// body (the `collision` module).
    #[error("blocked: the {part} would come within {gap:.3} m of {with} (margin {margin:.2} m) at t = {t:.2} s")]
    ArmBlocked {
        part: &'static str,
        with: String,
        gap: f64,
        margin: f64,
        t: f64,
    },
    /// A part of the arm would run into the robot's own base, torso or head.
    #[error("self-collision: the {part} would come within {gap:.3} m of the robot's {with} at t = {t:.2} s")]
    SelfCollision {
        part: &'static str,
        with: &'static str,
        gap: f64,
        t: f64,
    },
    #[error("DMP: {0}")]
    Dmp(#[from] DmpError),
}

impl PlanError {
    /// The plan itself is sound but its hand-over point is out of the robot's reach from
    /// where it stands (workspace box, IK, no continuous IK path): a receiver who moves
    /// may come into reach.
    pub fn is_out_of_reach(&self) -> bool {
        matches!(
            self,
            PlanError::Workspace { .. }
                | PlanError::Unreachable { .. }
                | PlanError::Discontinuous { .. }
        )
    }

    /// The goal keeps waiting after this refusal (rather than ending): out of reach, or
    /// blocked by an obstacle or the receiver's body (either may change). A self-collision
    /// does not wait: the plan itself is wrong.
    pub fn keeps_waiting(&self) -> bool {
        self.is_out_of_reach() || self.is_blocked()
    }

    /// Blocked by something around the robot (the base's or the arm's way).
    pub fn is_blocked(&self) -> bool {
        matches!(
            self,
            PlanError::Blocked { .. } | PlanError::Unseen { .. } | PlanError::ArmBlocked { .. }
        )
    }
}
