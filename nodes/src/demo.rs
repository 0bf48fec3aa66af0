//! `handover demo`: the whole suite on a private loopback domain, fed a recorded receiver.
//!
//! Starts `fake_hsr`, `context_estimator`, `handover_policy` and `dmp_executor` (each its own
//! DDS participant, like nodes in a component container), records every suite topic to a
//! rosbag2 MCAP bag, replays the receiver detections of a bag (default
//! `bags/receiver_stand_sit_lie`), and reports one line per hand-over: posture, hand-over
//! position, duration and the final hand position error measured from the fake robot's
//! `/joint_states` and odometry (forward kinematics, independent of the executor).

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
    pin::pin,
    sync::{Arc, Mutex},
};

use futures::StreamExt;
use hsr_handover::{
    motion::kinematics::{whole_body, HsrKinematics, ARM_JOINTS},
    perception::posture::Posture,
};
use hsr_handover_msgs::{
    builtin_interfaces::Time,
    hsr_handover_msgs::{ExecutionStatus, HandoverPlan},
    nav_msgs::Odometry,
    sensor_msgs::JointState,
};
use nalgebra::Vector3;

use crate::{
    bag_tools::{self, PlayOptions, Recorder},
    context_estimator, convert, dmp_executor, fake_hsr, handover_policy,
    ros::{qos, DdsOptions, RosArgs, RosNode},
    topics::SUITE_TOPICS,
    NodeError,
};

/// Demo settings.
#[derive(Debug, Clone)]
pub struct DemoOptions {
    /// Output bag directory (must not exist or be empty).
    pub out: PathBuf,
    /// Bag with the receiver's detections.
    pub input: PathBuf,
    /// Private DDS domain.
    pub domain: u16,
    /// Seconds to wait after the replay for the last motion to finish.
    pub settle: f64,
    /// Print progress to stderr.
    pub verbose: bool,
}

/// The default input bag in the source tree.
pub fn default_input() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../bags/receiver_stand_sit_lie"
    ))
}

/// A params file in the source tree for a node, if present.
pub fn params_file(node: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../params")).join(format!("{node}.yaml"))
}

/// One hand-over as observed from outside.
#[derive(Debug, Clone)]
pub struct HandoverOutcome {
    pub posture: Posture,
    /// Planned hand-over position (base_footprint at plan time, m).
    pub goal: Vector3<f64>,
    /// From plan to DONE/FAILED (s).
    pub duration: f64,
    /// Final distance of the measured hand (FK of /joint_states + odom) to the target (m).
    pub error: f64,
    /// Final executor state and reason.
    pub state: u8,
    pub reason: String,
}

impl HandoverOutcome {
    pub fn done(&self) -> bool {
        self.state == ExecutionStatus::DONE
    }
}

impl std::fmt::Display for HandoverOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:<8}  hand-over at ({:.3}, {:.3}, {:.3}) m  duration {:5.2} s  final error {:5.1} mm  {}{}",
            self.posture.name(),
            self.goal.x,
            self.goal.y,
            self.goal.z,
            self.duration,
            self.error * 1e3,
            ExecutionStatus::state_name(self.state),
            if self.done() { String::new() } else { format!(" ({})", self.reason) }
        )
    }
}

