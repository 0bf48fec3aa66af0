//! Helpers shared by the integration tests: private loopback DDS domains and waiting.

use std::{future::Future, time::Duration};

/// A DDS domain only this test uses (tests run in parallel in one process; each picks its
/// own id, and every participant is restricted to the loopback interface). Also starts the
/// binary's [hang watchdog](start_hang_watchdog).
pub fn private_domain(offset: u16) -> hsr_handover_nodes::DdsOptions {
    start_hang_watchdog();
    // 120..=170 is outside the range `handover demo` picks by default (60..99).
    hsr_handover_nodes::DdsOptions::loopback(120 + offset)
}

/// Exit status of a test binary the watchdog stopped.
pub const HANG_EXIT: i32 = 86;

/// Turns a hung DDS test binary into a quick failure with evidence: if the process still
/// runs `HSR_TEST_HANG_SECS` (default 600 s, four times the slowest binary's run: the DDS
/// tests of `tests/over_dds.rs`, 145 s on an idle 2-core VM) after
/// its first DDS test started, the stacks of all its threads (gdb, when installed) go to
/// stderr and to `$HSR_HANG_REPORTS/<binary>-<pid>.txt`, and it exits with [`HANG_EXIT`].
/// `scripts/test.sh` shows the reports and runs the suite once more.
///
/// Not in benchmarks (`cargo bench` passes `--bench`; a long bench run is no hang), nor
/// with `HSR_TEST_HANG_SECS=0`.
pub fn start_hang_watchdog() {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        if std::env::args().any(|a| a == "--bench") {
            return;
        }
        let limit = match std::env::var("HSR_TEST_HANG_SECS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
        {
            Some(0.0) => return,
            Some(v) if v.is_finite() && v > 0.0 => v,
            _ => 600.0,
        };
        let spawned = std::thread::Builder::new()
            .name("hang-watchdog".into())
            .spawn(move || {
                std::thread::sleep(Duration::from_secs_f64(limit));
                report_hang(limit);
                std::process::exit(HANG_EXIT);
            });
        if let Err(e) = spawned {
            eprintln!("[watchdog] not started: {e}");
        }
    });
}

fn report_hang(limit: f64) {
    let pid = std::process::id();
    let exe = std::env::current_exe()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "test".into());
    let mut text = format!(
        "[watchdog] {exe} (pid {pid}) still runs {limit} s after its first DDS test started: it hangs.\n"
    );
    let dir = std::env::var_os("HSR_HANG_REPORTS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("hsr-hang-reports"));
    let _ = std::fs::create_dir_all(&dir);
    // gdb writes to a file, not a pipe: it stops this process (this thread too), so a
    // pipe this thread reads would fill up and block it
    let stacks = dir.join(format!("{exe}-{pid}.gdb"));
    let ran = std::fs::File::create(&stacks).and_then(|f| {
        std::process::Command::new("gdb")
            .args([
                "-p",
                &pid.to_string(),
                "-batch",
                "-ex",
                "thread apply all bt",
            ])
            .stdin(std::process::Stdio::null())
            .stdout(f)
            .stderr(std::process::Stdio::null())
            .status()
    });
    match ran {
        Ok(_) => {
            text.push_str("[watchdog] the stacks of its threads (gdb):\n");
            text.push_str(&std::fs::read_to_string(&stacks).unwrap_or_default());
        }
        Err(e) => text.push_str(&format!("[watchdog] no stacks: gdb did not run ({e})\n")),
    }
    let _ = std::fs::remove_file(&stacks);
    // straight to the process's stderr (eprintln! would go to the test's captured output,
    // which is lost when the process exits)
    use std::io::Write;
    let _ = std::io::stderr().write_all(text.as_bytes());
    let _ = std::fs::write(dir.join(format!("{exe}-{pid}.txt")), text);
}

