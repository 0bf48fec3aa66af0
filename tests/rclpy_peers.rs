//! The suite's nodes against a real ROS 2 peer: rclpy (Jazzy, Fast DDS, from the PyPI
//! wheels `scripts/test.sh` installs), each test on its own loopback-only domain. The Python
//! side (`tests/python/ros2_peer.py`) does what `ros2 node list`, `ros2 topic echo` and
//! `ros2 param list/describe/get/set` do and checks the answers.

use hsr_handover_msgs::hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R};
use hsr_handover_nodes::{
    context_estimator, dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, RosArgs, RosNode},
    DdsOptions,
};
use hsr_handover_tests::{
    perceive_training_receiver, private_domain, rclpy, repo, ros_args, ros_msgs_prefix, Operator,
};

/// Starts the named nodes in this process, each on its own participant.
fn start(nodes: &[&str], dds: &DdsOptions) {
    start_with(nodes, dds, &[]);
}

/// [`start`] with the same `-p` parameters for every node.
fn start_with(nodes: &[&str], dds: &DdsOptions, params: &[&str]) {
    for n in nodes {
        let dds = dds.clone();
        let args = ros_args(params);
        match *n {
            "fake_hsr" => drop(tokio::spawn(async move {
                fake_hsr::run(args, dds.clone()).await
            })),
            "dmp_executor" => drop(tokio::spawn(async move {
                dmp_executor::run(args, dds.clone()).await
            })),
            "context_estimator" => drop(tokio::spawn(async move {
                context_estimator::run(args, dds.clone()).await
            })),
            "handover_policy" => drop(tokio::spawn(async move {
                handover_policy::run(args, dds.clone()).await
            })),
            other => panic!("no node {other}"),
        }
    }
}

/// The four nodes for a REP 155 detector: the estimator on `input:=ros4hri`, the fake
/// HSR's receiver (who takes the object) where the stand-in's body is.
fn start_ros4hri_suite(dds: &DdsOptions) {
    start(&["dmp_executor", "handover_policy"], dds);
    start_with(&["context_estimator"], dds, &["input:=ros4hri"]);
    start_with(
        &["fake_hsr"],
        dds,
        &[
            "receiver.position:=[1.0, 0.078]",
            "receiver.behaviour:=takes",
        ],
    );
}

/// `ros2_peer.py CHECK ARGS` on the domain.
fn peer_command(dds: &DdsOptions, check: &[&str]) -> std::process::Command {
    rclpy(dds, "tests/python/ros2_peer.py", check)
}

/// Runs `ros2_peer.py CHECK ARGS` on the domain; panics with its output unless it passes.
async fn peer(dds: &DdsOptions, check: &[&str]) -> String {
    let mut cmd = peer_command(dds, check);
    let out = tokio::task::spawn_blocking(move || cmd.output())
        .await
        .expect("the peer ran")
        .expect("the rclpy interpreter starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "rclpy peer {check:?} failed:\n{text}");
    println!("{text}");
    text
}

/// `ros2 node list` / `ros2 topic list -t` / `ros2 topic echo /joint_states`: the four nodes
/// are in the graph with their parameter services, every topic has one type (no `/clock`
/// typed `builtin_interfaces/msg/Time`), and joint states reach default and sensor-data QoS
/// subscribers.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rclpy_sees_the_nodes_topics_and_joint_states() {
    let dds = private_domain(50);
    let nodes = [
        "fake_hsr",
        "dmp_executor",
        "context_estimator",
        "handover_policy",
    ];
    start(&nodes, &dds);
    let mut check = vec!["graph"];
    check.extend(nodes);
    peer(&dds, &check).await;
    peer(&dds, &["echo"]).await;
}

/// `ros2 param`: a live parameter takes effect (fake_hsr `rate_hz` 100 -> 50 halves the
/// measured `/joint_states` rate) and is reported on `/parameter_events`; out-of-range,
/// mistyped, read-only, unknown values and `use_sim_time` are refused with their reasons and
/// change nothing; the executor refuses what its start-up check refuses.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rclpy_parameters_tell_the_truth() {
    let dds = private_domain(51);
    start(&["fake_hsr", "dmp_executor"], &dds);
    let out = peer(&dds, &["params"]).await;
    assert!(out.contains("refused sets changed nothing"), "{out}");
}

/// `use_sim_time`: a node follows a real `/clock` publisher (rclpy, `rosgraph_msgs/msg/Clock`
/// as `ros2 bag play --clock` and simulators publish it): the fake HSR's joint states are
/// stamped on the simulated time, `/clock` has that one type, and the parameter reads true.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rclpy_clock_drives_a_node_on_simulated_time() {
    let dds = private_domain(52);
    start_with(&["fake_hsr"], &dds, &["use_sim_time:=true"]);
    peer(&dds, &["clock"]).await;
}

