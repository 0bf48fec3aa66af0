//! `handover demo`: the whole suite on a private loopback domain, fed a recorded receiver.
//!
//! Starts `fake_hsr`, `context_estimator`, `handover_policy` and `dmp_executor` (each its own
//! DDS participant, like nodes in a component container), records every suite topic to a
//! rosbag2 MCAP bag, replays the receiver detections of a bag (default
//! `bags/receiver_stand_sit_lie`) and acts as the operator: for each receiver whose posture
//! it has not served yet it sends an `ExecuteHandover` goal on `/handover/execute`, waits for
//! the result and then puts the next object into the gripper (closes it). One line per
//! hand-over: posture, hand-over point, approach time, pull-to-release delay, outcome. The
//! fake HSR's receiver takes the object (`receiver` option: another behaviour).

use std::{
    path::{Path, PathBuf},
    pin::pin,
    sync::{Arc, Mutex},
};

use futures::StreamExt;
use hsr_handover::{motion::poses::NamedPose, perception::posture::Posture};
use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult, ReceiverContext},
    sensor_msgs::JointState,
    std_msgs::{Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
};

use crate::{
    bag_tools::{self, BagClock, PlayOptions, Recorder},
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
    /// Seconds to wait after the replay for the last hand-over to end.
    pub settle: f64,
    /// Print progress to stderr.
    pub verbose: bool,
    /// The fake receiver's behaviour (takes, never_pulls, grabs_early, bumps).
    pub receiver: String,
    /// Where the arm is when each goal is sent: the fake HSR starts there, and after each
    /// hand-over (the robot retracts to its carry pose) the operator puts the arm back
    /// there with the next object, as an HSR program's `whole_body.move_to_go()` does.
    pub start_pose: NamedPose,
    /// A population file: the fake receiver is its member `receiver_name` (empty = the
    /// first), with their preferences (fake_hsr `receiver.receivers_file`).
    pub receivers: Option<PathBuf>,
    pub receiver_name: String,
    /// A world file for the fake HSR (its `/scan` sees it; fake_hsr `world_file`).
    pub world: Option<PathBuf>,
}

/// The bundled input bag (see [`crate::share`] for where it is looked up).
pub fn default_input() -> PathBuf {
    let rel = "bags/receiver_stand_sit_lie";
    crate::share::find(rel).unwrap_or_else(|_| crate::share::source_tree().join(rel))
}

/// The shipped params file of a node (see [`crate::share`]), if there is one.
pub fn params_file(node: &str) -> Option<PathBuf> {
    crate::share::find(&format!("params/{node}.yaml")).ok()
}

/// One hand-over as the operator saw it.
#[derive(Debug, Clone)]
pub struct HandoverOutcome {
    /// The posture the goal was sent for.
    pub posture: Posture,
    pub result: ExecuteHandoverResult,
}

impl HandoverOutcome {
    pub fn handed_over(&self) -> bool {
        self.result.outcome == ExecuteHandoverResult::HANDED_OVER
    }
}

impl std::fmt::Display for HandoverOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = &self.result;
        let p = &r.handover_point;
        let secs = |v: f64| {
            if v.is_finite() {
                format!("{v:5.2} s")
            } else {
                "   -   ".into()
            }
        };
        let ms = |v: f64| {
            if v.is_finite() {
                format!("{:4.0} ms", v * 1e3)
            } else {
                "   -   ".into()
            }
        };
        write!(
            f,
            "{:<8}  hand-over at ({:.3}, {:.3}, {:.3}) m  approach {}  pull to release {}  total {}  {}{}",
            self.posture.name(),
            p.x,
            p.y,
            p.z,
            secs(r.approach_time),
            ms(r.release_delay),
            secs(r.total_time),
            ExecuteHandoverResult::outcome_name(r.outcome),
            if self.handed_over() { String::new() } else { format!(" ({})", r.reason) }
        )
    }
}

/// What the demo saw.
#[derive(Debug, Clone)]
pub struct DemoReport {
    pub outcomes: Vec<HandoverOutcome>,
    pub bag: PathBuf,
    pub messages_played: usize,
    /// Every state the fake HSR's object went through (`fell` must not be among them).
    pub object_states: Vec<String>,
}