/// Awaits `f` for at most `secs`, panicking with `what` on timeout.
pub async fn within<T>(secs: f64, what: &str, f: impl Future<Output = T>) -> T {
    match tokio::time::timeout(Duration::from_secs_f64(secs), f).await {
        Ok(v) => v,
        Err(_) => panic!("timed out after {secs} s waiting for {what}"),
    }
}

/// Median and 99th percentile of latency samples (the benches' summary line).
pub fn median_and_p99(mut v: Vec<f64>) -> (f64, f64) {
    assert!(!v.is_empty(), "no latency samples");
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[(v.len() * 99 / 100).min(v.len() - 1)])
}

/// Path in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

/// A plan with no shape (two zero weights per dimension) to `goal` for a standing receiver:
/// the executor's input in tests that are about the executor, not the policy.
/// The training receiver (spec §2): standing at (1.0, 0.078) m in base_footprint.
pub fn training_receiver() -> hsr_handover_msgs::hsr_handover_msgs::ReceiverContext {
    use hsr_handover_msgs::{geometry_msgs::Point, hsr_handover_msgs::ReceiverContext};
    ReceiverContext {
        posture: ReceiverContext::POSTURE_STANDING,
        confidence: 1.0,
        receiver_position: Point {
            x: 1.0,
            y: 0.078,
            z: 0.9,
        },
        ..Default::default()
    }
}

