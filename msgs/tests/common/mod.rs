//! Shared test helpers: non-trivial sample values of every type, the list of all types, and
//! CDR helpers.
#![allow(dead_code)]

use hsr_handover_msgs::builtin_interfaces::{Duration, Time};
use hsr_handover_msgs::control_msgs::*;
use hsr_handover_msgs::geometry_msgs::*;
use hsr_handover_msgs::hsr_handover_msgs::*;
use hsr_handover_msgs::nav_msgs::*;
use hsr_handover_msgs::sensor_msgs::*;
use hsr_handover_msgs::std_msgs::{self, ColorRGBA, Header};
use hsr_handover_msgs::trajectory_msgs::*;
use hsr_handover_msgs::vision_msgs::*;
use hsr_handover_msgs::visualization_msgs::*;

/// A value with every field non-default and every sequence non-empty.
pub trait Sample {
    fn sample() -> Self;
}

fn cov(offset: f64) -> [f64; 36] {
    let mut c = [0.0; 36];
    for (i, v) in c.iter_mut().enumerate() {
        *v = offset + i as f64 * 0.5;
    }
    c
}

impl Sample for Time {
    fn sample() -> Self {
        Time::new(1_700_000_123, 456_789_012)
    }
}
impl Sample for Duration {
    fn sample() -> Self {
        Duration::new(-3, 250_000_000)
    }
}
impl Sample for Header {
    fn sample() -> Self {
        Header::new("base_footprint", Time::sample())
    }
}
impl Sample for std_msgs::String {
    fn sample() -> Self {
        std_msgs::String::new("<robot name=\"hsrb\"/> ünïcode")
    }
}
impl Sample for ColorRGBA {
    fn sample() -> Self {
        ColorRGBA::new(0.1, 0.2, 0.3, 0.9)
    }
}
impl Sample for Point {
    fn sample() -> Self {
        Point::new(0.4, 0.078, 1.0)
    }
}
impl Sample for Point32 {
    fn sample() -> Self {
        Point32 {
            x: 1.5,
            y: -2.5,
            z: 3.25,
        }
    }
}
impl Sample for Quaternion {
    fn sample() -> Self {
        Quaternion::new(0.5, -0.5, 0.5, 0.5)
    }
}
impl Sample for Pose {
    fn sample() -> Self {
        Pose {
            position: Point::sample(),
            orientation: Quaternion::sample(),
        }
    }
}
impl Sample for PoseStamped {
    fn sample() -> Self {
        PoseStamped {
            header: Header::sample(),
            pose: Pose::sample(),
        }
    }
}
impl Sample for Vector3 {
    fn sample() -> Self {
        Vector3::new(-1.0, 2.0, -6.5)
    }
}
impl Sample for Wrench {
    fn sample() -> Self {
        Wrench {
            force: Vector3::sample(),
            torque: Vector3::new(0.01, 0.02, 0.03),
        }
    }
}
impl Sample for WrenchStamped {
    fn sample() -> Self {
        WrenchStamped {
            header: Header::new("hand_palm_link", Time::new(5, 6)),
            wrench: Wrench::sample(),
        }
    }
}
impl Sample for Twist {
    fn sample() -> Self {
        Twist {
            linear: Vector3::new(0.05, 0.0, 0.0),
            angular: Vector3::new(0.0, 0.0, -0.3),
        }
    }
}
impl Sample for Transform {
    fn sample() -> Self {
        Transform {
            translation: Vector3::sample(),
            rotation: Quaternion::sample(),
        }
    }
}
impl Sample for PoseWithCovariance {
    fn sample() -> Self {
        PoseWithCovariance {
            pose: Pose::sample(),
            covariance: cov(1.0),
        }
    }
}
impl Sample for TwistWithCovariance {
    fn sample() -> Self {
        TwistWithCovariance {
            twist: Twist::sample(),
            covariance: cov(-4.0),
        }
    }
}
impl Sample for JointState {
    fn sample() -> Self {
        JointState {
            header: Header::sample(),
            name: vec!["arm_lift_joint".into(), "arm_flex_joint".into()],
            position: vec![0.2, -1.1],
            velocity: vec![0.01, 0.02],
            effort: vec![3.0, 4.0],
        }
    }
}
impl Sample for CompressedImage {
    fn sample() -> Self {
        CompressedImage {
            header: Header::sample(),
            format: "png".into(),
            data: vec![0x89, b'P', b'N', b'G', 0, 255],
        }
    }
}
impl Sample for JointTrajectoryPoint {
    fn sample() -> Self {
        JointTrajectoryPoint {
            positions: vec![0.1, 0.2, 0.3],
            velocities: vec![0.0, 0.5, 0.0],
            accelerations: vec![1.0],
            effort: vec![7.0, 8.0],
            time_from_start: Duration::new(2, 500_000_000),
        }
    }
}
impl Sample for JointTrajectory {
    fn sample() -> Self {
        JointTrajectory {
            header: Header::sample(),
            joint_names: vec!["a".into(), "bb".into(), "ccc".into()],
            points: vec![
                JointTrajectoryPoint::sample(),
                JointTrajectoryPoint::default(),
            ],
        }
    }
}
impl Sample for MultiDOFJointTrajectoryPoint {
    fn sample() -> Self {
        MultiDOFJointTrajectoryPoint {
            transforms: vec![Transform::sample()],
            velocities: vec![Twist::sample(), Twist::default()],
            accelerations: vec![Twist::sample()],
            time_from_start: Duration::new(1, 1),
        }
    }
}
impl Sample for MultiDOFJointTrajectory {
    fn sample() -> Self {
        MultiDOFJointTrajectory {
            header: Header::sample(),
            joint_names: vec!["odom".into()],
            points: vec![MultiDOFJointTrajectoryPoint::sample()],
        }
    }
}
impl Sample for Point2D {
    fn sample() -> Self {
        Point2D {
            x: 320.5,
            y: 240.25,
        }
    }
}
impl Sample for Pose2D {
    fn sample() -> Self {
        Pose2D {
            position: Point2D::sample(),
            theta: 0.1,
        }
    }
}
impl Sample for BoundingBox2D {
    fn sample() -> Self {
        BoundingBox2D {
            center: Pose2D::sample(),
            size_x: 100.0,
            size_y: 250.0,
        }
    }
}
impl Sample for BoundingBox3D {
    fn sample() -> Self {
        BoundingBox3D {
            center: Pose::sample(),
            size: Vector3::new(0.5, 0.4, 1.7),
        }
    }
}
impl Sample for ObjectHypothesis {
    fn sample() -> Self {
        ObjectHypothesis {
            class_id: "person".into(),
            score: 0.93,
        }
    }
}
impl Sample for ObjectHypothesisWithPose {
    fn sample() -> Self {
        ObjectHypothesisWithPose {
            hypothesis: ObjectHypothesis::sample(),
            pose: PoseWithCovariance::sample(),
        }
    }
}
impl Sample for Detection2D {
    fn sample() -> Self {
        Detection2D {
            header: Header::sample(),
            results: vec![ObjectHypothesisWithPose::sample()],
            bbox: BoundingBox2D::sample(),
            id: "7".into(),
        }
    }
}
impl Sample for Detection2DArray {
    fn sample() -> Self {
        Detection2DArray {
            header: Header::sample(),
            detections: vec![Detection2D::sample(), Detection2D::default()],
        }
    }
}
impl Sample for Detection3D {
    fn sample() -> Self {
        Detection3D {
            header: Header::sample(),
            results: vec![ObjectHypothesisWithPose::sample()],
            bbox: BoundingBox3D::sample(),
            id: "x".into(),
        }
    }
}
impl Sample for Detection3DArray {
    fn sample() -> Self {
        Detection3DArray {
            header: Header::sample(),
            detections: vec![Detection3D::sample()],
        }
    }
}
impl Sample for JointTolerance {
    fn sample() -> Self {
        JointTolerance {
            name: "arm_flex_joint".into(),
            position: 0.05,
            velocity: -1.0,
            acceleration: 0.0,
        }
    }
}
impl Sample for JointComponentTolerance {
    fn sample() -> Self {
        JointComponentTolerance {
            joint_name: "odom".into(),
            component: JointComponentTolerance::ROTATION,
            position: 0.1,
            velocity: 0.2,
            acceleration: 0.3,
        }
    }
}
impl Sample for FollowJointTrajectoryGoal {
    fn sample() -> Self {
        FollowJointTrajectoryGoal {
            trajectory: JointTrajectory::sample(),
            multi_dof_trajectory: MultiDOFJointTrajectory::sample(),
            path_tolerance: vec![JointTolerance::sample()],
            component_path_tolerance: vec![JointComponentTolerance::sample()],
            goal_tolerance: vec![JointTolerance::sample(), JointTolerance::default()],
            component_goal_tolerance: vec![JointComponentTolerance::sample()],
            goal_time_tolerance: Duration::new(0, 500_000_000),
        }
    }
}
impl Sample for FollowJointTrajectoryResult {
    fn sample() -> Self {
        FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED,
            error_string: "arm_flex_joint off by 0.2 rad".into(),
        }
    }
}
impl Sample for FollowJointTrajectoryFeedback {
    fn sample() -> Self {
        FollowJointTrajectoryFeedback {
            header: Header::sample(),
            joint_names: vec!["j".into()],
            desired: JointTrajectoryPoint::sample(),
            actual: JointTrajectoryPoint::default(),
            error: JointTrajectoryPoint::sample(),
            multi_dof_joint_names: vec!["m".into()],
            multi_dof_desired: MultiDOFJointTrajectoryPoint::sample(),
            multi_dof_actual: MultiDOFJointTrajectoryPoint::default(),
            multi_dof_error: MultiDOFJointTrajectoryPoint::sample(),
        }
    }
}
impl Sample for JointTrajectoryControllerState {
    fn sample() -> Self {
        JointTrajectoryControllerState {
            header: Header::sample(),
            joint_names: vec!["arm_lift_joint".into()],
            reference: JointTrajectoryPoint::sample(),
            feedback: JointTrajectoryPoint::sample(),
            error: JointTrajectoryPoint::default(),
            output: JointTrajectoryPoint::sample(),
            desired: JointTrajectoryPoint::sample(),
            actual: JointTrajectoryPoint::sample(),
            multi_dof_joint_names: vec!["odom".into(), "x".into()],
            multi_dof_reference: MultiDOFJointTrajectoryPoint::sample(),
            multi_dof_feedback: MultiDOFJointTrajectoryPoint::default(),
            multi_dof_error: MultiDOFJointTrajectoryPoint::sample(),
            multi_dof_output: MultiDOFJointTrajectoryPoint::sample(),
            multi_dof_desired: MultiDOFJointTrajectoryPoint::sample(),
            multi_dof_actual: MultiDOFJointTrajectoryPoint::sample(),
        }
    }
}
impl Sample for UVCoordinate {
    fn sample() -> Self {
        UVCoordinate { u: 0.25, v: 0.75 }
    }
}
impl Sample for MeshFile {
    fn sample() -> Self {
        MeshFile {
            filename: "cup.stl".into(),
            data: vec![1, 2, 3],
        }
    }
}
impl Sample for Marker {
    fn sample() -> Self {
        Marker {
            header: Header::sample(),
            ns: "dmp".into(),
            id: 3,
            r#type: Marker::LINE_STRIP,
            action: Marker::ADD,
            pose: Pose::sample(),
            scale: Vector3::new(0.01, 0.0, 0.0),
            color: ColorRGBA::sample(),
            lifetime: Duration::new(1, 0),
            frame_locked: true,
            points: vec![Point::sample(), Point::new(0.5, 0.0, 0.8)],
            colors: vec![ColorRGBA::sample()],
            texture_resource: "package://x/t.png".into(),
            texture: CompressedImage::sample(),
            uv_coordinates: vec![UVCoordinate::sample()],
            text: "hand-over".into(),
            mesh_resource: "package://x/cup.dae".into(),
            mesh_file: MeshFile::sample(),
            mesh_use_embedded_materials: true,
        }
    }
}
impl Sample for MarkerArray {
    fn sample() -> Self {
        MarkerArray {
            markers: vec![Marker::sample(), Marker::default()],
        }
    }
}
impl Sample for Odometry {
    fn sample() -> Self {
        Odometry {
            header: Header::new("odom", Time::new(10, 20)),
            child_frame_id: "base_footprint".into(),
            pose: PoseWithCovariance::sample(),
            twist: TwistWithCovariance::sample(),
        }
    }
}
impl Sample for ReceiverContext {
    fn sample() -> Self {
        ReceiverContext {
            header: Header::sample(),
            posture: ReceiverContext::POSTURE_SITTING,
            confidence: 0.8,
            receiver_position: Point::new(1.2, -0.1, 0.9),
            fragility: 0.7,
            counter_present: true,
            context: vec![0.5, 0.0, 0.0],
            context_labels: vec!["seated".into(), "lying".into(), "standing".into()],
        }
    }
}
impl Sample for HandoverPlan {
    fn sample() -> Self {
        HandoverPlan {
            header: Header::sample(),
            context: ReceiverContext::sample(),
            start: Point::new(0.158, 0.078, 0.8255),
            goal: Point::new(0.5, 0.078, 0.7),
            goal_orientation: Quaternion::new(0.0, 0.0, 1.0, 0.0),
            tau: 3.5,
            num_dims: 3,
            num_basis: 2,
            weights: vec![1.0, -2.0, 3.0, -4.0, 5.0, -6.0],
            alpha_z: 25.0,
            beta_z: 6.25,
            alpha_x: 4.6,
            basis_overlap: 0.5,
            alpha_g: 0.0,
            task_id: "9f1c".into(),
            policy_version: "3f2a9c01b7d4".into(),
            omega_labels: vec!["goal_x".into(), "tau".into()],
            omega: vec![0.5, 3.5],
            exploration: vec![0.01, -0.2],
        }
    }
}
impl Sample for HandoverEpisode {
    fn sample() -> Self {
        HandoverEpisode {
            header: Header::sample(),
            goal_id: "9f1c".into(),
            policy_version: "3f2a9c01b7d4".into(),
            context: ReceiverContext::sample(),
            omega_labels: vec!["goal_x".into(), "tau".into()],
            omega: vec![0.5, 3.5],
            exploration: vec![0.02, 0.0],
            handover_point: Point::new(0.5, 0.078, 0.7),
            outcome: 0,
            reason: "the receiver took the object".into(),
            approach_time: 3.1,
            reach_time: 0.45,
            release_delay: 0.1,
            retract_time: 2.2,
            total_time: 6.5,
            pull_direction: Vector3::new(0.9, 0.0, 0.43),
            peak_pull_force: 5.2,
            rated: true,
            rating: 4,
        }
    }
}
impl Sample for HandoverRating {
    fn sample() -> Self {
        HandoverRating {
            header: Header::sample(),
            goal_id: "9f1c".into(),
            rating: 5,
        }
    }
}
impl Sample for HandoverTask {
    fn sample() -> Self {
        HandoverTask {
            header: Header::sample(),
            active: true,
            task_id: "9f1c".into(),
            fragility: 0.25,
            counter_present: true,
        }
    }
}
impl Sample for ExecuteHandoverGoal {
    fn sample() -> Self {
        ExecuteHandoverGoal {
            fragility: 0.5,
            counter_present: true,
            object_mass: 0.3,
            receiver_timeout: 10.0,
            pull_timeout: 0.0,
        }
    }
}
impl Sample for ExecuteHandoverResult {
    fn sample() -> Self {
        ExecuteHandoverResult {
            outcome: ExecuteHandoverResult::NOT_TAKEN,
            reason: "nobody pulled within 20 s".into(),
            posture: 2,
            header: Header::sample(),
            handover_point: Point::new(0.5, 0.078, 0.7),
            approach_time: 2.9,
            release_delay: 0.11,
            total_time: 31.5,
        }
    }
}
impl Sample for ExecuteHandoverFeedbackMessage {
    fn sample() -> Self {
        ExecuteHandoverFeedbackMessage {
            goal_id: hsr_handover_msgs::action_msgs::UUID { uuid: [7; 16] },
            feedback: ExecuteHandoverFeedback::sample(),
        }
    }
}
impl Sample for hsr_handover_msgs::action_msgs::UUID {
    fn sample() -> Self {
        hsr_handover_msgs::action_msgs::UUID { uuid: [9; 16] }
    }
}
impl Sample for hsr_handover_msgs::action_msgs::GoalInfo {
    fn sample() -> Self {
        hsr_handover_msgs::action_msgs::GoalInfo {
            goal_id: Sample::sample(),
            stamp: Time::new(1_700_000_000, 6),
        }
    }
}
impl Sample for hsr_handover_msgs::action_msgs::GoalStatus {
    fn sample() -> Self {
        hsr_handover_msgs::action_msgs::GoalStatus {
            goal_info: Sample::sample(),
            status: 4,
        }
    }
}
impl Sample for hsr_handover_msgs::action_msgs::GoalStatusArray {
    fn sample() -> Self {
        use hsr_handover_msgs::action_msgs::*;
        GoalStatusArray {
            status_list: vec![GoalStatus {
                goal_info: GoalInfo {
                    goal_id: UUID { uuid: [3; 16] },
                    stamp: Time::new(1_700_000_000, 5),
                },
                status: GoalStatus::STATUS_EXECUTING,
            }],
        }
    }
}
impl Sample for ExecuteHandoverFeedback {
    fn sample() -> Self {
        ExecuteHandoverFeedback {
            phase: ExecuteHandoverFeedback::PRESENTING,
            posture: 1,
            distance_to_handover_point: 0.004,
            force_change: 1.25,
            detector_statistic: 0.3,
        }
    }
}
impl Sample for ExecutionStatus {
    fn sample() -> Self {
        ExecutionStatus {
            header: Header::sample(),
            state: ExecutionStatus::HOLDING,
            reason: "velocity limit of arm_flex_joint".into(),
            plan_stamp: Time::new(1_700_000_000, 1),
            target: Point::new(0.5, 0.078, 0.7),
            hand: Point::new(0.45, 0.07, 0.72),
            position_error: 0.012,
            progress: 0.6,
        }
    }
}