impl DemoReport {
    pub fn object_fell(&self) -> bool {
        self.object_states.iter().any(|s| s == "fell")
    }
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

fn node_args(name: &str, overrides: &[(&str, &str)]) -> RosArgs {
    let mut a = RosArgs::default();
    if let Some(f) = params_file(name) {
        a.params_files.push(f);
    }
    for (k, v) in overrides {
        a.params.push((k.to_string(), v.to_string()));
    }
    a
}

/// How the demo plays its input bag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Replay {
    /// Multiples of real time.
    pub rate: f64,
    /// Every node on simulated time (`use_sim_time:=true`), following `/clock` that the
    /// demo publishes from the bag's time, running on for as long as the demo does (a bag
    /// player's clock stops with the bag, which would freeze the last hand-over). With it
    /// the nodes' timeouts, stamps and trajectories scale with the replay, so a replay
    /// faster than real time behaves as one in real time; without it only the input is
    /// faster.
    pub sim_time: bool,
}

impl Replay {
    /// The input at `rate` × real time, the nodes on the system clock.
    pub fn real_time(rate: f64) -> Replay {
        Replay {
            rate,
            sim_time: false,
        }
    }

    /// Everything on simulated time, running at `rate` × real time.
    pub fn sim_time(rate: f64) -> Replay {
        Replay {
            rate,
            sim_time: true,
        }
    }
}

/// `/clock` messages per second of simulated time in a simulated-time demo (every 10 ms,
/// the fake HSR's controller period; `ros2 bag play --clock` sends 40 per wall second),
/// and the most per wall second.
const SIM_CLOCK_HZ: f64 = 100.0;
const MAX_CLOCK_HZ: f64 = 1000.0;

/// Runs the demo; the caller prints the report.
pub async fn run_demo(opts: &DemoOptions) -> Result<DemoReport, DemoError> {
    run_demo_at(opts, Replay::real_time(1.0)).await
}

