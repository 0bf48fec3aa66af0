//! Faults over DDS with the real node binaries as separate processes: each node of a
//! hand-over is killed with SIGKILL in the middle of one and started again, in both command
//! modes, and the context estimator is flooded with detections. What is measured is printed
//! (`--nocapture`) and summarised in the README's Reliability section:
//!
//! - the executor killed during the approach: how long the arm keeps moving and how far the
//!   hand goes (trajectory mode: to the end of the last trajectory; stream mode: at most one
//!   horizon), that the object is never dropped, and that a restarted executor plans from
//!   the measured state (no jump: the first command starts where the arm is, and no measured
//!   joint velocity is over its URDF limit) and completes the next hand-over;
//! - the policy killed and restarted during a hand-over: the hand-over completes;
//! - the context estimator killed during the approach: RECEIVER_LOST, the object kept;
//!   restarted, the next hand-over completes;
//! - the fake robot (the HSR's driver) killed during the approach: the executor stops the
//!   goal (stale joint states) and the object stays in the gripper; restarted, the next
//!   hand-over completes;
//! - `/joint_states` and person detections over a link that loses, doubles and delays (so
//!   reorders) them: the hand-over completes; the estimator's contexts never go back in time;
//! - detections at 1 kHz (`HSR_FLOOD_SECS`, default 10 s; the long run is 60 s): the
//!   estimator's memory (RSS) does not grow and its contexts stay current.

use std::{
    path::PathBuf,
    process::{Child, Command, Stdio},
    time::Duration,
};

use hsr_handover::motion::kinematics::{whole_body, HsrKinematics, ARM_JOINTS};
use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R, ReceiverContext},
    sensor_msgs::JointState,
    std_msgs::{Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert::{now_secs, stamp_now, stamp_secs},
    ros::{params::NoParams, qos, DdsOptions, RosArgs, RosNode},
};
use hsr_handover_tests::{
    collect, perceive_training_receiver, private_domain, result_of, wait_for, Log, Operator,
    RobotLogs,
};

/// A node binary running as its own process; SIGKILLed when dropped.
struct Proc {
    name: &'static str,
    child: Child,
    log: PathBuf,
}

