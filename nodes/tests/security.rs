//! ROS 2 security (SROS2) as an operator sets it up: a keystore with an enclave per node
//! (`scripts/sros2_keystore.sh suite`, the layout `ros2 security` writes), the node binaries
//! started with `ROS_SECURITY_ENABLE=true`, `ROS_SECURITY_STRATEGY=Enforce`,
//! `ROS_SECURITY_KEYSTORE` and `--ros-args --enclave`. The secured suite (fake HSR, executor,
//! policy; the test is the operator and perception) hands the object over; a participant without credentials neither commands the arm nor reads the plan or
//! the joint states; an authenticated operator whose permissions deny the arm and plan
//! topics cannot publish on them.

use std::{
    path::{Path, PathBuf},
    process::{Command, Stdio},
    time::Duration,
};

use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R, HandoverPlan},
    sensor_msgs::JointState,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use hsr_handover_nodes::ros::{
    params::NoParams, qos, DdsOptions, RosArgs, RosNode, Security, SessionError,
};
use hsr_handover_tests::{
    collect, perceive_training_receiver, private_domain, result_of, wait_for, Log, Operator,
};

struct Node(std::process::Child, PathBuf);
impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}
impl Node {
    fn log(&self) -> String {
        std::fs::read_to_string(&self.1).unwrap_or_default()
    }
}

fn keystore() -> PathBuf {
    let ks = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sros2-keystore");
    let _ = std::fs::remove_dir_all(&ks);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/sros2_keystore.sh");
    let out = Command::new(script)
        .args(["suite", ks.to_str().unwrap()])
        .output()
        .expect("scripts/sros2_keystore.sh runs");
    assert!(
        out.status.success(),
        "keystore: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    ks
}

/// A node binary, secured as `enclave`.
fn secured(exe: &str, dds: &DdsOptions, enclave: &str, params: &[&str]) -> Node {
    let ks = &dds.security.as_ref().unwrap().keystore;
    let mut args = vec!["--ros-args".to_string(), "--enclave".into(), enclave.into()];
    for p in params {
        args.push("-p".into());
        args.push(p.to_string());
    }
    let log = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "security-{}.log",
        enclave.rsplit('/').next().unwrap()
    ));
    let child = Command::new(exe)
        .args(&args)
        .env("ROS_DOMAIN_ID", dds.domain_id.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", ks)
        .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .env_remove("ROS_STATIC_PEERS")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("{exe} starts: {e}"));
    Node(child, log)
}

fn test_node(name: &str, dds: &DdsOptions, enclave: Option<&str>) -> RosNode {
    let args = match enclave {
        Some(e) => RosArgs::parse(["--ros-args", "--enclave", e]).unwrap(),
        None => RosArgs::default(),
    };
    let (node, _): (RosNode, NoParams) = RosNode::start(name, &args, dds).unwrap();
    node
}

fn n<T>(log: &Log<T>) -> usize {
    log.lock().unwrap().len()
}

const ARM: &str = "/arm_trajectory_controller/joint_trajectory";
const PLAN: &str = "/handover/plan";

/// What `node` receives of the joint states and the plans.
fn watch(node: &mut RosNode) -> (Log<JointState>, Log<HandoverPlan>) {
    (
        collect(node.subscription("/joint_states", qos::sensor()).unwrap()),
        collect(node.subscription(PLAN, qos::reliable(10)).unwrap()),
    )
}

/// A writer the enclave's permissions must refuse.
fn refused<T>(r: Result<T, SessionError>, topic: &str) {
    match r {
        Ok(_) => panic!("the operator's enclave may publish on {topic}"),
        Err(e) => assert!(e.to_string().contains("security"), "{topic}: {e}"),
    }
}