/// The HSR played by an rclpy node (joint states, odometry, wrist wrench; it follows the
/// trajectories it gets): a whole goal — approach, present, nobody pulls, retreat — ends
/// NOT_TAKEN, and every arm, base and gripper trajectory the executor sent was one a real
/// joint_trajectory_controller accepts (known joints, times forward, positions and
/// velocities within the URDF's limits).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_rclpy_hsr_gets_valid_commands_through_a_whole_goal() {
    use std::process::Stdio;
    let dds = private_domain(53);
    // the stand-in's wrench is zero: an object of no weight (nothing to baseline away)
    start_with(&["dmp_executor"], &dds, &["object_mass:=0.0"]);
    start(&["handover_policy"], &dds);
    let urdf = repo("urdf/hsrb.urdf").display().to_string();
    let mut hsr = peer_command(&dds, &["hsr", &urdf])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the rclpy HSR starts");
    let (mut h, _): (RosNode, NoParams) =
        RosNode::start("rclpy_hsr_operator", &RosArgs::default(), &dds).unwrap();
    let operator = Operator::new(&mut h);
    let perception = perceive_training_receiver(&mut h);
    let result = operator
        .result_once_ready(
            ExecuteHandoverGoal {
                pull_timeout: 1.0,
                ..Default::default()
            },
            120.0,
        )
        .await;
    perception.abort();
    drop(hsr.stdin.take());
    let out = tokio::task::spawn_blocking(move || hsr.wait_with_output())
        .await
        .unwrap()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert_eq!(
        result.outcome,
        R::NOT_TAKEN,
        "{}: {}\n{text}",
        R::outcome_name(result.outcome),
        result.reason
    );
    assert!(
        out.status.success(),
        "the rclpy HSR found invalid commands:\n{text}"
    );
}

/// `ros2 action send_goal /handover/execute` from rclpy, with `hsr_handover_msgs` built from
/// `msgs/hsr_handover_msgs` by the real rosidl generators: the goal is accepted, feedback goes
/// approaching -> presenting -> releasing -> retracting, the result is HANDED_OVER, and
/// `/handover/plan` decodes in rclpy (what `ros2 topic echo` needs).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rclpy_runs_a_handover_through_the_action_with_the_built_interface_package() {
    assert!(
        ros_msgs_prefix()
            .join("share/hsr_handover_msgs/package.xml")
            .exists(),
        "{} missing: run scripts/test.sh (it builds msgs/hsr_handover_msgs with rosidl)",
        ros_msgs_prefix().display()
    );
    let dds = private_domain(54);
    start(&["dmp_executor", "handover_policy"], &dds);
    start_with(
        &["fake_hsr"],
        &dds,
        &[
            "receiver.position:=[1.0, 0.078]",
            "receiver.behaviour:=takes",
        ],
    );
    let (mut h, _): (RosNode, NoParams) =
        RosNode::start("rclpy_action_perception", &RosArgs::default(), &dds).unwrap();
    let perception = perceive_training_receiver(&mut h);
    let out = peer(&dds, &["action"]).await;
    perception.abort();
    assert!(out.contains("HANDED_OVER"), "{out}");
}

/// A stand-in for `hri_fullbody` (rclpy, REP 155: `/humans/bodies/tracked`, per-body
/// `posture` topics, `body_<id>` / `head_<id>` frames on `/tf` in `odom`, with
/// `hri_msgs` and `tf2_msgs` built by rosidl from `tests/ros_pkgs`) drives the suite to a
/// completed hand-over: the context estimator on `input: ros4hri` follows the bodies as
/// they appear, picks the nearest (a 1.2 m child), places it through the fake HSR's TF tree,
/// measures their stature from the head frame, the policy plans at the child's height
/// (0.588 of stature, not the adult's 1.0 m), and the goal sent from rclpy ends HANDED_OVER.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_rclpy_ros4hri_detector_drives_a_handover() {
    assert!(
        ros_msgs_prefix()
            .join("share/hri_msgs/package.xml")
            .exists(),
        "{} missing: run scripts/test.sh (it builds tests/ros_pkgs/hri_msgs with rosidl)",
        ros_msgs_prefix().display()
    );
    let dds = private_domain(55);
    start_ros4hri_suite(&dds);
    let out = peer(&dds, &["hri", "1.0", "0.078"]).await;
    assert!(out.contains("receiver context from REP 155"), "{out}");
    assert!(out.contains("HANDED_OVER"), "{out}");
}

/// The same child holds out their right hand 0.35 m toward the robot (`r_wrist_<id>` on
/// `/tf`): the estimator sees the reach, the context carries the hand, the policy node
/// meets it instead of its own point, and the object is presented within 5 cm of the
/// wrist frame and taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_rclpy_ros4hri_receiver_reaching_out_is_met_at_their_hand() {
    let dds = private_domain(58);
    start_ros4hri_suite(&dds);
    let out = peer(&dds, &["hri", "1.0", "0.078", "0.35"]).await;
    assert!(out.contains("met at the hand held out"), "{out}");
    assert!(out.contains("HANDED_OVER"), "{out}");
}
