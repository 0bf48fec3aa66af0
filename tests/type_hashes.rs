//! The RIHS01 type hashes the suite computes (`hsr_handover_msgs::type_hash`) equal the ones
//! rosidl generated for the ROS 2 Jazzy wheels (`.venv-ros/share/<pkg>/msg/<Type>.json`) and
//! for the suite's own interface package built by scripts/build_ros_msgs.sh — for every
//! message type the suite publishes, subscribes or records whose package is available there.

use std::path::PathBuf;

use hsr_handover_msgs::{type_hash::rihs01, RosMessage};
use hsr_handover_tests::{ros_msgs_prefix, ros_venv};

fn share_dirs() -> Vec<PathBuf> {
    vec![ros_venv().join("share"), ros_msgs_prefix().join("share")]
}

/// rosidl's hash of `type_name` (`pkg/msg/Type`), if its package is installed.
fn rosidl_hash(type_name: &str) -> Option<String> {
    let mut parts = type_name.split('/');
    let (pkg, kind, ty) = (parts.next()?, parts.next()?, parts.next()?);
    let file = share_dirs()
        .into_iter()
        .map(|d| d.join(pkg).join(kind).join(format!("{ty}.json")))
        .find(|f| f.exists())?;
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).ok()?).ok()?;
    json["type_hashes"]
        .as_array()?
        .iter()
        .find(|h| h["type_name"] == type_name)?["hash_string"]
        .as_str()
        .map(str::to_string)
}

fn ours<T: RosMessage>() -> (&'static str, String) {
    (
        T::TYPE_NAME,
        rihs01::<T>().unwrap_or_else(|e| panic!("{}: {e}", T::TYPE_NAME)),
    )
}

#[test]
fn computed_type_hashes_equal_rosidls() {
    use hsr_handover_msgs as m;
    assert!(
        share_dirs()[0].join("std_msgs").exists(),
        "{} missing: run scripts/test.sh (it installs the ROS 2 Jazzy wheels)",
        share_dirs()[0].display()
    );
    let types = [
        ours::<m::builtin_interfaces::Time>(),
        ours::<m::std_msgs::Header>(),
        ours::<m::std_msgs::String>(),
        ours::<m::geometry_msgs::Point>(),
        ours::<m::geometry_msgs::PoseStamped>(),
        ours::<m::geometry_msgs::WrenchStamped>(),
        ours::<m::geometry_msgs::Twist>(),
        ours::<m::geometry_msgs::TransformStamped>(),
        ours::<m::sensor_msgs::JointState>(),
        ours::<m::sensor_msgs::LaserScan>(),
        ours::<m::nav_msgs::Odometry>(),
        ours::<m::trajectory_msgs::JointTrajectory>(),
        ours::<m::rosgraph_msgs::Clock>(),
        ours::<m::action_msgs::GoalStatusArray>(),
        ours::<m::hsr_handover_msgs::ReceiverContext>(),
        ours::<m::hsr_handover_msgs::HandoverPlan>(),
        ours::<m::hsr_handover_msgs::HandoverTask>(),
        ours::<m::hsr_handover_msgs::HandoverEpisode>(),
        ours::<m::hsr_handover_msgs::HandoverRating>(),
        ours::<m::hsr_handover_msgs::ExecutionStatus>(),
        // ROS4HRI's and tf2_msgs' (no wheels), built by rosidl from tests/ros_pkgs
        ours::<m::hri_msgs::IdsList>(),
        ours::<m::hri_msgs::BodyPosture>(),
        ours::<m::tf2_msgs::TFMessage>(),
        // no Jazzy wheels of vision_msgs and control_msgs: computed (their .msg texts
        // parse), not compared
        ours::<m::vision_msgs::Detection3DArray>(),
        ours::<m::vision_msgs::Detection2DArray>(),
        ours::<m::control_msgs::JointTrajectoryControllerState>(),
        ours::<m::visualization_msgs::MarkerArray>(),
    ];
    let mut compared = Vec::new();
    let mut mismatched = Vec::new();
    for (name, hash) in &types {
        match rosidl_hash(name) {
            Some(h) if &h == hash => compared.push(*name),
            Some(h) => mismatched.push(format!("{name}: ours {hash}, rosidl {h}")),
            None => {}
        }
    }
    assert!(mismatched.is_empty(), "{mismatched:#?}");
    for must in [
        "sensor_msgs/msg/JointState",
        "sensor_msgs/msg/LaserScan",
        "trajectory_msgs/msg/JointTrajectory",
        "nav_msgs/msg/Odometry",
        "rosgraph_msgs/msg/Clock",
        "hsr_handover_msgs/msg/HandoverPlan",
        "geometry_msgs/msg/TransformStamped",
        "hri_msgs/msg/IdsList",
        "hri_msgs/msg/BodyPosture",
        "tf2_msgs/msg/TFMessage",
    ] {
        assert!(
            compared.contains(&must),
            "{must} not compared: {compared:?}"
        );
    }
    println!(
        "{} of {} type hashes equal rosidl's: {compared:?}",
        compared.len(),
        types.len()
    );
}
