//! `hsr_handover_msgs`: the suite's own interfaces. The definitions are the `.msg` files of the
//! ROS package in `msgs/hsr_handover_msgs/msg/` (included verbatim, so they cannot drift).

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::geometry_msgs::{Point, Quaternion, Vector3};
use crate::std_msgs::Header;

/// Text of `hsr_handover_msgs/msg/ReceiverContext.msg`.
pub const RECEIVER_CONTEXT_MSG: &str = include_str!("../hsr_handover_msgs/msg/ReceiverContext.msg");
/// Text of `hsr_handover_msgs/msg/HandoverPlan.msg`.
pub const HANDOVER_PLAN_MSG: &str = include_str!("../hsr_handover_msgs/msg/HandoverPlan.msg");
/// Text of `hsr_handover_msgs/msg/ExecutionStatus.msg`.
pub const EXECUTION_STATUS_MSG: &str = include_str!("../hsr_handover_msgs/msg/ExecutionStatus.msg");
/// Text of `hsr_handover_msgs/msg/HandoverTask.msg`.
pub const HANDOVER_TASK_MSG: &str = include_str!("../hsr_handover_msgs/msg/HandoverTask.msg");
/// Text of `hsr_handover_msgs/msg/HandoverEpisode.msg`.
pub const HANDOVER_EPISODE_MSG: &str = include_str!("../hsr_handover_msgs/msg/HandoverEpisode.msg");
/// Text of `hsr_handover_msgs/msg/HandoverRating.msg`.
pub const HANDOVER_RATING_MSG: &str = include_str!("../hsr_handover_msgs/msg/HandoverRating.msg");
/// Text of `hsr_handover_msgs/action/ExecuteHandover.action`.
pub const EXECUTE_HANDOVER_ACTION: &str =
    include_str!("../hsr_handover_msgs/action/ExecuteHandover.action");

/// `hsr_handover_msgs/msg/ReceiverContext`: the perceived hand-over context.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ReceiverContext {
    /// Stamp of the source detection; frame of `receiver_position`.
    pub header: Header,
    /// One of the `POSTURE_*` constants.
    pub posture: u8,
    /// Confidence of the posture, `[0, 1]`.
    pub confidence: f32,
    /// Receiver position in `header.frame_id` (m).
    pub receiver_position: Point,
    /// Fragility of object / situation, `[0, 1]` (1 = full cup / frail receiver).
    pub fragility: f64,
    /// Whether a counter stands between robot and receiver.
    pub counter_present: bool,
    /// The policy's context vector.
    pub context: Vec<f64>,
    /// Names of the entries of `context`.
    pub context_labels: Vec<String>,
}

impl ReceiverContext {
    pub const POSTURE_UNKNOWN: u8 = 0;
    pub const POSTURE_STANDING: u8 = 1;
    pub const POSTURE_SITTING: u8 = 2;
    pub const POSTURE_LYING: u8 = 3;

    /// Lower-case name of a posture constant (`"unknown"` for other values).
    pub fn posture_name(posture: u8) -> &'static str {
        match posture {
            Self::POSTURE_STANDING => "standing",
            Self::POSTURE_SITTING => "sitting",
            Self::POSTURE_LYING => "lying",
            _ => "unknown",
        }
    }
}

impl_ros_message!(
    ReceiverContext,
    "hsr_handover_msgs",
    "msg",
    "ReceiverContext",
    RECEIVER_CONTEXT_MSG,
    [Header, Point]
);

/// `hsr_handover_msgs/msg/HandoverPlan`: DMP meta-parameters of one passing motion.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct HandoverPlan {
    /// Planning time; frame of `start` and `goal`.
    pub header: Header,
    /// The context the plan was made for.
    pub context: ReceiverContext,
    /// DMP start y0 the plan was made for (m).
    pub start: Point,
    /// Hand-over position g (m).
    pub goal: Point,
    /// Hand orientation at the goal.
    pub goal_orientation: Quaternion,
    /// DMP time constant = nominal duration (s).
    pub tau: f64,
    /// Number of DMP dimensions (rows of `weights`).
    pub num_dims: u32,
    /// Number of basis functions (columns of `weights`).
    pub num_basis: u32,
    /// Row-major `num_dims x num_basis` shape weights.
    pub weights: Vec<f64>,
    /// Transformation-system gain alpha_z.
    pub alpha_z: f64,
    /// Transformation-system gain beta_z.
    pub beta_z: f64,
    /// Canonical-system decay alpha_x.
    pub alpha_x: f64,
    /// Overlap of neighbouring basis functions, in (0, 1).
    pub basis_overlap: f64,
    /// Goal-filter gain (0 = none).
    pub alpha_g: f64,
    /// The [`HandoverTask::task_id`] the plan was made for (empty: no task).
    pub task_id: String,
    /// The version of the policy that made it.
    pub policy_version: String,
    /// The policy's output names and the meta-parameters omega (mean + exploration).
    pub omega_labels: Vec<String>,
    pub omega: Vec<f64>,
    /// The exploration draw in `omega` (empty: the mean).
    pub exploration: Vec<f64>,
}