/// [`run_demo`] with the input played as `replay` says (the replay tests).
pub async fn run_demo_at(opts: &DemoOptions, replay: Replay) -> Result<DemoReport, DemoError> {
    let rate = replay.rate;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(DemoError::Setup(NodeError::Config(format!(
            "replay rate must be positive, got {rate}"
        ))));
    }
    // The bag is opened (and its index checked) before anything starts: a corrupt bag
    // is an error that leaves nothing running.
    let bag = hsr_handover::io::bag::BagReader::open(&opts.input)
        .map_err(bag_tools::BagToolError::from)?;
    for t in bag.truncated() {
        eprintln!("[demo] warning: {t}");
    }
    // Where the bag's start is played: after the nodes' discovery (1.5 s) and the player's
    // matching (0.5 s). A simulated clock holds the bag's start until then.
    let bag_start_at = std::time::Instant::now() + std::time::Duration::from_millis(2000);
    let dds = DdsOptions::loopback(opts.domain);
    let mut nodes = Vec::new();
    let receiver = opts.receiver.as_str();
    let sim = if replay.sim_time { "true" } else { "false" };
    macro_rules! start {
        ($m:ident, $overrides:expr) => {{
            let mut overrides: Vec<(&str, &str)> = $overrides.to_vec();
            overrides.push(("use_sim_time", sim));
            let (args, d) = (node_args($m::PARAMS_FILE, &overrides), dds.clone());
            nodes.push((
                $m::NAME,
                tokio::spawn(async move { $m::run(args, d).await }),
            ));
        }};
    }
    let start_pose = opts.start_pose;
    let receivers_file = opts
        .receivers
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    let mut fake_overrides = vec![
        ("receiver.behaviour", receiver),
        ("initial_pose", start_pose.name()),
    ];
    if !receivers_file.is_empty() {
        fake_overrides.push(("receiver.receivers_file", receivers_file.as_str()));
    }
    if !opts.receiver_name.is_empty() {
        fake_overrides.push(("receiver.name", opts.receiver_name.as_str()));
    }
    let world_file = opts
        .world
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    if !world_file.is_empty() {
        fake_overrides.push(("world_file", world_file.as_str()));
    }
    start!(fake_hsr, fake_overrides);
    start!(context_estimator, []);
    start!(handover_policy, []);
    // the executor knows the world's furniture (its scene file: the fake world is the map)
    let mut exec_overrides = vec![];
    if !world_file.is_empty() {
        exec_overrides.push(("arm.scene_file", world_file.as_str()));
    }
    start!(dmp_executor, exec_overrides);

    let (mut harness, _): (RosNode, crate::ros::params::NoParams) =
        RosNode::start("handover_demo", &RosArgs::default(), &dds)?;
    let clock = if replay.sim_time {
        let start_ns = bag.start_time_ns();
        let hz = (SIM_CLOCK_HZ * rate).min(MAX_CLOCK_HZ);
        Some(BagClock::start(
            &mut harness,
            start_ns,
            bag_start_at,
            rate,
            hz,
        )?)
    } else {
        None
    };
    let recorder = Recorder::start(&mut harness, &opts.out, SUITE_TOPICS)?;
    let ctx_sub =
        harness.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let object_sub = harness.subscription::<StringMsg>("/fake_hsr/object_state", qos::latched())?;
    let gripper = harness
        .publisher::<JointTrajectory>("/gripper_controller/joint_trajectory", qos::reliable(10))?;
    let arm = harness.publisher::<JointTrajectory>(
        "/arm_trajectory_controller/joint_trajectory",
        qos::reliable(10),
    )?;
    let joint_states = harness.subscription::<JointState>("/joint_states", qos::sensor())?;
    let client = crate::handover_client::HandoverClient::new(
        &mut harness,
        "/handover/execute",
        ros2_client::ServiceMapping::Enhanced,
    )?;
    let outcomes = Arc::new(Mutex::new(Vec::<HandoverOutcome>::new()));
    let states = Arc::new(Mutex::new(Vec::<String>::new()));
    let busy = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let verbose = opts.verbose;
    let (outs, sts, bz) = (outcomes.clone(), states.clone(), busy.clone());
    // The operator: a goal for each posture not served yet, one at a time.
    let operator = tokio::spawn(async move {
        let mut contexts = pin!(ctx_sub.async_stream());
        let mut objects = pin!(object_sub.async_stream());
        let mut states_stream = Box::pin(joint_states.async_stream());
        let mut served: Vec<Posture> = Vec::new();
        loop {
            let posture = tokio::select! {
                Some(Ok((c, _))) = contexts.next() => Posture::from_msg(c.posture).unwrap_or(Posture::Unknown),
                Some(Ok((o, _))) = objects.next() => {
                    sts.lock().unwrap_or_else(|e| e.into_inner()).push(o.data);
                    continue;
                }
                else => break,
            };
            if posture == Posture::Unknown || served.contains(&posture) {
                continue;
            }
            served.push(posture);
            bz.store(true, std::sync::atomic::Ordering::SeqCst);
            if verbose {
                eprintln!("[demo] a {posture} receiver: sending a hand-over goal");
            }
            let mut last_phase = u8::MAX;
            let r = client
                .execute(
                    ExecuteHandoverGoal::default(),
                    |f| {
                        if verbose && f.phase != last_phase {
                            eprintln!("[demo]   {}", crate::handover_client::feedback_line(f));
                            last_phase = f.phase;
                        }
                    },
                    std::time::Duration::from_secs(10),
                    std::time::Duration::from_secs(120),
                )
                .await;
            match r {
                Ok(result) => {
                    if verbose {
                        eprintln!(
                            "[demo]   {}: {}",
                            ExecuteHandoverResult::outcome_name(result.outcome),
                            result.reason
                        );
                    }
                    outs.lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(HandoverOutcome { posture, result });
                }
                Err(e) => eprintln!("[demo] the {posture} hand-over got no result: {e}"),
            }
            // the next object goes into the gripper (closing the empty gripper loads it)
            let close = JointTrajectory {
                header: Header::default(),
                joint_names: vec![hsr_handover::handover::task::GRIPPER_JOINT.into()],
                points: vec![convert::point_msg(1.3, vec![0.0], vec![0.0])],
            };
            let _ = gripper.publish(close);
            tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
            if start_pose != NamedPose::Carry {
                if verbose {
                    eprintln!("[demo] the arm back to {start_pose} with the next object");
                }
                if let Err(e) = move_arm_to(&arm, &mut states_stream, start_pose).await {
                    eprintln!("[demo] {e}");
                }
            }
            bz.store(false, std::sync::atomic::Ordering::SeqCst);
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
        clock_hz: None,
        start_at: Some(bag_start_at),
    };
    let played = bag_tools::play_opened(&mut player, &bag, &play_opts)
        .await?
        .messages;

    // Wait for the running hand-over to end (and at least for the estimator to notice
    // that the receiver has gone: its stale timeout is 1 s).
    let t_end = std::time::Instant::now();
    let deadline = t_end + std::time::Duration::from_secs_f64(opts.settle);
    loop {
        let now = std::time::Instant::now();
        let waited = now - t_end;
        let running = busy.load(std::sync::atomic::Ordering::SeqCst);
        if (now >= deadline || !running) && waited >= std::time::Duration::from_millis(1500) {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    operator.abort();
    drop(clock);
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

    let outcomes = outcomes.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let object_states = states.lock().unwrap_or_else(|e| e.into_inner()).clone();
    Ok(DemoReport {
        outcomes,
        bag: opts.out.clone(),
        messages_played: played,
        object_states,
    })
}

/// Moves the arm to `pose` as hsrb_interface's `move_to_go()` and `move_to_neutral()` do
/// (one trajectory to the pose; at most 1 rad/s, 0.15 m/s for the lift), and waits until
/// the joint states show it there (at most 15 s of messages).
async fn move_arm_to<S>(
    arm: &ros2_client::Publisher<JointTrajectory>,
    states: &mut std::pin::Pin<Box<S>>,
    pose: NamedPose,
) -> Result<(), String>
where
    S: futures::Stream<
        Item = Result<(JointState, ros2_client::MessageInfo), ros2_client::ReadError>,
    >,
{
    use hsr_handover::motion::kinematics::ARM_JOINTS;
    let target = pose.arm();
    let arm_now = |js: &JointState| -> Option<[f64; 5]> {
        let mut out = [0.0; 5];
        for (o, name) in out.iter_mut().zip(ARM_JOINTS) {
            *o = js.position[js.name.iter().position(|n| n == name)?];
        }
        Some(out)
    };
    let now = loop {
        match states.next().await {
            Some(Ok((js, _))) => {
                if let Some(a) = arm_now(&js) {
                    break a;
                }
            }
            Some(Err(_)) => continue,
            None => return Err("no joint states to move the arm from".into()),
        }
    };
    // a cubic from rest to rest peaks at 1.5 × the mean speed
    let duration = (0..5)
        .map(|i| {
            let v = if i == 0 { 0.15 } else { 1.0 };
            1.5 * (target[i] - now[i]).abs() / v
        })
        .fold(0.5, f64::max);
    let traj = JointTrajectory {
        header: Header::default(),
        joint_names: ARM_JOINTS.iter().map(|s| s.to_string()).collect(),
        points: vec![convert::point_msg(duration, target.to_vec(), vec![0.0; 5])],
    };
    arm.publish(traj)
        .map_err(|e| format!("moving the arm to {pose}: {e:?}"))?;
    let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(15);
    loop {
        let next = tokio::time::timeout_at(deadline, states.next()).await;
        match next {
            Ok(Some(Ok((js, _)))) => {
                let at = arm_now(&js)
                    .is_some_and(|a| a.iter().zip(target).all(|(q, t)| (q - t).abs() < 1e-3));
                let still = js.velocity.iter().all(|v| v.abs() < 1e-3);
                if at && still {
                    return Ok(());
                }
            }
            Ok(Some(Err(_))) => {}
            Ok(None) | Err(_) => return Err(format!("the arm did not reach {pose} within 15 s")),
        }
    }
}

/// True if the report shows one hand-over per expected posture, in order, each handed over,
/// and the object never fell.
pub fn all_handed_over(report: &DemoReport, expected: &[Posture]) -> bool {
    report.outcomes.len() == expected.len()
        && report
            .outcomes
            .iter()
            .zip(expected)
            .all(|(o, p)| o.posture == *p && o.handed_over())
        && !report.object_fell()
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