impl Proc {
    fn start(name: &'static str, domain: u16, params: &[&str]) -> Proc {
        let exe = match name {
            "fake_hsr" => env!("CARGO_BIN_EXE_fake_hsr"),
            "dmp_executor" => env!("CARGO_BIN_EXE_dmp_executor"),
            "handover_policy" => env!("CARGO_BIN_EXE_handover_policy"),
            "context_estimator" => env!("CARGO_BIN_EXE_context_estimator"),
            other => panic!("no node binary {other}"),
        };
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("faults");
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join(format!("{domain}-{name}-{}.log", now_secs()));
        let mut args = vec!["--ros-args".to_string()];
        for p in params {
            args.push("-p".into());
            args.push(p.to_string());
        }
        let child = Command::new(exe)
            .args(&args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env_remove("ROS_STATIC_PEERS")
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap_or_else(|e| panic!("{name} starts: {e}"));
        Proc { name, child, log }
    }

    /// SIGKILL, as the kernel's OOM killer or a crash would end it; returns the wall time.
    fn kill(&mut self) -> f64 {
        self.child.kill().expect("SIGKILL");
        let t = now_secs();
        let _ = self.child.wait();
        t
    }

    fn log(&self) -> String {
        format!(
            "--- {} ---\n{}",
            self.name,
            std::fs::read_to_string(&self.log).unwrap_or_default()
        )
    }

    /// Resident memory (kB) from /proc.
    fn rss_kb(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .expect("the process runs");
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .expect("VmRSS in /proc/<pid>/status")
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn robot(domain: u16, behaviour: &str) -> Proc {
    let b = format!("receiver.behaviour:={behaviour}");
    Proc::start(
        "fake_hsr",
        domain,
        &["receiver.position:=[1.0, 0.078]", b.as_str()],
    )
}

fn executor(domain: u16, mode: &str) -> Proc {
    let m = format!("command_mode:={mode}");
    Proc::start("dmp_executor", domain, &[m.as_str()])
}

/// The test's own participant: perception (the training receiver at 10 Hz),
/// the operator, and logs of what the robot does.
struct Watch {
    _node: RosNode,
    operator: Operator,
    states: Log<JointState>,
    arm: Log<JointTrajectory>,
    object: Log<StringMsg>,
}

fn watch(dds: DdsOptions) -> Watch {
    watch_with(dds, true)
}

/// As [`watch`]; with `perceive` false the receiver contexts come from elsewhere (the
/// context estimator).
fn watch_with(dds: DdsOptions, perceive: bool) -> Watch {
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("faults_test", &RosArgs::default(), &dds).unwrap();
    if perceive {
        perceive_training_receiver(&mut t);
    }
    let RobotLogs {
        states,
        arm,
        object,
        ..
    } = RobotLogs::new(&mut t);
    let operator = Operator::new(&mut t);
    Watch {
        _node: t,
        operator,
        states,
        arm,
        object,
    }
}

/// A 3-D detection of the scenario's receiver standing (1 m in front of the robot, where
/// the fake HSR's receiver is).
fn standing_frame() -> hsr_handover_msgs::vision_msgs::Detection3DArray {
    use hsr_handover::perception::{posture::Posture, scenario};
    let sc = scenario::stand_sit_lie();
    sc.frames()
        .into_iter()
        .find(|f| {
            let t = (f.t_ns - sc.start_ns) as f64 * 1e-9;
            sc.posture_at(t) == Some(Posture::Standing) && !f.d3.detections.is_empty()
        })
        .expect("a standing frame")
        .d3
}

fn arm_of(js: &JointState) -> Option<[f64; 5]> {
    let mut a = [0.0; 5];
    for (i, n) in ARM_JOINTS.iter().enumerate() {
        a[i] = js.position_of(n)?;
    }
    Some(a)
}

impl Watch {
    fn arm_now(&self) -> [f64; 5] {
        let s = self.states.lock().unwrap();
        arm_of(&s.last().expect("joint states").1).expect("arm joints in /joint_states")
    }

    fn objects(&self) -> Vec<String> {
        self.object
            .lock()
            .unwrap()
            .iter()
            .map(|(_, s)| s.data.clone())
            .collect()
    }

    async fn robot_up(&self) {
        let n = self.states.lock().unwrap().len();
        wait_for(30.0, "joint states", || {
            self.states.lock().unwrap().len() > n + 10
        })
        .await;
    }

    /// Waits until the arm has not moved for `quiet` s (at most `secs`); returns the wall
    /// time of the last measured motion (the state before it, if it never moved after
    /// `since`).
    async fn wait_until_still(&self, since: f64, quiet: f64, secs: f64) -> f64 {
        let t0 = now_secs();
        loop {
            let last = self.last_motion(since);
            if now_secs() - last.max(since) >= quiet {
                return last;
            }
            assert!(now_secs() - t0 < secs, "the arm still moves after {secs} s");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Arrival time of the last joint state (after `since`) whose arm differs from the one
    /// before it by more than 1e-6 m or rad.
    fn last_motion(&self, since: f64) -> f64 {
        let s = self.states.lock().unwrap();
        let mut last = since;
        for w in s.windows(2) {
            let (Some(a), Some(b)) = (arm_of(&w[0].1), arm_of(&w[1].1)) else {
                continue;
            };
            if w[1].0 > since && a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-6) {
                last = w[1].0;
            }
        }
        last
    }

    /// The highest measured arm joint speed over the URDF velocity limit after `since`
    /// (from the states' own stamps), as (joint, speed, limit); None if all are within.
    fn velocity_violation(&self, since: f64) -> Option<(String, f64, f64)> {
        let k = HsrKinematics::default_model();
        let limits = k.limits();
        let s = self.states.lock().unwrap();
        let mut worst: Option<(String, f64, f64)> = None;
        for w in s.windows(2) {
            if w[0].0 < since {
                continue;
            }
            let (Some(a), Some(b)) = (arm_of(&w[0].1), arm_of(&w[1].1)) else {
                continue;
            };
            let (Some(t0), Some(t1)) = (
                stamp_secs(&w[0].1.header.stamp),
                stamp_secs(&w[1].1.header.stamp),
            ) else {
                continue;
            };
            let dt = t1 - t0;
            if dt <= 0.0 {
                continue;
            }
            for j in 0..5 {
                let l = &limits[3 + j];
                let v = (b[j] - a[j]).abs() / dt;
                // 1 % for the stamps' rounding
                if v > l.velocity * 1.01 && worst.as_ref().is_none_or(|w| v / w.2 > w.1 / w.2) {
                    worst = Some((l.name.clone(), v, l.velocity));
                }
            }
        }
        worst
    }
}

const CARRY: [f64; 5] = [0.05, -0.7, 0.0, -0.87, 0.0];

impl Watch {
    /// The arm is back at the carry pose and the object never fell.
    /// The arm command number `index` (the first after a restart) starts where the arm
    /// was measured when it arrived (within 2 mm or 2 mrad): no jump.
    fn starts_where_the_arm_is(&self, index: usize) {
        let (at, cmd) = self.arm.lock().unwrap()[index].clone();
        let measured = {
            let s = self.states.lock().unwrap();
            s.iter()
                .rev()
                .find(|(t, _)| *t <= at)
                .and_then(|(_, js)| arm_of(js))
                .expect("a joint state before the command")
        };
        for (j, name) in ARM_JOINTS.iter().enumerate() {
            if let Some(c) = cmd.joint_names.iter().position(|n| n == name) {
                assert!(
                    (cmd.points[0].positions[c] - measured[j]).abs() < 2e-3,
                    "{name}: the first command after the restart starts at {} where the arm is at {}",
                    cmd.points[0].positions[c],
                    measured[j]
                );
            }
        }
    }

    async fn back_at_carry(&self) {
        tokio::time::sleep(Duration::from_millis(300)).await;
        let arm = self.arm_now();
        assert!(
            arm.iter().zip(CARRY).all(|(a, c)| (a - c).abs() < 5e-3),
            "arm {arm:?} is not at the carry pose {CARRY:?}"
        );
        let objects = self.objects();
        assert!(!objects.contains(&"fell".to_string()), "{objects:?}");
    }
}

fn hand_distance(a: &[f64; 5], b: &[f64; 5]) -> f64 {
    let k = HsrKinematics::default_model();
    let pa = k.hand_pose(&whole_body([0.0; 3], *a)).translation.vector;
    let pb = k.hand_pose(&whole_body([0.0; 3], *b)).translation.vector;
    (pa - pb).norm()
}

fn goal(pull_timeout: f64) -> ExecuteHandoverGoal {
    ExecuteHandoverGoal {
        receiver_timeout: 10.0,
        pull_timeout,
        ..Default::default()
    }
}

/// The executor dies 0.7 s into the approach (of a receiver at 1 m, about 7 s), is
/// started again, and the operator sends the next goal: one of `expected` with a receiver
/// who `behaves`, and the outcome says where the object is.
async fn executor_killed_and_restarted(offset: u16, mode: &str, behaves: &str, expected: &[u8]) {
    let dds = private_domain(offset);
    let domain = dds.domain_id;
    let _robot = robot(domain, behaves);
    let mut exec = executor(domain, mode);
    let _policy = Proc::start("handover_policy", domain, &[]);
    let w = watch(dds);
    w.robot_up().await;
    let first = w.operator.send(goal(10.0));
    wait_for(30.0, "the approach", || !w.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(700)).await;
    let arm_at_kill = w.arm_now();
    let killed = exec.kill();
    first.abort(); // the server is gone: no result comes
    let last = w.wait_until_still(killed, 1.0, 15.0).await;
    let arm_at_rest = w.arm_now();
    let coast = (last - killed).max(0.0);
    let travel = hand_distance(&arm_at_kill, &arm_at_rest);
    println!(
        "{mode} mode: the executor SIGKILLed 0.7 s into the approach; the arm kept moving {coast:.2} s, the hand {:.0} mm further",
        travel * 1e3
    );
    let objects = w.objects();
    assert!(
        !objects.contains(&"fell".to_string()),
        "the object fell: {objects:?}"
    );
    match mode {
        // the controller finishes the last trajectory it got: the whole approach
        "trajectory" => assert!(coast > 0.5, "{coast} s"),
        // the last window reaches one horizon (0.5 s) ahead, plus the stop at its end
        _ => assert!(coast <= 0.5 + 0.2, "stream mode coasted {coast} s"),
    }

    // restarted: plans from where the arm is, and the next hand-over completes
    let commands_before = w.arm.lock().unwrap().len();
    let restarted_at = now_secs();
    let _exec = executor(domain, mode);
    let second = w.operator.send(goal(3.0));
    let result = result_of(second, 90.0).await;
    let logs = || format!("{}\n{}", exec.log(), _exec.log());
    let object = w.objects().last().cloned().unwrap_or_default();
    println!(
        "{mode} mode: the next goal after the restart: {} ({}), the object {object}",
        R::outcome_name(result.outcome),
        result.reason
    );
    assert!(
        expected.contains(&result.outcome)
            && (result.outcome == R::HANDED_OVER) == (object == "taken")
            && object != "fell",
        "after the restart: {} {} (object: {:?})\n{}",
        R::outcome_name(result.outcome),
        result.reason,
        w.objects(),
        logs()
    );
    assert!(w.arm.lock().unwrap()[commands_before].0 > restarted_at);
    w.starts_where_the_arm_is(commands_before);
    assert_eq!(
        w.velocity_violation(restarted_at),
        None,
        "a measured joint speed over its limit after the restart"
    );
    w.back_at_carry().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn executor_killed_mid_approach_trajectory_mode() {
    // The arm finishes the approach on its own. A receiver who takes hold then holds the
    // object with the gripper closed until an executor runs again (and a restarted one
    // learns the wrist's baseline with that pull in it: it cannot see it as a pull). So
    // here the receiver does not grasp: the next goal presents, nobody pulls, it retreats.
    executor_killed_and_restarted(55, "trajectory", "never_pulls", &[R::NOT_TAKEN]).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn executor_killed_mid_approach_stream_mode() {
    // The arm stops within one horizon. The receiver may grasp the stopped object; if they
    // hold it when the next goal starts, its detector cannot tell their pull from the
    // object's weight, and when they give up and let go that is no pull (it points at the
    // robot): NOT_TAKEN. Otherwise the next goal hands over. Never released to nobody.
    executor_killed_and_restarted(56, "stream", "takes", &[R::HANDED_OVER, R::NOT_TAKEN]).await;
}

/// The policy dies during the approach and is started again at once: the executor has its
/// plan, so the hand-over completes; the new policy's plan for the running task (it reads
/// the latched task) is taken without a jump.
async fn policy_killed_and_restarted(offset: u16, mode: &str) {
    let dds = private_domain(offset);
    let domain = dds.domain_id;
    let _robot = robot(domain, "takes");
    let exec = executor(domain, mode);
    let mut policy = Proc::start("handover_policy", domain, &[]);
    let w = watch(dds);
    w.robot_up().await;
    let t0 = now_secs();
    let h = w.operator.send(goal(10.0));
    wait_for(30.0, "the approach", || !w.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    policy.kill();
    let restarted = Proc::start("handover_policy", domain, &[]);
    let result = result_of(h, 90.0).await;
    println!(
        "{mode} mode: the policy SIGKILLed and restarted during the approach: {} ({:.2} s)",
        R::outcome_name(result.outcome),
        result.total_time
    );
    assert_eq!(
        result.outcome,
        R::HANDED_OVER,
        "{}\n{}\n{}\n{}",
        result.reason,
        exec.log(),
        policy.log(),
        restarted.log()
    );
    assert_eq!(w.velocity_violation(t0), None);
    assert!(
        w.objects().contains(&"taken".to_string()),
        "{:?}",
        w.objects()
    );
    w.back_at_carry().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn policy_killed_mid_handover_trajectory_mode() {
    policy_killed_and_restarted(57, "trajectory").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn policy_killed_mid_handover_stream_mode() {
    policy_killed_and_restarted(58, "stream").await;
}

/// The robot's driver (here the fake HSR) dies during the approach: its joint states stop,
/// the executor ends the goal ABORTED and commands nothing more; the object is still in
/// the gripper. Started again (at its start pose, as a driver that re-reads the encoders),
/// the next hand-over plans from the new measured state and completes.
async fn robot_killed_and_restarted(offset: u16, mode: &str) {
    let dds = private_domain(offset);
    let domain = dds.domain_id;
    let mut fake = robot(domain, "takes");
    let exec = executor(domain, mode);
    let _policy = Proc::start("handover_policy", domain, &[]);
    let w = watch(dds);
    w.robot_up().await;
    let h = w.operator.send(goal(10.0));
    wait_for(30.0, "the approach", || !w.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(700)).await;
    let killed = fake.kill();
    let result = result_of(h, 30.0).await;
    let answered = now_secs() - killed;
    println!(
        "{mode} mode: the fake HSR SIGKILLed during the approach: {} after {:.2} s ({})",
        R::outcome_name(result.outcome),
        answered,
        result.reason
    );
    assert_eq!(
        result.outcome,
        R::ABORTED,
        "{}\n{}",
        result.reason,
        exec.log()
    );
    assert!(result.reason.contains("joint states"), "{}", result.reason);
    // nothing is commanded once the goal has ended
    tokio::time::sleep(Duration::from_millis(500)).await;
    let ended = now_secs() - 0.5;
    let later: Vec<f64> = w
        .arm
        .lock()
        .unwrap()
        .iter()
        .map(|(t, _)| *t)
        .filter(|t| *t > ended)
        .collect();
    assert!(
        later.is_empty(),
        "arm commands after the goal ended: {later:?}"
    );

    let _fake = robot(domain, "takes");
    w.robot_up().await;
    let restarted_at = now_secs();
    let commands_before = w.arm.lock().unwrap().len();
    let result = result_of(w.operator.send(goal(10.0)), 90.0).await;
    assert_eq!(
        result.outcome,
        R::HANDED_OVER,
        "after the restart: {}\n{}",
        result.reason,
        exec.log()
    );
    w.starts_where_the_arm_is(commands_before);
    assert_eq!(w.velocity_violation(restarted_at), None);
    w.back_at_carry().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robot_killed_mid_approach_trajectory_mode() {
    robot_killed_and_restarted(59, "trajectory").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robot_killed_mid_approach_stream_mode() {
    robot_killed_and_restarted(60, "stream").await;
}

/// 1,000 3-D person detections a second for `HSR_FLOOD_SECS` (default 10 s) into the
/// context estimator binary: its resident memory after the flood is what it was after a
/// warm-up at the same rate (no queue or track table grows), and the contexts it publishes
/// stay current (their detection stamps lag arrival by well under a second: nothing queues
/// up).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn detection_flood_neither_grows_memory_nor_queues() {
    use hsr_handover_msgs::vision_msgs::Detection3DArray;
    let secs: f64 = std::env::var("HSR_FLOOD_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10.0);
    let dds = private_domain(61);
    let estimator = Proc::start("context_estimator", dds.domain_id, &["use_2d:=false"]);
    let template = standing_frame();
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("flood_test", &RosArgs::default(), &dds).unwrap();
    let detections = t
        .publisher::<Detection3DArray>("/person_detections_3d", qos::sensor())
        .unwrap();
    let contexts = collect(
        t.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
            .unwrap(),
    );
    // publishes at 1 kHz for `secs`; returns how many
    let flood = |secs: f64| {
        let mut frame = template.clone();
        let detections = &detections;
        async move {
            let mut tick = tokio::time::interval(Duration::from_millis(1));
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
            let end = now_secs() + secs;
            let mut n = 0u64;
            while now_secs() < end {
                tick.tick().await;
                frame.header.stamp = stamp_now();
                for d in &mut frame.detections {
                    d.header.stamp = frame.header.stamp;
                }
                if detections.publish(frame.clone()).is_ok() {
                    n += 1;
                }
            }
            n
        }
    };
    wait_for(30.0, "the estimator's first context", || {
        let _ = detections.publish(Detection3DArray {
            header: Header::new(&template.header.frame_id, stamp_now()),
            ..template.clone()
        });
        !contexts.lock().unwrap().is_empty()
    })
    .await;
    flood(3.0).await; // warm-up: DDS buffers and the estimator's windows fill
    let rss_before = estimator.rss_kb();
    let from = now_secs();
    let sent = flood(secs).await;
    let rss_after = estimator.rss_kb();
    let lags: Vec<f64> = contexts
        .lock()
        .unwrap()
        .iter()
        .filter(|(at, _)| *at > from)
        .filter_map(|(at, c)| stamp_secs(&c.header.stamp).map(|s| at - s))
        .collect();
    let n = lags.len();
    let (median, p99) = hsr_handover_tests::median_and_p99(lags);
    let growth = rss_after as f64 - rss_before as f64;
    println!(
        "flood: {sent} detections in {secs} s ({:.0}/s); estimator RSS {rss_before} kB -> {rss_after} kB ({growth:+.0} kB); {n} contexts, detection stamp to arrival median {:.1} ms, p99 {:.1} ms",
        sent as f64 / secs,
        median * 1e3,
        p99 * 1e3
    );
    assert!(
        sent as f64 >= 500.0 * secs,
        "the flood reached only {sent} in {secs} s"
    );
    assert!(n as f64 >= 5.0 * secs, "{n} contexts in {secs} s");
    // no per-message growth: 2 MB is 2 bytes per detection of a 60 s flood
    assert!(
        growth < 2048.0,
        "the estimator grew {growth} kB over {sent} detections\n{}",
        estimator.log()
    );
    assert!(
        median < 0.5 && p99 < 1.0,
        "contexts lag: median {median} s, p99 {p99} s"
    );
}

/// `/joint_states` over a bad link (the fake HSR drops 20 %, sends 20 % twice, and delays
/// each by up to 50 ms, so they also arrive out of order): the executor orders them by
/// their stamps and the hand-over completes, with no measured joint over its speed limit.
async fn joint_states_over_a_bad_link(offset: u16, mode: &str) {
    let dds = private_domain(offset);
    let domain = dds.domain_id;
    let _robot = Proc::start(
        "fake_hsr",
        domain,
        &[
            "receiver.position:=[1.0, 0.078]",
            "receiver.behaviour:=takes",
            "joint_state_drop_rate:=0.2",
            "joint_state_duplicate_rate:=0.2",
            "joint_state_delay:=0.05",
        ],
    );
    let exec = executor(domain, mode);
    let _policy = Proc::start("handover_policy", domain, &[]);
    let w = watch(dds);
    w.robot_up().await;
    let t0 = now_secs();
    let result = result_of(w.operator.send(goal(10.0)), 90.0).await;
    let (n, out_of_order) = {
        let s = w.states.lock().unwrap();
        let stamps: Vec<f64> = s
            .iter()
            .filter(|(t, _)| *t > t0)
            .filter_map(|(_, js)| stamp_secs(&js.header.stamp))
            .collect();
        (
            stamps.len(),
            stamps.windows(2).filter(|w| w[1] <= w[0]).count(),
        )
    };
    println!(
        "{mode} mode, joint states lost/doubled/late: {} in {:.2} s ({n} states, {out_of_order} repeated or out of order)",
        R::outcome_name(result.outcome),
        result.total_time
    );
    assert!(out_of_order > 10, "the link reorders: {out_of_order}");
    assert_eq!(
        result.outcome,
        R::HANDED_OVER,
        "{}\n{}",
        result.reason,
        exec.log()
    );
    assert_eq!(w.velocity_violation(t0), None);
    w.back_at_carry().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joint_states_lost_doubled_and_late_trajectory_mode() {
    joint_states_over_a_bad_link(62, "trajectory").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joint_states_lost_doubled_and_late_stream_mode() {
    joint_states_over_a_bad_link(63, "stream").await;
}

/// Person detections over a bad link into the context estimator binary (20 % lost, 20 %
/// twice, each up to 50 ms late, so also out of order): 8 s of the stand → sit scenario
/// (17–25 s) at its 15 Hz. The estimator skips repeated and reordered arrays (it says so
/// once), so the contexts it publishes never go back in time, and the posture stays right.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn detections_lost_doubled_and_late() {
    use hsr_handover::{
        perception::{posture::Posture, scenario},
        robot::joints::{Sensor, SensorFaults},
    };
    use hsr_handover_msgs::vision_msgs::Detection3DArray;
    let dds = private_domain(64);
    let estimator = Proc::start("context_estimator", dds.domain_id, &["use_2d:=false"]);
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("bad_link_test", &RosArgs::default(), &dds).unwrap();
    let detections = t
        .publisher::<Detection3DArray>("/person_detections_3d", qos::sensor())
        .unwrap();
    let contexts = collect(
        t.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
            .unwrap(),
    );
    let sc = scenario::stand_sit_lie();
    let frames: Vec<(f64, Detection3DArray)> = sc
        .frames()
        .into_iter()
        .map(|f| ((f.t_ns - sc.start_ns) as f64 * 1e-9, f.d3))
        .filter(|(s, _)| (17.0..25.0).contains(s))
        .collect();
    wait_for(20.0, "the estimator to match", || {
        t.node.subscription_count("/person_detections_3d") > 0
    })
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut link: Sensor<Detection3DArray> = Sensor::new(
        SensorFaults {
            drop_rate: 0.2,
            duplicate_rate: 0.2,
            max_delay: 0.05,
            ..Default::default()
        },
        11,
    );
    // the scenario's time s is wall time t0 + (s - 17)
    let t0 = now_secs() + 0.1;
    let mut next = 0;
    let mut sent = 0;
    while next < frames.len() || now_secs() < t0 + 8.2 {
        let now = now_secs();
        while next < frames.len() && t0 + frames[next].0 - 17.0 <= now {
            let mut d = frames[next].1.clone();
            d.header.stamp = hsr_handover_msgs::builtin_interfaces::Time::from_secs_f64(
                t0 + frames[next].0 - 17.0,
            );
            link.observe(now, &[], |_| d);
            next += 1;
        }
        for d in link.due(now) {
            detections.publish(d).unwrap();
            sent += 1;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let got: Vec<(f64, u8)> = contexts
        .lock()
        .unwrap()
        .iter()
        .filter_map(|(_, c)| stamp_secs(&c.header.stamp).map(|s| (s, c.posture)))
        .filter(|(s, _)| *s >= t0)
        .collect();
    let backwards = got.windows(2).filter(|w| w[1].0 < w[0].0).count();
    let scored: Vec<bool> = got
        .iter()
        .filter_map(|(s, p)| {
            let truth = sc.posture_at(s - t0 + 17.0)?;
            (truth != Posture::Unknown).then(|| Posture::from_msg(*p) == Some(truth))
        })
        .collect();
    let accuracy = scored.iter().filter(|ok| **ok).count() as f64 / scored.len().max(1) as f64;
    println!(
        "detections lost/doubled/late: {sent} arrays for {} frames; {} contexts, {backwards} stamped before the one before, posture right in {:.1} % of {}",
        frames.len(),
        got.len(),
        accuracy * 100.0,
        scored.len()
    );
    assert_eq!(
        backwards,
        0,
        "contexts went back in time\n{}",
        estimator.log()
    );
    assert!(scored.len() >= 30, "{} scored contexts", scored.len());
    assert!(
        accuracy >= 0.85,
        "posture right in {accuracy}\n{}",
        estimator.log()
    );
    assert!(
        estimator.log().contains("out of order"),
        "said once\n{}",
        estimator.log()
    );
}

/// The context estimator dies during the approach (the test plays the camera: 3-D
/// detections of the standing receiver at 15 Hz): the receiver context stops, the executor
/// stops and retreats with the object after `context_timeout` (RECEIVER_LOST). Started
/// again, it sees the receiver and the next hand-over completes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn estimator_killed_mid_approach() {
    use hsr_handover_msgs::vision_msgs::Detection3DArray;
    let dds = private_domain(65);
    let domain = dds.domain_id;
    let _robot = robot(domain, "takes");
    let exec = executor(domain, "stream");
    let _policy = Proc::start("handover_policy", domain, &[]);
    let mut estimator = Proc::start("context_estimator", domain, &["use_2d:=false"]);
    let w = watch_with(dds.clone(), false);
    let template = standing_frame();
    let (mut cam, _): (RosNode, NoParams) =
        RosNode::start("camera", &RosArgs::default(), &dds).unwrap();
    let detections = cam
        .publisher::<Detection3DArray>("/person_detections_3d", qos::sensor())
        .unwrap();
    let contexts = collect(
        cam.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
            .unwrap(),
    );
    tokio::spawn(async move {
        let _cam = cam;
        loop {
            let mut d = template.clone();
            d.header.stamp = stamp_now();
            for x in &mut d.detections {
                x.header.stamp = d.header.stamp;
            }
            let _ = detections.publish(d);
            tokio::time::sleep(Duration::from_millis(66)).await;
        }
    });
    w.robot_up().await;
    let standing = |since: f64| {
        contexts
            .lock()
            .unwrap()
            .iter()
            .any(|(t, c)| *t > since && c.posture == ReceiverContext::POSTURE_STANDING)
    };
    wait_for(30.0, "a standing receiver", || standing(0.0)).await;
    let h = w.operator.send(goal(10.0));
    wait_for(30.0, "the approach", || !w.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(700)).await;
    let killed = estimator.kill();
    let result = result_of(h, 30.0).await;
    println!(
        "the context estimator SIGKILLed during the approach: {} {:.2} s later ({})",
        R::outcome_name(result.outcome),
        now_secs() - killed,
        result.reason
    );
    assert_eq!(
        result.outcome,
        R::RECEIVER_LOST,
        "{}\n{}",
        result.reason,
        exec.log()
    );
    w.back_at_carry().await;
    assert!(w.objects().last().is_some_and(|o| o != "taken"));

    let _estimator = Proc::start("context_estimator", domain, &["use_2d:=false"]);
    let restarted = now_secs();
    wait_for(30.0, "the restarted estimator's receiver", || {
        standing(restarted)
    })
    .await;
    let result = result_of(w.operator.send(goal(10.0)), 90.0).await;
    assert_eq!(
        result.outcome,
        R::HANDED_OVER,
        "after the restart: {}\n{}",
        result.reason,
        exec.log()
    );
    w.back_at_carry().await;
}