impl HandoverPlan {
    /// Checks what a receiver must not trust blindly: `weights.len() == num_dims * num_basis`,
    /// finite positive `tau` and finite gains, goal and start.
    pub fn validate(&self) -> Result<(), String> {
        let expected = u64::from(self.num_dims) * u64::from(self.num_basis);
        if self.weights.len() as u64 != expected {
            return Err(format!(
                "weights has {} entries, expected num_dims x num_basis = {} x {} = {}",
                self.weights.len(),
                self.num_dims,
                self.num_basis,
                expected
            ));
        }
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(format!("tau must be finite and > 0 s, got {}", self.tau));
        }
        let finite = [
            ("alpha_z", self.alpha_z),
            ("beta_z", self.beta_z),
            ("alpha_x", self.alpha_x),
            ("basis_overlap", self.basis_overlap),
            ("alpha_g", self.alpha_g),
            ("goal.x", self.goal.x),
            ("goal.y", self.goal.y),
            ("goal.z", self.goal.z),
            ("start.x", self.start.x),
            ("start.y", self.start.y),
            ("start.z", self.start.z),
        ];
        if let Some((name, value)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("{name} must be finite, got {value}"));
        }
        if let Some(i) = self.weights.iter().position(|w| !w.is_finite()) {
            return Err(format!("weights[{i}] is not finite"));
        }
        Ok(())
    }

    /// The weights of one dimension (`None` if `dim` is out of range or the shape is invalid).
    pub fn weight_row(&self, dim: usize) -> Option<&[f64]> {
        let n = usize::try_from(self.num_basis).ok()?;
        if dim >= usize::try_from(self.num_dims).ok()? {
            return None;
        }
        self.weights.get(dim * n..(dim + 1) * n)
    }
}

impl_ros_message!(
    HandoverPlan,
    "hsr_handover_msgs",
    "msg",
    "HandoverPlan",
    HANDOVER_PLAN_MSG,
    [Header, ReceiverContext, Point, Quaternion]
);

/// `hsr_handover_msgs/msg/ExecutionStatus`: state of the hand-over executor.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ExecutionStatus {
    /// Time of the status; frame of `target` and `hand`.
    pub header: Header,
    /// One of the state constants.
    pub state: u8,
    /// Why failed / holding, which limit (empty if none).
    pub reason: String,
    /// `header.stamp` of the plan this refers to.
    pub plan_stamp: Time,
    /// Hand-over position (m).
    pub target: Point,
    /// Measured hand position (m).
    pub hand: Point,
    /// Tracking error (m).
    pub position_error: f64,
    /// Progress, `[0, 1]`.
    pub progress: f64,
}

impl ExecutionStatus {
    pub const IDLE: u8 = 0;
    pub const PLANNING: u8 = 1;
    pub const MOVING: u8 = 2;
    pub const HOLDING: u8 = 3;
    pub const DONE: u8 = 4;
    pub const FAILED: u8 = 5;

    /// Upper-case name of a state constant (`"UNKNOWN"` for other values).
    pub fn state_name(state: u8) -> &'static str {
        match state {
            Self::IDLE => "IDLE",
            Self::PLANNING => "PLANNING",
            Self::MOVING => "MOVING",
            Self::HOLDING => "HOLDING",
            Self::DONE => "DONE",
            Self::FAILED => "FAILED",
            _ => "UNKNOWN",
        }
    }
}

impl_ros_message!(
    ExecutionStatus,
    "hsr_handover_msgs",
    "msg",
    "ExecutionStatus",
    EXECUTION_STATUS_MSG,
    [Header, Time, Point]
);

