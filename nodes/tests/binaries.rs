//! The node binaries as an operator starts them: `--ros-args` parameters and remaps,
//! `ROS_DOMAIN_ID` and `ROS_LOCALHOST_ONLY` from the environment; params files in `params/`
//! are valid for their nodes and say what the defaults are.

use std::{pin::pin, process::Command};

use futures::StreamExt;
use hsr_handover_msgs::sensor_msgs::JointState;
use hsr_handover_nodes::ros::{params::NoParams, qos, DdsOptions, RosArgs, RosNode};

struct Child(std::process::Child);
impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fake_hsr_binary_honours_domain_remaps_and_parameters() {
    let domain = 171;
    let _child = Child(
        Command::new(env!("CARGO_BIN_EXE_fake_hsr"))
            .args([
                "--ros-args",
                "-p",
                "rate_hz:=50.0",
                "-p",
                "initial_pose.arm_lift_joint:=0.3",
                "-r",
                "/joint_states:=/test/joint_states",
            ])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .spawn()
            .expect("fake_hsr starts"),
    );
    let (mut node, _): (RosNode, NoParams) = RosNode::start(
        "binary_test",
        &RosArgs::default(),
        &DdsOptions::loopback(domain),
    )
    .unwrap();
    let sub = node
        .subscription::<JointState>("/test/joint_states", qos::reliable(10))
        .unwrap();
    let mut s = pin!(sub.async_stream());
    let (js, _) = tokio::time::timeout(std::time::Duration::from_secs(20), s.next())
        .await
        .expect("joint states on the remapped topic")
        .unwrap()
        .unwrap();
    for n in [
        "arm_lift_joint",
        "arm_flex_joint",
        "arm_roll_joint",
        "wrist_flex_joint",
        "wrist_roll_joint",
        "head_pan_joint",
        "head_tilt_joint",
    ] {
        assert!(js.position_of(n).is_some(), "{n} in {:?}", js.name);
    }
    assert!(
        (js.position_of("arm_lift_joint").unwrap() - 0.3).abs() < 1e-9,
        "initial_pose parameter applied"
    );
}