/// Calls `$m!(Type)` for every message type of the crate.
#[macro_export]
macro_rules! for_all_types {
    ($m:ident) => {
        $m!(hsr_handover_msgs::builtin_interfaces::Time);
        $m!(hsr_handover_msgs::builtin_interfaces::Duration);
        $m!(hsr_handover_msgs::std_msgs::Header);
        $m!(hsr_handover_msgs::std_msgs::String);
        $m!(hsr_handover_msgs::std_msgs::ColorRGBA);
        $m!(hsr_handover_msgs::geometry_msgs::Point);
        $m!(hsr_handover_msgs::geometry_msgs::Point32);
        $m!(hsr_handover_msgs::geometry_msgs::Quaternion);
        $m!(hsr_handover_msgs::geometry_msgs::Pose);
        $m!(hsr_handover_msgs::geometry_msgs::PoseStamped);
        $m!(hsr_handover_msgs::geometry_msgs::Vector3);
        $m!(hsr_handover_msgs::geometry_msgs::Wrench);
        $m!(hsr_handover_msgs::geometry_msgs::WrenchStamped);
        $m!(hsr_handover_msgs::geometry_msgs::Twist);
        $m!(hsr_handover_msgs::geometry_msgs::Transform);
        $m!(hsr_handover_msgs::geometry_msgs::PoseWithCovariance);
        $m!(hsr_handover_msgs::geometry_msgs::TwistWithCovariance);
        $m!(hsr_handover_msgs::sensor_msgs::JointState);
        $m!(hsr_handover_msgs::sensor_msgs::CompressedImage);
        $m!(hsr_handover_msgs::trajectory_msgs::JointTrajectoryPoint);
        $m!(hsr_handover_msgs::trajectory_msgs::JointTrajectory);
        $m!(hsr_handover_msgs::trajectory_msgs::MultiDOFJointTrajectoryPoint);
        $m!(hsr_handover_msgs::trajectory_msgs::MultiDOFJointTrajectory);
        $m!(hsr_handover_msgs::vision_msgs::Point2D);
        $m!(hsr_handover_msgs::vision_msgs::Pose2D);
        $m!(hsr_handover_msgs::vision_msgs::BoundingBox2D);
        $m!(hsr_handover_msgs::vision_msgs::BoundingBox3D);
        $m!(hsr_handover_msgs::vision_msgs::ObjectHypothesis);
        $m!(hsr_handover_msgs::vision_msgs::ObjectHypothesisWithPose);
        $m!(hsr_handover_msgs::vision_msgs::Detection2D);
        $m!(hsr_handover_msgs::vision_msgs::Detection2DArray);
        $m!(hsr_handover_msgs::vision_msgs::Detection3D);
        $m!(hsr_handover_msgs::vision_msgs::Detection3DArray);
        $m!(hsr_handover_msgs::control_msgs::JointTolerance);
        $m!(hsr_handover_msgs::control_msgs::JointComponentTolerance);
        $m!(hsr_handover_msgs::control_msgs::FollowJointTrajectoryGoal);
        $m!(hsr_handover_msgs::control_msgs::FollowJointTrajectoryResult);
        $m!(hsr_handover_msgs::control_msgs::FollowJointTrajectoryFeedback);
        $m!(hsr_handover_msgs::control_msgs::JointTrajectoryControllerState);
        $m!(hsr_handover_msgs::visualization_msgs::UVCoordinate);
        $m!(hsr_handover_msgs::visualization_msgs::MeshFile);
        $m!(hsr_handover_msgs::visualization_msgs::Marker);
        $m!(hsr_handover_msgs::visualization_msgs::MarkerArray);
        $m!(hsr_handover_msgs::nav_msgs::Odometry);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ReceiverContext);
        $m!(hsr_handover_msgs::hsr_handover_msgs::HandoverPlan);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ExecutionStatus);
        $m!(hsr_handover_msgs::hsr_handover_msgs::HandoverTask);
        $m!(hsr_handover_msgs::hsr_handover_msgs::HandoverEpisode);
        $m!(hsr_handover_msgs::hsr_handover_msgs::HandoverRating);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverGoal);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverFeedback);
        $m!(hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverFeedbackMessage);
        $m!(hsr_handover_msgs::action_msgs::UUID);
        $m!(hsr_handover_msgs::action_msgs::GoalInfo);
        $m!(hsr_handover_msgs::action_msgs::GoalStatus);
        $m!(hsr_handover_msgs::action_msgs::GoalStatusArray);
    };
}

/// Payload as rosbag2 stores it: 4-byte CDR_LE header + little-endian CDR.
pub fn encode<T: serde::Serialize>(value: &T) -> Vec<u8> {
    let body = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(value).expect("CDR encoding");
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend_from_slice(&body);
    out
}

/// Decodes a rosbag2 payload; returns the value and the number of unread bytes after it.
pub fn decode<T: serde::de::DeserializeOwned>(payload: &[u8]) -> (T, usize) {
    assert!(payload.len() >= 4, "payload shorter than the CDR header");
    assert_eq!(
        &payload[..2],
        &[0x00, 0x01],
        "expected a CDR_LE encapsulation header"
    );
    let body = &payload[4..];
    let (value, consumed) =
        cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body).expect("CDR decoding");
    (value, body.len() - consumed)
}

/// Reads a file of ../shared relative to the repository root, failing clearly if absent.
pub fn shared_file(relative: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared")
        .join(relative);
    std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "test data {} is missing ({e}): these tests need the shared data directory \
             ../shared next to the repository",
            path.display()
        )
    })
}