/// `hsr_handover_msgs/msg/HandoverTask`: the hand-over goal the executor works on.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct HandoverTask {
    pub header: Header,
    /// A hand-over goal is active.
    pub active: bool,
    /// The goal's id (its UUID in hex).
    pub task_id: String,
    /// Fragility of the object, `[0, 1]`.
    pub fragility: f64,
    /// A counter between robot and receiver.
    pub counter_present: bool,
}

impl_ros_message!(
    HandoverTask,
    "hsr_handover_msgs",
    "msg",
    "HandoverTask",
    HANDOVER_TASK_MSG,
    [Header]
);

/// `hsr_handover_msgs/msg/HandoverEpisode`: one hand-over as the robot did it (see the
/// `.msg` file).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct HandoverEpisode {
    /// When the goal ended (or the rating came); frame of `handover_point`.
    pub header: Header,
    pub goal_id: String,
    pub policy_version: String,
    /// The context of the plan executed.
    pub context: ReceiverContext,
    pub omega_labels: Vec<String>,
    pub omega: Vec<f64>,
    pub exploration: Vec<f64>,
    /// Where the object was presented (NaN: never).
    pub handover_point: Point,
    /// An [`ExecuteHandoverResult`] outcome constant, and why.
    pub outcome: u8,
    pub reason: String,
    /// Seconds; NaN where it did not happen.
    pub approach_time: f64,
    pub reach_time: f64,
    pub release_delay: f64,
    pub retract_time: f64,
    pub total_time: f64,
    /// Unit direction of the receiver's pull (zero: none), and its peak force (N).
    pub pull_direction: Vector3,
    pub peak_pull_force: f64,
    /// The operator's rating, [`Self::RATING_WORST`]..=[`Self::RATING_BEST`], if `rated`.
    pub rated: bool,
    pub rating: u8,
}

impl HandoverEpisode {
    pub const RATING_WORST: u8 = 1;
    pub const RATING_BEST: u8 = 5;
}

impl_ros_message!(
    HandoverEpisode,
    "hsr_handover_msgs",
    "msg",
    "HandoverEpisode",
    HANDOVER_EPISODE_MSG,
    [Header, ReceiverContext, Point, Vector3]
);

/// `hsr_handover_msgs/msg/HandoverRating`: an operator's rating of a hand-over.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct HandoverRating {
    pub header: Header,
    /// The goal rated; empty: the one running, or else the last that ended.
    pub goal_id: String,
    /// [`HandoverEpisode::RATING_WORST`]..=[`HandoverEpisode::RATING_BEST`].
    pub rating: u8,
}

impl_ros_message!(
    HandoverRating,
    "hsr_handover_msgs",
    "msg",
    "HandoverRating",
    HANDOVER_RATING_MSG,
    [Header]
);

/// The three parts of `ExecuteHandover.action` (goal, result, feedback), split at its
/// `---` lines.
fn action_part(i: usize) -> &'static str {
    let text = EXECUTE_HANDOVER_ACTION;
    // each part keeps its last newline; the separators are the "---" lines
    let mut bounds = vec![0];
    for (k, _) in text.match_indices("\n---\n") {
        bounds.push(k + 1);
        bounds.push(k + 5);
    }
    bounds.push(text.len());
    match (bounds.get(2 * i), bounds.get(2 * i + 1)) {
        (Some(a), Some(b)) => &text[*a..*b],
        _ => "",
    }
}

/// `hsr_handover_msgs/action/ExecuteHandover` (served on `/handover/execute`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ExecuteHandover;

impl crate::RosAction for ExecuteHandover {
    const TYPE_NAME: &'static str = "hsr_handover_msgs/action/ExecuteHandover";
    const PACKAGE: &'static str = "hsr_handover_msgs";
    const NAME: &'static str = "ExecuteHandover";
    type Goal = ExecuteHandoverGoal;
    type Result = ExecuteHandoverResult;
    type Feedback = ExecuteHandoverFeedback;
}

/// Goal of [`ExecuteHandover`].
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ExecuteHandoverGoal {
    /// `[0, 1]`: 1 = full cup or frail receiver.
    pub fragility: f64,
    pub counter_present: bool,
    /// kg; 0 = the node's parameter.
    pub object_mass: f64,
    /// s; 0 = the node's parameter.
    pub receiver_timeout: f64,
    /// s; 0 = the node's parameter.
    pub pull_timeout: f64,
}