/// An arm command far from the fake HSR's initial pose.
fn intruder_command() -> JointTrajectory {
    JointTrajectory {
        joint_names: hsr_handover::motion::kinematics::ARM_JOINTS
            .iter()
            .map(|s| s.to_string())
            .collect(),
        points: vec![JointTrajectoryPoint {
            positions: vec![0.6, -1.5, -1.5, -1.5, 1.5],
            time_from_start: hsr_handover_msgs::builtin_interfaces::Duration { sec: 1, nanosec: 0 },
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_suite_runs_secured_and_keeps_others_out() {
    let base = private_domain(66);
    let dds = base.clone().secured(Security::enforce(keystore()));
    let robot = secured(
        env!("CARGO_BIN_EXE_fake_hsr"),
        &dds,
        "/hsr_handover/fake_hsr",
        &[
            "receiver.position:=[1.0, 0.078]",
            "receiver.behaviour:=takes",
        ],
    );
    let exec = secured(
        env!("CARGO_BIN_EXE_dmp_executor"),
        &dds,
        "/hsr_handover/dmp_executor",
        &[],
    );
    let policy = secured(
        env!("CARGO_BIN_EXE_handover_policy"),
        &dds,
        "/hsr_handover/handover_policy",
        &[],
    );
    let logs = |what: &str| format!("{what}\n{}\n{}\n{}", robot.log(), exec.log(), policy.log());

    // the operator, authenticated; its permissions deny the arm and the plan. It plays
    // perception too (the training receiver's context at 10 Hz), and watches.
    let mut observer = test_node("operator", &dds, Some("/hsr_handover/operator"));
    let operator = Operator::new(&mut observer);
    let _perception = perceive_training_receiver(&mut observer);
    let (seen, seen_plans) = watch(&mut observer);
    refused(
        observer.publisher::<JointTrajectory>(ARM, qos::reliable(10)),
        ARM,
    );
    refused(
        observer.publisher::<HandoverPlan>(PLAN, qos::reliable(10)),
        PLAN,
    );
    // no credentials at all, on the same domain
    let mut stranger = test_node("stranger", &base, None);
    let (stranger_states, stranger_plans) = watch(&mut stranger);
    let stranger_arm = stranger
        .publisher::<JointTrajectory>(ARM, qos::reliable(10))
        .unwrap();

    // authentication, then the robot's joint states reach the authenticated observer
    wait_for(60.0, "joint states at the secured observer", || {
        n(&seen) > 20
    })
    .await;
    let still = seen.lock().unwrap().last().unwrap().1.position.clone();
    // the stranger commands the arm for 2 s: nothing moves
    for _ in 0..20 {
        stranger_arm.publish(intruder_command()).unwrap();
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let after = seen.lock().unwrap().last().unwrap().1.position.clone();
    let moved = still
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-6, "the stranger moved the arm by {moved}");

    // the secured hand-over
    let h = operator.send(ExecuteHandoverGoal::default());
    let result = tokio::time::timeout(Duration::from_secs(90), result_of(h, 90.0))
        .await
        .unwrap_or_else(|_| panic!("{}", logs("no result")));
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", logs(&result.reason));
    wait_for(10.0, "the plan at the secured observer", || {
        n(&seen_plans) > 0
    })
    .await;

    // the stranger saw nothing of it
    assert_eq!(n(&stranger_states), 0, "the stranger read the joint states");
    assert_eq!(n(&stranger_plans), 0, "the stranger read the plan");
    drop(stranger);
}

#[test]
fn a_missing_enclave_stops_an_enforced_node_with_where_it_looked() {
    let ks = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sros2-empty-keystore");
    std::fs::create_dir_all(ks.join("enclaves")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fake_hsr"))
        .args(["--ros-args", "--enclave", "/hsr_handover/fake_hsr"])
        .env("ROS_DOMAIN_ID", "187")
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", &ks)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no enclave \"/hsr_handover/fake_hsr\"")
            && err.contains(
                &ks.join("enclaves/hsr_handover/fake_hsr")
                    .display()
                    .to_string()
            ),
        "{err}"
    );
}