/// `initial_pose` takes hsrb_interface's pose names: `go` from a params file puts the arm
/// there (arm roll −1.57, wrist flex −1.57, head level), an unknown name stops the node with
/// the names it knows.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fake_hsr_starts_in_a_named_pose_and_refuses_an_unknown_one() {
    let out = Command::new(env!("CARGO_BIN_EXE_fake_hsr"))
        .args(["--ros-args", "-p", "initial_pose:=home"])
        .env("ROS_DOMAIN_ID", "176")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("initial_pose") && err.contains("carry, go, neutral"),
        "{err}"
    );

    let dir = std::env::temp_dir().join(format!("hsr_named_pose_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fake_hsr.yaml");
    std::fs::write(
        &file,
        "fake_hsr:\n  ros__parameters:\n    initial_pose: go\n",
    )
    .unwrap();
    let domain = 177;
    let _child = Child(
        Command::new(env!("CARGO_BIN_EXE_fake_hsr"))
            .args(["--ros-args", "--params-file"])
            .arg(&file)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .spawn()
            .expect("fake_hsr starts"),
    );
    let (mut node, _): (RosNode, NoParams) = RosNode::start(
        "binary_test",
        &RosArgs::default(),
        &DdsOptions::loopback(domain),
    )
    .unwrap();
    let sub = node
        .subscription::<JointState>("/joint_states", qos::reliable(10))
        .unwrap();
    let mut s = pin!(sub.async_stream());
    let (js, _) = tokio::time::timeout(std::time::Duration::from_secs(20), s.next())
        .await
        .expect("joint states")
        .unwrap()
        .unwrap();
    for (n, want) in [
        ("arm_lift_joint", 0.0),
        ("arm_flex_joint", 0.0),
        ("arm_roll_joint", -1.57),
        ("wrist_flex_joint", -1.57),
        ("wrist_roll_joint", 0.0),
        ("head_tilt_joint", 0.0),
    ] {
        let got = js.position_of(n).unwrap();
        assert!((got - want).abs() < 1e-9, "{n} = {got}, go has {want}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_parameter_stops_the_node_with_its_name() {
    let out = Command::new(env!("CARGO_BIN_EXE_dmp_executor"))
        .args(["--ros-args", "-p", "ee_sped_limit:=0.1"])
        .env("ROS_DOMAIN_ID", "172")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ee_sped_limit"), "{err}");
}

fn defaults_match<P: serde::Serialize + serde::de::DeserializeOwned + Default>(
    file: &str,
    node: &str,
) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../params")
        .join(file);
    let args = RosArgs::parse([
        "--ros-args".to_string(),
        "--params-file".into(),
        path.display().to_string(),
    ])
    .unwrap();
    let loaded: P = hsr_handover_nodes::ros::params::load(&args, &format!("/{node}"), node)
        .unwrap_or_else(|e| panic!("{file}: {e}"));
    assert_eq!(
        serde_yaml::to_value(&loaded).unwrap(),
        serde_yaml::to_value(P::default()).unwrap(),
        "{file} documents the defaults"
    );
}

#[test]
fn params_files_are_valid_and_show_the_defaults() {
    use hsr_handover_nodes::*;
    defaults_match::<fake_hsr::Params>("fake_hsr.yaml", fake_hsr::NAME);
    defaults_match::<context_estimator::Params>("context_estimator.yaml", context_estimator::NAME);
    defaults_match::<handover_policy::Params>("handover_policy.yaml", handover_policy::NAME);
    defaults_match::<dmp_executor::Params>("dmp_executor.yaml", dmp_executor::NAME);
}

/// `(rt_priority, policy)` of every thread of process `pid` (`/proc/<pid>/task/*/stat`
/// fields 40 and 41; policy 1 = SCHED_FIFO, 0 = SCHED_OTHER).
fn thread_scheduling(pid: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for t in std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .flatten()
    {
        let Ok(stat) = std::fs::read_to_string(t.path().join("stat")) else {
            continue;
        };
        // after the command name in parentheses the fields start at 3 (state)
        let rest = &stat[stat.rfind(')').unwrap() + 1..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        out.push((f[40 - 3].parse().unwrap(), f[41 - 3].parse().unwrap()));
    }
    out
}

#[test]
fn thread_priority_puts_every_thread_of_the_node_under_sched_fifo_or_says_why_not() {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(env!("CARGO_BIN_EXE_fake_hsr"))
        .args(["--ros-args", "-p", "thread_priority:=20"])
        .env("ROS_DOMAIN_ID", "190")
        .env("ROS_LOCALHOST_ONLY", "1")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("fake_hsr starts");
    let pid = child.id();
    let stderr = child.stderr.take().unwrap();
    let child = Child(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if line.contains("SCHED_FIFO") {
                let _ = tx.send(line);
            }
        }
    });
    let line = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("the node reports its scheduling");
    // let the node start its controller threads
    std::thread::sleep(std::time::Duration::from_millis(500));
    let threads = thread_scheduling(pid);
    assert!(threads.len() > 2, "{threads:?}");
    if line.contains("[INFO]") {
        assert!(line.contains("SCHED_FIFO priority 20 on all"), "{line}");
        // every thread, also those DDS started after the switch
        assert!(
            threads
                .iter()
                .all(|&(prio, policy)| prio == 20 && policy == 1),
            "{threads:?}"
        );
    } else {
        // without CAP_SYS_NICE: the reason, and the node runs on the normal scheduler
        assert!(
            line.contains("[WARN]") && line.contains("CAP_SYS_NICE"),
            "{line}"
        );
        assert!(
            threads.iter().all(|&(_, policy)| policy == 0),
            "{threads:?}"
        );
    }
    drop(child);
    // A priority outside SCHED_FIFO's range stops the node before it starts.
    let out = Command::new(env!("CARGO_BIN_EXE_dmp_executor"))
        .args(["--ros-args", "-p", "thread_priority:=100"])
        .env("ROS_DOMAIN_ID", "190")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("thread_priority") && err.contains("1..=99"),
        "{err}"
    );
}
