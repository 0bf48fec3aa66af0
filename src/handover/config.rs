//! The hand-over's settings (what the `dmp_executor` node's parameters become, see
//! `params.rs`): limits, timeouts, the command mode, the release detector.

use super::release::{CusumFz, PullDetector, PullSettings, ReleaseDetector};
use crate::motion::{
    base_clearance::ClearanceConfig, collision::ArmConfig, executor::ExecutorConfig,
    poses::NamedPose, scene::Obstacle,
};

/// How plans are sent to the arm and base controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandMode {
    /// The whole plan at once.
    Trajectory,
    /// A rolling horizon, re-sent on every tick.
    Stream,
}

/// Settings of the hand-over (the `dmp_executor` node's parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskConfig {
    pub executor: ExecutorConfig,
    /// The base kept clear of the laser's returns (`scan_timeout` 0: no laser, unchecked).
    pub clearance: ClearanceConfig,
    /// The arm kept clear of the robot, the scene and the receiver.
    pub arm: ArmConfig,
    /// Known furniture the arm keeps clear of (`odom`; the `arm.scene_file`).
    pub scene: Vec<Obstacle>,
    pub mode: CommandMode,
    /// Rolling horizon of `Stream` (s).
    pub horizon: f64,
    /// Lead time of a trajectory's start (s): arm and base start it together.
    pub start_delay: f64,
    /// The arm's carry pose, retreated to after a hand-over (ARM_JOINTS order).
    pub carry_pose: [f64; 5],
    pub joint_state_timeout: f64,
    /// Receiver unknown or context older than this while approaching = lost (s; 0 = off).
    pub context_timeout: f64,
    /// Wrist force older than this while holding the object for a receiver (s).
    pub wrench_timeout: f64,
    /// Defaults of the goal's timeouts (s).
    pub receiver_timeout: f64,
    pub pull_timeout: f64,
    pub goal_tolerance: f64,
    pub goal_time_tolerance: f64,
    pub stop_time: f64,
    pub max_tracking_error: f64,
    pub release: PullSettings,
    /// Which release detector decides (the suite's, or the original one for comparison).
    pub detector: DetectorKind,
    /// Gripper command when releasing (rad) and how long the opening takes (s).
    pub gripper_open: f64,
    pub gripper_open_time: f64,
    /// The gripper holds something only below this aperture (rad).
    pub gripper_holding_max: f64,
    /// The object has left once the gripper has been measured open (above
    /// `gripper_holding_max`) for `release_confirm_time` (s); the gripper must get there
    /// within `release_timeout` (s).
    pub release_confirm_time: f64,
    pub release_timeout: f64,
    /// Start a goal of its own whenever idle.
    pub auto_start: bool,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            executor: ExecutorConfig::default(),
            clearance: ClearanceConfig::default(),
            arm: ArmConfig::default(),
            scene: Vec::new(),
            mode: CommandMode::Stream,
            horizon: 0.5,
            start_delay: 0.1,
            carry_pose: NamedPose::Carry.arm(),
            joint_state_timeout: 0.2,
            context_timeout: 1.5,
            wrench_timeout: 0.5,
            receiver_timeout: 30.0,
            pull_timeout: 20.0,
            goal_tolerance: 0.02,
            goal_time_tolerance: 2.0,
            stop_time: 0.2,
            max_tracking_error: 0.1,
            release: PullSettings::default(),
            detector: DetectorKind::Pull,
            gripper_open: 1.24,
            // hand_motor_joint's URDF velocity limit is 1 rad/s: fully open from closed
            gripper_open_time: 1.3,
            gripper_holding_max: 0.6,
            release_confirm_time: 0.2,
            release_timeout: 3.0,
            auto_start: false,
        }
    }
}

/// Which release detector a hand-over uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DetectorKind {
    /// [`PullDetector`]: payload-compensated, whole force vector, sequential test.
    #[default]
    Pull,
    /// [`CusumFz`]: the original work's one-axis CUSUM (a baseline to compare with).
    CusumFz,
}

impl DetectorKind {
    pub(super) fn make(self, settings: PullSettings) -> Box<dyn ReleaseDetector + Send> {
        match self {
            DetectorKind::Pull => Box::new(PullDetector::new(settings)),
            DetectorKind::CusumFz => Box::new(CusumFz::new(settings.baseline_window)),
        }
    }
}

impl std::str::FromStr for DetectorKind {
    type Err = String;
    fn from_str(s: &str) -> Result<DetectorKind, String> {
        match s {
            "pull" => Ok(DetectorKind::Pull),
            "cusum_fz" => Ok(DetectorKind::CusumFz),
            other => Err(format!(
                "release detector must be pull or cusum_fz, got {other:?}"
            )),
        }
    }
}