/// Result of [`ExecuteHandover`].
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ExecuteHandoverResult {
    /// One of the outcome constants.
    pub outcome: u8,
    pub reason: String,
    /// `ReceiverContext::POSTURE_*`.
    pub posture: u8,
    /// Frame of `handover_point` (`odom`).
    pub header: Header,
    pub handover_point: Point,
    /// s (NaN if the point was not reached).
    pub approach_time: f64,
    /// s from the estimated pull onset to the gripper command (NaN if not released).
    pub release_delay: f64,
    /// s from acceptance to the result.
    pub total_time: f64,
}

impl ExecuteHandoverResult {
    pub const HANDED_OVER: u8 = 0;
    pub const NO_RECEIVER: u8 = 1;
    pub const RECEIVER_LOST: u8 = 2;
    pub const NOT_TAKEN: u8 = 3;
    pub const REFUSED: u8 = 4;
    pub const ABORTED: u8 = 5;
    pub const CANCELED: u8 = 6;

    /// Upper-case name of an outcome constant (`"UNKNOWN"` for other values).
    pub fn outcome_name(outcome: u8) -> &'static str {
        match outcome {
            Self::HANDED_OVER => "HANDED_OVER",
            Self::NO_RECEIVER => "NO_RECEIVER",
            Self::RECEIVER_LOST => "RECEIVER_LOST",
            Self::NOT_TAKEN => "NOT_TAKEN",
            Self::REFUSED => "REFUSED",
            Self::ABORTED => "ABORTED",
            Self::CANCELED => "CANCELED",
            _ => "UNKNOWN",
        }
    }
}

/// Feedback of [`ExecuteHandover`].
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(rename = "ExecuteHandover_Feedback")]
pub struct ExecuteHandoverFeedback {
    /// One of the phase constants.
    pub phase: u8,
    /// `ReceiverContext::POSTURE_*`.
    pub posture: u8,
    /// m (NaN before a plan).
    pub distance_to_handover_point: f64,
    /// N.
    pub force_change: f64,
    /// Relative to the threshold (fires at 1).
    pub detector_statistic: f64,
}

impl ExecuteHandoverFeedback {
    pub const WAITING_FOR_RECEIVER: u8 = 0;
    pub const APPROACHING: u8 = 1;
    pub const PRESENTING: u8 = 2;
    pub const RELEASING: u8 = 3;
    pub const RETRACTING: u8 = 4;

    /// Lower-case name of a phase constant (`"unknown"` for other values).
    pub fn phase_name(phase: u8) -> &'static str {
        match phase {
            Self::WAITING_FOR_RECEIVER => "waiting for a receiver",
            Self::APPROACHING => "approaching",
            Self::PRESENTING => "presenting",
            Self::RELEASING => "releasing",
            Self::RETRACTING => "retracting",
            _ => "unknown",
        }
    }
}

/// `RosMessage` for the action parts: their text is the part of the `.action` file.
macro_rules! impl_action_part {
    ($t:ty, $name:literal, $part:expr, [$($dep:ty),* $(,)?]) => {
        impl crate::RosMessage for $t {
            const TYPE_NAME: &'static str = concat!("hsr_handover_msgs/action/", $name);
            const PACKAGE: &'static str = "hsr_handover_msgs";
            const NAME: &'static str = $name;
            const MSG_TEXT: &'static str = "";
            fn msg_text() -> &'static str {
                action_part($part)
            }
            fn visit_dependencies(_builder: &mut crate::DefinitionBuilder) {
                $( _builder.add::<$dep>(); )*
            }
        }
        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $t {}
    };
}

impl_action_part!(ExecuteHandoverGoal, "ExecuteHandover_Goal", 0, []);
impl_action_part!(
    ExecuteHandoverResult,
    "ExecuteHandover_Result",
    1,
    [Header, Point]
);
impl_action_part!(ExecuteHandoverFeedback, "ExecuteHandover_Feedback", 2, []);

/// `hsr_handover_msgs/action/ExecuteHandover_FeedbackMessage`: what the action's
/// `_action/feedback` topic carries (the bag records it).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ExecuteHandoverFeedbackMessage {
    pub goal_id: crate::action_msgs::UUID,
    pub feedback: ExecuteHandoverFeedback,
}