/// Perception seeing [`training_receiver`]: publishes it on `/handover/receiver_context` at
/// 10 Hz, stamped now, until the task is aborted.
pub fn perceive_training_receiver(
    node: &mut hsr_handover_nodes::ros::RosNode,
) -> tokio::task::JoinHandle<()> {
    use hsr_handover_msgs::{hsr_handover_msgs::ReceiverContext, std_msgs::Header};
    let contexts = node
        .publisher::<ReceiverContext>(
            "/handover/receiver_context",
            hsr_handover_nodes::ros::qos::reliable(10),
        )
        .expect("a context publisher");
    tokio::spawn(async move {
        loop {
            let _ = contexts.publish(ReceiverContext {
                header: Header::new("base_footprint", hsr_handover_nodes::convert::stamp_now()),
                ..training_receiver()
            });
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
}

pub fn straight_plan(
    goal: [f64; 3],
    tau: f64,
    stamp: hsr_handover_msgs::builtin_interfaces::Time,
) -> hsr_handover_msgs::hsr_handover_msgs::HandoverPlan {
    use hsr_handover_msgs::{
        geometry_msgs::Point, hsr_handover_msgs::HandoverPlan, std_msgs::Header,
    };
    HandoverPlan {
        header: Header::new("base_footprint", stamp),
        // for speed and separation monitoring
        context: training_receiver(),
        goal: Point {
            x: goal[0],
            y: goal[1],
            z: goal[2],
        },
        tau,
        num_dims: 3,
        num_basis: 2,
        weights: vec![0.0; 6],
        alpha_z: 25.0,
        beta_z: 6.25,
        alpha_x: 4.6,
        basis_overlap: 0.5,
        alpha_g: 12.5,
        ..Default::default()
    }
}

/// Everything received on a subscription, with the wall time of arrival.
pub type Log<T> = std::sync::Arc<std::sync::Mutex<Vec<(f64, T)>>>;

/// Collects everything a subscription receives into a [`Log`].
pub fn collect<T>(sub: ros2_client::Subscription<T>) -> Log<T>
where
    T: serde::de::DeserializeOwned + Send + Sync + 'static,
{
    use futures::StreamExt;
    let log: Log<T> = Default::default();
    let out = log.clone();
    tokio::spawn(async move {
        let mut s = std::pin::pin!(sub.async_stream());
        while let Some(m) = s.next().await {
            if let Ok((m, _)) = m {
                out.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((hsr_handover_nodes::convert::now_secs(), m));
            }
        }
    });
    log
}

/// What the robot does, as a test sees it: joint states, arm and gripper commands, and the
/// fake HSR's object state.
pub struct RobotLogs {
    pub states: Log<hsr_handover_msgs::sensor_msgs::JointState>,
    pub arm: Log<hsr_handover_msgs::trajectory_msgs::JointTrajectory>,
    pub gripper: Log<hsr_handover_msgs::trajectory_msgs::JointTrajectory>,
    pub object: Log<hsr_handover_msgs::std_msgs::String>,
}

impl RobotLogs {
    /// Subscribes `node` to `/joint_states`, the arm's and the gripper's `joint_trajectory`
    /// and `/fake_hsr/object_state`.
    pub fn new(node: &mut hsr_handover_nodes::ros::RosNode) -> RobotLogs {
        use hsr_handover_nodes::ros::qos;
        RobotLogs {
            states: collect(
                node.subscription("/joint_states", qos::reliable(10))
                    .expect("a subscription"),
            ),
            arm: collect(
                node.subscription(
                    "/arm_trajectory_controller/joint_trajectory",
                    qos::reliable(10),
                )
                .expect("a subscription"),
            ),
            gripper: collect(
                node.subscription("/gripper_controller/joint_trajectory", qos::reliable(10))
                    .expect("a subscription"),
            ),
            object: collect(
                node.subscription("/fake_hsr/object_state", qos::latched())
                    .expect("a subscription"),
            ),
        }
    }
}

/// Polls `f` every 10 ms for at most `secs`, panicking with `what` on timeout.
pub async fn wait_for(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = std::time::Instant::now();
    while !f() {
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "timed out after {secs} s waiting for {what}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// `name:=value` parameters, and `-r from:=to` for items starting with `-r `.
pub fn ros_args(params: &[&str]) -> hsr_handover_nodes::RosArgs {
    let mut a = vec!["--ros-args".to_string()];
    for p in params {
        match p.strip_prefix("-r ") {
            Some(_) => a.push("-r".into()),
            None => a.push("-p".into()),
        }
        a.push(p.trim_start_matches("-r ").to_string());
    }
    hsr_handover_nodes::RosArgs::parse(a).expect("test ros args parse")
}

/// An operator: the hand-over action's client and the task the executor announces.
pub struct Operator {
    pub client: std::sync::Arc<hsr_handover_nodes::handover_client::HandoverClient>,
    pub tasks: Log<hsr_handover_msgs::hsr_handover_msgs::HandoverTask>,
    sent_at: std::sync::Mutex<f64>,
}

/// A goal's outcome, awaited later.
pub type GoalHandle = tokio::task::JoinHandle<
    Result<
        hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult,
        hsr_handover_nodes::handover_client::ClientError,
    >,
>;

impl Operator {
    pub fn new(node: &mut hsr_handover_nodes::ros::RosNode) -> Operator {
        use hsr_handover_nodes::ros::qos;
        Operator {
            client: std::sync::Arc::new(
                hsr_handover_nodes::handover_client::HandoverClient::new(
                    node,
                    "/handover/execute",
                    ros2_client::ServiceMapping::Enhanced,
                )
                .expect("an action client"),
            ),
            tasks: collect(
                node.subscription("/handover/task", qos::latched())
                    .expect("a task subscription"),
            ),
            sent_at: std::sync::Mutex::new(0.0),
        }
    }

    /// Sends `goal`; the result comes from the returned handle.
    pub fn send(
        &self,
        goal: hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverGoal,
    ) -> GoalHandle {
        *self.sent_at.lock().unwrap_or_else(|e| e.into_inner()) =
            hsr_handover_nodes::convert::now_secs();
        let c = self.client.clone();
        tokio::spawn(async move {
            c.execute(
                goal,
                |_| {},
                Duration::from_secs(20),
                Duration::from_secs(180),
            )
            .await
        })
    }

    /// Sends `goal` and awaits its result (for at most `secs`), sending it again every 0.5 s
    /// for up to 20 s while the executor refuses it for want of a joint state. A robot that has
    /// just joined the graph is matched by the executor's reader only when the robot's writer
    /// next announces itself (up to a heartbeat period, 3 s with Fast DDS), so a fixed wait
    /// is a race; an operator who gets that refusal simply asks again.
    pub async fn result_once_ready(
        &self,
        goal: hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverGoal,
        secs: f64,
    ) -> hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult {
        use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult as R;
        let t0 = std::time::Instant::now();
        loop {
            let r = result_of(self.send(goal.clone()), secs).await;
            let not_ready = r.outcome == R::REFUSED
                && r.reason
                    .contains(hsr_handover::handover::task::NO_JOINT_STATE);
            if !not_ready || t0.elapsed() > Duration::from_secs(20) {
                return r;
            }
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
    }

    /// The id of the task that became active after the last [`Operator::send`] (waits).
    pub async fn task_id(&self) -> String {
        let since = *self.sent_at.lock().unwrap_or_else(|e| e.into_inner());
        let mut id = String::new();
        wait_for(20.0, "a new active hand-over task", || {
            let t = self.tasks.lock().unwrap_or_else(|e| e.into_inner());
            match t.iter().rev().find(|(at, t)| *at >= since && t.active) {
                Some((_, t)) => {
                    id = t.task_id.clone();
                    true
                }
                None => false,
            }
        })
        .await;
        id
    }
}

/// The result of a goal (panics on a client error or after `secs`).
pub async fn result_of(
    h: GoalHandle,
    secs: f64,
) -> hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult {
    match tokio::time::timeout(Duration::from_secs_f64(secs), h).await {
        Ok(Ok(Ok(r))) => r,
        Ok(Ok(Err(e))) => panic!("the goal failed: {e}"),
        Ok(Err(e)) => panic!("the goal task: {e}"),
        Err(_) => panic!("no result within {secs} s"),
    }
}

/// The venv scripts/test.sh makes for the ROS 2 Jazzy wheels (rclpy): the parent of
/// `HSR_ROS_PYTHON`'s `bin/`, or `.venv-ros` in the repository.
pub fn ros_venv() -> std::path::PathBuf {
    std::env::var_os("HSR_ROS_PYTHON")
        .map(std::path::PathBuf::from)
        .and_then(|p| {
            p.parent()
                .and_then(|b| b.parent())
                .map(std::path::PathBuf::from)
        })
        .unwrap_or_else(|| repo(".venv-ros"))
}

/// Where scripts/test.sh installs `msgs/hsr_handover_msgs` built by rosidl.
pub fn ros_msgs_prefix() -> std::path::PathBuf {
    ros_venv().join("ws/hsr_handover_msgs")
}

/// `python SCRIPT ARGS` in the rclpy venv on `dds`'s domain, loopback only, with the
/// suite's rosidl-built interface package importable.
pub fn rclpy(
    dds: &hsr_handover_nodes::DdsOptions,
    script: &str,
    args: &[&str],
) -> std::process::Command {
    let py = ros_venv().join("bin/python");
    assert!(
        py.exists(),
        "{} missing: run scripts/test.sh (it installs rclpy, ROS 2 Jazzy, into .venv-ros)",
        py.display()
    );
    let mut cmd = std::process::Command::new(&py);
    cmd.arg(repo(script))
        .args(args)
        .env("ROS_DOMAIN_ID", dds.domain_id.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        // rcl warns about the deprecated variable; the range above is the Jazzy way
        .env_remove("ROS_LOCALHOST_ONLY")
        // the wheels' bootstrapper sets these for its own interpreter
        .env_remove("_ROS_WHEELS_BOOTSTRAP_COMPLETE")
        .env_remove("LD_LIBRARY_PATH");
    let msgs = ros_msgs_prefix();
    if let Some(site) = std::fs::read_dir(msgs.join("lib"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path().join("site-packages"))
        .find(|p| p.exists())
    {
        cmd.env("PYTHONPATH", site)
            .env("LD_LIBRARY_PATH", msgs.join("lib"));
    }
    cmd
}