/// What the demo saw.
#[derive(Debug, Clone)]
pub struct DemoReport {
    pub outcomes: Vec<HandoverOutcome>,
    pub bag: PathBuf,
    /// Arm commands seen while no plan was active (must be 0).
    pub messages_played: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error("node {0} stopped: {1}")]
    Node(&'static str, NodeError),
    #[error(transparent)]
    Setup(#[from] NodeError),
    #[error(transparent)]
    Session(#[from] crate::ros::SessionError),
    #[error(transparent)]
    Bag(#[from] bag_tools::BagToolError),
}

#[derive(Default)]
struct Observed {
    plans: BTreeMap<(i32, u32), (HandoverPlan, f64)>,
    finals: BTreeMap<(i32, u32), (ExecutionStatus, f64, f64)>,
    arm: Option<[f64; 5]>,
    base: [f64; 3],
}

fn key(t: &Time) -> (i32, u32) {
    (t.sec, t.nanosec)
}

fn node_args(name: &str) -> RosArgs {
    let f = params_file(name);
    let mut a = RosArgs::default();
    if f.exists() {
        a.params_files.push(f);
    }
    a
}

/// Runs the demo; the caller prints the report.
pub async fn run_demo(opts: &DemoOptions) -> Result<DemoReport, DemoError> {
    run_demo_at(opts, 1.0).await
}

/// [`run_demo`] with the input replayed at `rate` times real time (the replay tests).
pub async fn run_demo_at(opts: &DemoOptions, rate: f64) -> Result<DemoReport, DemoError> {
    let dds = DdsOptions::loopback(opts.domain);
    let mut nodes = Vec::new();
    macro_rules! start {
        ($m:ident) => {{
            let (args, d) = (node_args($m::PARAMS_FILE), dds);
            nodes.push((
                $m::NAME,
                tokio::spawn(async move { $m::run(args, d).await }),
            ));
        }};
    }
    start!(fake_hsr);
    start!(context_estimator);
    start!(handover_policy);
    start!(dmp_executor);

    let (mut harness, _): (RosNode, crate::ros::params::NoParams) =
        RosNode::start("handover_demo", &RosArgs::default(), &dds)?;
    let recorder = Recorder::start(&mut harness, &opts.out, SUITE_TOPICS)?;
    let kin = HsrKinematics::default_model();
    let observed = Arc::new(Mutex::new(Observed::default()));
    let status_sub =
        harness.subscription::<ExecutionStatus>("/handover/status", qos::reliable(10))?;
    let plan_sub = harness.subscription::<HandoverPlan>("/handover/plan", qos::reliable(10))?;
    let js_sub = harness.subscription::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_sub =
        harness.subscription::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let obs = observed.clone();
    let kin2 = kin.clone();
    let verbose = opts.verbose;
    let monitor = tokio::spawn(async move {
        let mut st = pin!(status_sub.async_stream());
        let mut pl = pin!(plan_sub.async_stream());
        let mut js = pin!(js_sub.async_stream());
        let mut od = pin!(odom_sub.async_stream());
        loop {
            tokio::select! {
                Some(Ok((p, _))) = pl.next() => {
                    if verbose {
                        eprintln!("[demo] plan for a {} receiver", hsr_handover_msgs::hsr_handover_msgs::ReceiverContext::posture_name(p.context.posture));
                    }
                    let mut o = obs.lock().unwrap_or_else(|e| e.into_inner());
                    o.plans.insert(key(&p.header.stamp), (p, convert::now_secs()));
                }
                Some(Ok((s, _))) = st.next() => {
                    if s.state == ExecutionStatus::DONE || s.state == ExecutionStatus::FAILED {
                        let mut o = obs.lock().unwrap_or_else(|e| e.into_inner());
                        let hand = o.arm.map(|arm| kin2.hand_pose(&whole_body(o.base, arm)).translation.vector);
                        let err = hand.map(|h| (h - convert::vector(&s.target)).norm()).unwrap_or(f64::NAN);
                        o.finals.entry(key(&s.plan_stamp)).or_insert((s, convert::now_secs(), err));
                    }
                }
                Some(Ok((j, _))) = js.next() => {
                    let mut arm = [0.0; 5];
                    let complete = ARM_JOINTS.iter().enumerate().all(|(i, n)| j.position_of(n).map(|v| arm[i] = v).is_some());
                    if complete {
                        obs.lock().unwrap_or_else(|e| e.into_inner()).arm = Some(arm);
                    }
                }
                Some(Ok((o, _))) = od.next() => {
                    let p = &o.pose.pose;
                    if let Some(yaw) = convert::yaw_of(&p.orientation) {
                        obs.lock().unwrap_or_else(|e| e.into_inner()).base = [p.position.x, p.position.y, yaw];
                    }
                }
                else => break,
            }
        }
    });

    // Let discovery settle so the first detections are not lost.
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    for (name, h) in &nodes {
        if h.is_finished() {
            return Err(DemoError::Node(
                name,
                NodeError::Config("exited during start-up".into()),
            ));
        }
    }
    let (mut player, _): (RosNode, crate::ros::params::NoParams) =
        RosNode::start("handover_player", &RosArgs::default(), &dds)?;
    let play_opts = PlayOptions {
        rate,
        topics: vec!["/person_detections".into(), "/person_detections_3d".into()],
        progress_every: if opts.verbose { 5.0 } else { 0.0 },
    };
    let played = bag_tools::play(&mut player, &opts.input, &play_opts).await?;

    // Wait for the motions to finish.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(opts.settle);
    loop {
        let pending = {
            let o = observed.lock().unwrap_or_else(|e| e.into_inner());
            o.plans.keys().any(|k| !o.finals.contains_key(k))
        };
        if !pending || std::time::Instant::now() > deadline {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    monitor.abort();
    for (name, h) in nodes {
        if h.is_finished() {
            if let Ok(Err(e)) = h.await {
                return Err(DemoError::Node(name, e));
            }
        } else {
            h.abort();
        }
    }
    drop(player);
    recorder.finish()?;
    drop(harness);

    let o = observed.lock().unwrap_or_else(|e| e.into_inner());
    let mut outcomes = Vec::new();
    for (k, (plan, t_plan)) in &o.plans {
        let posture = Posture::from_msg(plan.context.posture).unwrap_or(Posture::Unknown);
        let goal = convert::vector(&plan.goal);
        match o.finals.get(k) {
            Some((s, t_end, err)) => outcomes.push(HandoverOutcome {
                posture,
                goal,
                duration: t_end - t_plan,
                error: *err,
                state: s.state,
                reason: s.reason.clone(),
            }),
            None => outcomes.push(HandoverOutcome {
                posture,
                goal,
                duration: f64::NAN,
                error: f64::NAN,
                state: ExecutionStatus::MOVING,
                reason: "did not finish before the demo ended".into(),
            }),
        }
    }
    Ok(DemoReport {
        outcomes,
        bag: opts.out.clone(),
        messages_played: played,
    })
}

/// True if the report shows one completed hand-over per expected posture, in order, each
/// ending within `tolerance` of its hand-over position. Superseded plans (a new context
/// arrived before the motion ended) do not count against it.
pub fn all_completed(report: &DemoReport, expected: &[Posture], tolerance: f64) -> bool {
    let done: Vec<&HandoverOutcome> = report.outcomes.iter().filter(|o| o.done()).collect();
    done.len() == expected.len()
        && done
            .iter()
            .zip(expected)
            .all(|(o, p)| o.posture == *p && o.error <= tolerance)
}

/// Postures expected from a scenario bag (`scenario.yaml` beside it), in order.
pub fn expected_postures(bag: &Path) -> Vec<Posture> {
    let Ok(text) = std::fs::read_to_string(bag.join("scenario.yaml")) else {
        return vec![];
    };
    let Ok(s) = serde_yaml::from_str::<hsr_handover::perception::scenario::Scenario>(&text) else {
        return vec![];
    };
    let mut out: Vec<Posture> = Vec::new();
    for span in &s.spans {
        if let Ok(p) = span.label.parse::<Posture>() {
            if p != Posture::Unknown && out.last() != Some(&p) {
                out.push(p);
            }
        }
    }
    out
}