impl_ros_message!(
    ExecuteHandoverFeedbackMessage,
    "hsr_handover_msgs",
    "action",
    "ExecuteHandover_FeedbackMessage",
    "unique_identifier_msgs/UUID goal_id\nExecuteHandover_Feedback feedback\n",
    [crate::action_msgs::UUID, ExecuteHandoverFeedback]
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgdef::parse_msg;
    use crate::{field_names, RosMessage};

    fn check<T: RosMessage>(file_text: &str, expected_fields: &[&str], expected_deps: &[&str]) {
        // The definition IS the .msg file, followed by its dependencies.
        let def = T::definition();
        assert!(def.starts_with(file_text), "{}", T::TYPE_NAME);
        let deps: Vec<&str> = def
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(deps, expected_deps, "{}", T::TYPE_NAME);
        // Field names and order of the .msg file == the Rust struct's.
        let spec = parse_msg(file_text).expect("the .msg file parses");
        let msg_fields: Vec<&str> = spec.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(msg_fields, expected_fields, "{}", T::TYPE_NAME);
        assert_eq!(field_names::<T>(), expected_fields, "{}", T::TYPE_NAME);
    }

    #[test]
    fn msg_files_match_rust_types() {
        check::<ReceiverContext>(
            include_str!("../hsr_handover_msgs/msg/ReceiverContext.msg"),
            &[
                "header",
                "posture",
                "confidence",
                "receiver_position",
                "fragility",
                "counter_present",
                "context",
                "context_labels",
            ],
            &[
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Point",
            ],
        );
        check::<HandoverPlan>(
            include_str!("../hsr_handover_msgs/msg/HandoverPlan.msg"),
            &[
                "header",
                "context",
                "start",
                "goal",
                "goal_orientation",
                "tau",
                "num_dims",
                "num_basis",
                "weights",
                "alpha_z",
                "beta_z",
                "alpha_x",
                "basis_overlap",
                "alpha_g",
                "task_id",
                "policy_version",
                "omega_labels",
                "omega",
                "exploration",
            ],
            &[
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "hsr_handover_msgs/ReceiverContext",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
            ],
        );
        check::<ExecutionStatus>(
            include_str!("../hsr_handover_msgs/msg/ExecutionStatus.msg"),
            &[
                "header",
                "state",
                "reason",
                "plan_stamp",
                "target",
                "hand",
                "position_error",
                "progress",
            ],
            &[
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Point",
            ],
        );
    }

    /// The naming rules rosidl enforces (so colcon on the robot accepts the files).
    #[test]
    fn msg_files_follow_rosidl_rules() {
        const PRIMITIVES: [&str; 17] = [
            "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
            "int32", "uint32", "int64", "uint64", "string", "wstring", "octet", "duration",
        ];
        let field_name_ok = |n: &str| {
            n.starts_with(|c: char| c.is_ascii_lowercase())
                && n.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && !n.contains("__")
                && !n.ends_with('_')
        };
        let constant_name_ok = |n: &str| {
            n.starts_with(|c: char| c.is_ascii_uppercase())
                && n.chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
                && !n.contains("__")
                && !n.ends_with('_')
        };
        let type_ok = |t: &str| {
            let base = t.split('[').next().unwrap_or_default();
            match base.split_once('/') {
                None => PRIMITIVES.contains(&base) && base != "duration",
                Some((pkg, ty)) => {
                    field_name_ok(pkg)
                        && ty.starts_with(|c: char| c.is_ascii_uppercase())
                        && ty.chars().all(|c| c.is_ascii_alphanumeric())
                }
            }
        };
        for text in [
            RECEIVER_CONTEXT_MSG,
            HANDOVER_PLAN_MSG,
            EXECUTION_STATUS_MSG,
            HANDOVER_TASK_MSG,
            HANDOVER_EPISODE_MSG,
            HANDOVER_RATING_MSG,
            action_part(0),
            action_part(1),
            action_part(2),
        ] {
            let spec = parse_msg(text).expect("parses");
            for f in &spec.fields {
                assert!(field_name_ok(&f.name), "field name {}", f.name);
                assert!(type_ok(&f.type_name), "type {}", f.type_name);
            }
            for c in &spec.constants {
                assert!(constant_name_ok(&c.name), "constant name {}", c.name);
                assert!(
                    PRIMITIVES.contains(&c.type_name.as_str()) && !c.type_name.contains('['),
                    "constant type {}",
                    c.type_name
                );
                assert!(c.value.parse::<i64>().is_ok(), "constant value {}", c.value);
            }
        }
    }

    #[test]
    fn constants_match_msg_files() {
        let spec = parse_msg(RECEIVER_CONTEXT_MSG).expect("parses");
        let c: Vec<(&str, &str)> = spec
            .constants
            .iter()
            .map(|c| (c.name.as_str(), c.value.as_str()))
            .collect();
        assert_eq!(
            c,
            [
                ("POSTURE_UNKNOWN", "0"),
                ("POSTURE_STANDING", "1"),
                ("POSTURE_SITTING", "2"),
                ("POSTURE_LYING", "3")
            ]
        );
        assert_eq!(ReceiverContext::POSTURE_LYING, 3);
        let spec = parse_msg(EXECUTION_STATUS_MSG).expect("parses");
        let names: Vec<(&str, u8)> = spec
            .constants
            .iter()
            .map(|c| (c.name.as_str(), c.value.parse().expect("uint8")))
            .collect();
        for (name, value) in names {
            assert_eq!(ExecutionStatus::state_name(value), name);
        }
    }

    #[test]
    fn the_action_file_has_three_parts_matching_the_rust_types() {
        use crate::RosAction;
        assert_eq!(EXECUTE_HANDOVER_ACTION.matches("\n---\n").count(), 2);
        assert_eq!(
            ExecuteHandover::action_text().trim_end(),
            EXECUTE_HANDOVER_ACTION.trim_end()
        );
        check::<ExecuteHandoverGoal>(
            action_part(0),
            &[
                "fragility",
                "counter_present",
                "object_mass",
                "receiver_timeout",
                "pull_timeout",
            ],
            &[],
        );
        check::<ExecuteHandoverResult>(
            action_part(1),
            &[
                "outcome",
                "reason",
                "posture",
                "header",
                "handover_point",
                "approach_time",
                "release_delay",
                "total_time",
            ],
            &[
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Point",
            ],
        );
        check::<ExecuteHandoverFeedback>(
            action_part(2),
            &[
                "phase",
                "posture",
                "distance_to_handover_point",
                "force_change",
                "detector_statistic",
            ],
            &[],
        );
        check::<HandoverEpisode>(
            HANDOVER_EPISODE_MSG,
            &[
                "header",
                "goal_id",
                "policy_version",
                "context",
                "omega_labels",
                "omega",
                "exploration",
                "handover_point",
                "outcome",
                "reason",
                "approach_time",
                "reach_time",
                "release_delay",
                "retract_time",
                "total_time",
                "pull_direction",
                "peak_pull_force",
                "rated",
                "rating",
            ],
            &[
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "hsr_handover_msgs/ReceiverContext",
                "geometry_msgs/Point",
                "geometry_msgs/Vector3",
            ],
        );
        check::<HandoverRating>(
            HANDOVER_RATING_MSG,
            &["header", "goal_id", "rating"],
            &["std_msgs/Header", "builtin_interfaces/Time"],
        );
        check::<HandoverTask>(
            HANDOVER_TASK_MSG,
            &[
                "header",
                "active",
                "task_id",
                "fragility",
                "counter_present",
            ],
            &["std_msgs/Header", "builtin_interfaces/Time"],
        );
        let constants = |text: &str| -> Vec<(String, u8)> {
            parse_msg(text)
                .expect("parses")
                .constants
                .iter()
                .map(|c| (c.name.clone(), c.value.parse().expect("uint8")))
                .collect()
        };
        for (name, v) in constants(action_part(1)) {
            assert_eq!(ExecuteHandoverResult::outcome_name(v), name);
        }
        let phases = constants(action_part(2));
        assert_eq!(phases.len(), 5);
        for (name, v) in phases {
            let rust = ExecuteHandoverFeedback::phase_name(v)
                .replace(' ', "_")
                .to_uppercase();
            assert!(rust.starts_with(&name[..4]), "{name} vs {rust}");
        }
    }

    #[test]
    fn plan_validation() {
        let mut plan = HandoverPlan {
            tau: 2.0,
            num_dims: 3,
            num_basis: 2,
            weights: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            alpha_z: 25.0,
            beta_z: 6.25,
            alpha_x: 4.6,
            basis_overlap: 0.5,
            alpha_g: 12.5,
            ..Default::default()
        };
        assert_eq!(plan.validate(), Ok(()));
        assert_eq!(plan.weight_row(1), Some(&[3.0, 4.0][..]));
        assert_eq!(plan.weight_row(3), None);
        plan.weights.pop();
        assert!(plan.validate().unwrap_err().contains("expected"));
        assert_eq!(plan.weight_row(2), None);
        plan.weights.push(f64::NAN);
        assert!(plan.validate().unwrap_err().contains("weights[5]"));
        plan.tau = 0.0;
        assert!(plan.validate().unwrap_err().contains("tau"));
    }
}
