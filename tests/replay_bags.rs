//! Replaying the suite's scenario bags (`bags/<name>/`, written by `handover bag synth`)
//! through context_estimator + handover_policy + dmp_executor + fake_hsr over DDS (private
//! loopback domains), the way an operator tests the suite, and comparing what was recorded
//! on the output topics with the bag's `scenario.yaml`:
//! - the posture sequence published on `/handover/receiver_context`,
//! - the posture of every plan on `/handover/plan` (and how many there were),
//! - that no arm or base command with points is sent while the receiver is unknown or lost,
//!   and that the executor holds once it is (every replay ends with the receiver lost: the
//!   detections stop).

use hsr_handover::handover::report;
use hsr_handover::motion::{
    kinematics::HsrKinematics, limiters::SpeedSeparation, poses::NamedPose,
};
use hsr_handover::{
    io::bag::BagReader,
    perception::posture::Posture,
    perception::scenario::{self, Scenario},
};
use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecuteHandoverFeedback as Phase, HandoverPlan, ReceiverContext},
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::demo::{self, DemoOptions};
use hsr_handover_tests::{private_domain, repo};

/// A command may still be on its way when the receiver is declared lost (the executor and
/// the recorder receive the context at about the same time) (s).
const GRACE: f64 = 0.25;

/// The executor's monitoring loop (which streams the rolling horizon in the shipped stream
/// mode) runs in wall time at 20 Hz: on simulated time at `rate` x, one more window may
/// follow the loss by up to a tick, `rate / 20` simulated seconds.
fn grace(rate: f64) -> f64 {
    GRACE + rate / 20.0
}

/// The replays run on simulated time (every node with `use_sim_time`, `/clock` from the
/// bag) at this many times real time; the outcomes must be those of real time.
/// `HSR_SIM_RATE` overrides it (all pass at 20×, measured 2026-12-15).
const SIM_RATE: f64 = 5.0;

fn merged(ps: impl IntoIterator<Item = Posture>) -> Vec<Posture> {
    let mut out: Vec<Posture> = vec![];
    for p in ps {
        if out.last() != Some(&p) && !(out.is_empty() && p == Posture::Unknown) {
            out.push(p);
        }
    }
    out
}

fn posture(v: u8) -> Posture {
    Posture::from_msg(v).unwrap_or(Posture::Unknown)
}

async fn replay(name: &str, offset: u16) {
    let input = repo(&format!("bags/{name}"));
    let text = std::fs::read_to_string(input.join("scenario.yaml"))
        .unwrap_or_else(|e| panic!("bags/{name}/scenario.yaml: {e}"));
    let s: Scenario = serde_yaml::from_str(&text).expect("scenario.yaml parses");
    assert_eq!(
        Some(&s),
        scenario::by_name(name).as_ref(),
        "bags/{name} is what `handover bag synth --scenario {name}` writes (regenerate it)"
    );
    let expected = s.expected.clone().expect("an expected outcome");
    let out = std::env::temp_dir().join(format!("hsr_replay_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = DemoOptions {
        out: out.clone(),
        input,
        domain: private_domain(offset).domain_id,
        settle: expected.settle,
        verbose: false,
        // the receiver never takes the object: the robot presents and follows them
        receiver: "never_pulls".into(),
        start_pose: NamedPose::Carry,
        receivers: None,
        receiver_name: String::new(),
        world: None,
    };
    let rate = std::env::var("HSR_SIM_RATE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(SIM_RATE);
    let run = demo::run_demo_at(&opts, demo::Replay::sim_time(rate))
        .await
        .unwrap_or_else(|e| panic!("{name}: the suite runs: {e}"));

    let bag = BagReader::open(&out).expect("the recorded bag opens");
    let secs = |ns: u64| ns as f64 * 1e-9;
    let contexts: Vec<(f64, Posture)> = bag
        .read_topic::<ReceiverContext>("/handover/receiver_context")
        .expect("contexts recorded")
        .into_iter()
        .map(|(t, c)| (secs(t), posture(c.posture)))
        .collect();
    let plans: Vec<(f64, HandoverPlan)> = bag
        .read_topic::<HandoverPlan>("/handover/plan")
        .map(|v| v.into_iter().map(|(t, p)| (secs(t), p)).collect())
        .unwrap_or_default();
    let mut commands: Vec<(f64, String, JointTrajectory)> = vec![];
    for topic in [
        "/arm_trajectory_controller/joint_trajectory",
        "/omni_base_controller/joint_trajectory",
    ] {
        if let Ok(v) = bag.read_topic::<JointTrajectory>(topic) {
            commands.extend(v.into_iter().map(|(t, m)| (secs(t), topic.to_string(), m)));
        }
    }
    let postures = merged(contexts.iter().map(|c| c.1));
    let plan_postures: Vec<Posture> = plans.iter().map(|p| posture(p.1.context.posture)).collect();
    println!(
        "{name}: contexts {postures:?} ({} messages), plans {plan_postures:?}, {} commands with points",
        contexts.len(),
        commands.iter().filter(|c| !c.2.points.is_empty()).count()
    );
    // When the replay ends the detections stop: the receiver is lost as far as the suite can
    // tell, and that must be reported too.
    let mut want = expected.postures.clone();
    if want.last() != Some(&Posture::Unknown) {
        want.push(Posture::Unknown);
    }
    assert_eq!(
        postures, want,
        "{name}: posture sequence (then lost at the end)"
    );
    assert_eq!(
        merged(plan_postures.iter().copied()),
        expected.plans,
        "{name}: plan per context"
    );
    assert!(
        plans.len() >= expected.min_plans,
        "{name}: {} plans, expected at least {}",
        plans.len(),
        expected.min_plans
    );
    // Every plan is for a context the estimator published (same detection stamp, same
    // posture; recording order across topics is not delivery order, so match by stamp).
    let published: Vec<(i64, Posture)> = bag
        .read_topic::<ReceiverContext>("/handover/receiver_context")
        .unwrap()
        .into_iter()
        .map(|(_, c)| (c.header.stamp.to_nanos(), posture(c.posture)))
        .collect();
    for (t, p) in &plans {
        let key = (
            p.context.header.stamp.to_nanos(),
            posture(p.context.posture),
        );
        assert!(
            key.1 != Posture::Unknown && published.contains(&key),
            "{name}: plan at {t} for a context that was not published: {key:?}"
        );
    }
    // No motion command while the receiver is unknown (beyond the grace time).
    let mut moved = 0;
    for (t, topic, m) in &commands {
        if m.points.is_empty() {
            continue;
        }
        moved += 1;
        if is_stop(m) || is_retreat(topic, m) {
            continue; // stopping and going back is what an unknown receiver must cause
        }
        let Some(k) = contexts.iter().rposition(|c| c.0 <= *t) else {
            panic!("{name}: {topic} command at {t} before any context");
        };
        if contexts[k].1 == Posture::Unknown {
            let mut start = k;
            while start > 0 && contexts[start - 1].1 == Posture::Unknown {
                start -= 1;
            }
            // after the stop the loss caused, the retreat (streamed in windows in stream
            // mode, which end short of the carry pose)
            let stopped_since = commands
                .iter()
                .any(|(s, _, c)| is_stop(c) && *s >= contexts[start].0 && s <= t);
            if stopped_since {
                continue;
            }
            assert!(
                t - contexts[start].0 <= grace(rate),
                "{name}: {topic} command with {} points {:.2} s after the receiver became unknown",
                m.points.len(),
                t - contexts[start].0
            );
        }
    }
    assert!(moved > 0, "{name}: the robot was commanded to hand over");
    {
        // The loss was acted on: the executor sent a stop (one point at rest) after it.
        let lost_at = contexts
            .iter()
            .rposition(|c| c.1 != Posture::Unknown)
            .map(|k| contexts[k + 1].0)
            .expect("a known posture before the loss");
        assert!(
            commands.iter().any(|(t, _, m)| *t >= lost_at && is_stop(m)),
            "{name}: the executor holds when the receiver is lost"
        );
    }
    report_shows_each_goal(name, &bag, run.outcomes.len());
    let _ = std::fs::remove_dir_all(&out);
}

/// `handover report`'s page of a replay: one section per goal sent, each that ended with its
/// episode (the outcome the run reported), and the hand's speed wherever it approached.
fn report_shows_each_goal(name: &str, bag: &BagReader, goals: usize) {
    let kin = HsrKinematics::default_model();
    let speed = SpeedSeparation::default();
    let traces = match report::traces(bag, &kin, &speed) {
        Ok((t, skipped)) => {
            assert_eq!(
                skipped, 0,
                "{name}: every message of the report's topics decodes"
            );
            t
        }
        Err(e) => panic!("{name}: no report: {e}"),
    };
    // every goal that ended has its section with its episode; a goal sent after the last
    // loss may still be waiting when the replay ends (its section says it has no result)
    let ended = traces.iter().filter(|t| t.episode.is_some()).count();
    assert_eq!(
        ended, goals,
        "{name}: one section with an episode per goal that ended"
    );
    assert!(
        traces.iter().rev().skip(1).all(|t| t.episode.is_some()),
        "{name}: only the last goal may still be running at the end"
    );
    for t in &traces {
        let reason = t
            .episode
            .as_ref()
            .map_or("still running", |e| e.reason.as_str());
        assert!(
            !t.distance_to_point.is_empty() && !t.phases.is_empty(),
            "{name}: {reason}"
        );
        if t.phases.iter().any(|(_, p)| *p == Phase::APPROACHING) {
            assert!(
                !t.hand_speed.is_empty(),
                "{name}: the approach's speed is shown"
            );
        }
    }
    let page = report::html(name, &traces, 0).expect("the page renders");
    assert_eq!(
        page.matches("<section class=\"handover\"").count(),
        traces.len(),
        "{name}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn receiver_standing() {
    replay("receiver_standing", 30).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn receiver_sitting() {
    replay("receiver_sitting", 31).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn receiver_lying() {
    replay("receiver_lying", 32).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn posture_change_during_handover() {
    replay("posture_change_during_handover", 33).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn receiver_moving() {
    replay("receiver_moving", 34).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn receiver_lost() {
    replay("receiver_lost", 35).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn detections_with_clutter() {
    replay("detections_with_clutter", 36).await;
}

/// Every scenario the generators know (boxes and REP 155 bodies) has its bag in `bags/`.
#[test]
fn every_scenario_has_its_bag() {
    let bodies = hsr_handover::perception::body_scenarios::all();
    let boxes = scenario::NAMES
        .iter()
        .map(|n| (*n, "/person_detections_3d"));
    for (name, topic) in boxes.chain(bodies.iter().map(|b| (b.name, "/humans/bodies/tracked"))) {
        let dir = repo(&format!("bags/{name}"));
        let bag = BagReader::open(&dir).unwrap_or_else(|e| panic!("bags/{name}: {e}"));
        assert!(bag.topic(topic).is_ok(), "{name}");
        assert!(dir.join("scenario.yaml").exists(), "{name}");
    }
}

/// The executor's stop command: one point at rest (any joint_trajectory_controller decelerates
/// to it), or an empty trajectory.
fn is_stop(m: &JointTrajectory) -> bool {
    match &m.points[..] {
        [] => true,
        [p] => p.velocities.iter().all(|v| *v == 0.0),
        _ => false,
    }
}

/// The retreat after a stop: a joint-space move ending at the carry pose (the arm) or where
/// the base started (the origin, in the demo).
fn is_retreat(topic: &str, m: &JointTrajectory) -> bool {
    let Some(last) = m.points.last() else {
        return false;
    };
    let target: &[f64] = if topic.starts_with("/arm") {
        &[0.05, -0.7, 0.0, -0.87, 0.0]
    } else {
        &[0.0, 0.0, 0.0]
    };
    last.positions.len() == target.len()
        && last
            .positions
            .iter()
            .zip(target)
            .all(|(a, b)| (a - b).abs() < 1e-6)
        && last.velocities.iter().all(|v| *v == 0.0)
}

/// A ROS4HRI scenario bag (`bags/ros4hri_*`, `handover bag synth --scenario ros4hri_*`)
/// played on simulated time at 4x into context_estimator (`input:=ros4hri`) and
/// handover_policy (`plan_without_task`), as an operator replays a detector's recording:
/// the receiver's posture sequence (a lost body unknown, found again), their stature in the
/// published context within 5 cm (unknown if never seen standing), the plans at the height
/// anthropometry gives their body (standing: 0.588 of stature, within 3 cm), and a hand
/// held out met within 5 cm. The bags' robot rests at the `odom` origin (`/tf_static`).
async fn replay_ros4hri(name: &str, offset: u16) {
    use hsr_handover::perception::body_scenarios::{self, BodyExpectation};
    use hsr_handover_nodes::{
        bag_tools::{play, PlayOptions},
        context_estimator, handover_policy,
        ros::{params::NoParams, qos, RosArgs, RosNode},
    };
    use hsr_handover_tests::{collect, ros_args};
    let input = repo(&format!("bags/{name}"));
    let text = std::fs::read_to_string(input.join("scenario.yaml"))
        .unwrap_or_else(|e| panic!("bags/{name}/scenario.yaml: {e}"));
    let want: BodyExpectation = serde_yaml::from_str(&text).expect("scenario.yaml parses");
    assert_eq!(
        Some(&want),
        body_scenarios::by_name(name)
            .map(|s| s.expectation())
            .as_ref(),
        "bags/{name} is what `handover bag synth --scenario {name}` writes (regenerate it)"
    );
    let dds = private_domain(offset);
    let sim = ["use_sim_time:=true"];
    tokio::spawn(context_estimator::run(
        ros_args(&[sim[0], "input:=ros4hri"]),
        dds.clone(),
    ));
    tokio::spawn(handover_policy::run(
        ros_args(&[sim[0], "plan_without_task:=true"]),
        dds.clone(),
    ));
    let (mut node, _): (RosNode, NoParams) =
        RosNode::start("ros4hri_replay", &RosArgs::default(), &dds).unwrap();
    let contexts = collect(
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(100))
            .unwrap(),
    );
    let plans = collect(
        node.subscription::<HandoverPlan>("/handover/plan", qos::reliable(100))
            .unwrap(),
    );
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    let opts = PlayOptions {
        rate: 4.0,
        clock_hz: Some(100.0),
        ..PlayOptions::default()
    };
    play(&mut node, &input, &opts).await.expect("the bag plays");
    tokio::time::sleep(std::time::Duration::from_millis(500)).await;
    let contexts: Vec<ReceiverContext> = contexts
        .lock()
        .unwrap()
        .iter()
        .map(|c| c.1.clone())
        .collect();
    let plans: Vec<HandoverPlan> = plans.lock().unwrap().iter().map(|p| p.1.clone()).collect();
    let label = |c: &ReceiverContext, l: &str| {
        c.context_labels
            .iter()
            .position(|x| x == l)
            .map_or(f64::NAN, |i| c.context[i])
    };
    // the posture sequence, without the unknown before the first report and after the end
    let mut seq = merged(contexts.iter().map(|c| posture(c.posture)));
    while seq.first() == Some(&Posture::Unknown) {
        seq.remove(0);
    }
    while seq.last() == Some(&Posture::Unknown) {
        seq.pop();
    }
    let last_known = contexts
        .iter()
        .rev()
        .find(|c| c.posture != ReceiverContext::POSTURE_UNKNOWN)
        .expect("a receiver was reported");
    let stature = label(last_known, "stature");
    println!(
        "{name}: postures {seq:?}, stature {stature:.3} m (true {:?}), {} contexts, {} plans",
        want.stature,
        contexts.len(),
        plans.len()
    );
    assert_eq!(seq, want.postures, "{name}: posture sequence");
    match want.stature {
        Some(s) => assert!(
            (stature - s).abs() <= 0.05,
            "{name}: stature {stature} for {s}"
        ),
        None => assert!(
            stature.is_nan(),
            "{name}: stature {stature}, never seen standing"
        ),
    }
    assert!(!plans.is_empty(), "{name}: planned for");
    for p in &plans {
        let s = label(&p.context, "stature");
        if p.context.posture == ReceiverContext::POSTURE_STANDING
            && s.is_finite()
            && label(&p.context, "reaching_out") != 1.0
        {
            let target = 0.588 * s.clamp(1.0, 2.0);
            assert!(
                (p.goal.z - target).abs() <= 0.03,
                "{name}: a standing receiver of {s:.2} m planned for at {:.3} m (target {target:.3} m)",
                p.goal.z
            );
        }
    }
    if let Some(h) = want.hand {
        let met = plans.iter().any(|p| {
            ((p.goal.x - h[0]).powi(2) + (p.goal.y - h[1]).powi(2) + (p.goal.z - h[2]).powi(2))
                .sqrt()
                <= 0.05
        });
        assert!(met, "{name}: no plan at the hand held out at {h:?}");
    } else {
        assert!(
            contexts.iter().all(|c| label(c, "reaching_out") != 1.0),
            "{name}: a reach reported where there is none"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_child() {
    replay_ros4hri("ros4hri_child", 80).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_tall_adult() {
    replay_ros4hri("ros4hri_tall_adult", 81).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_wheelchair() {
    replay_ros4hri("ros4hri_wheelchair", 82).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_reaching_out() {
    replay_ros4hri("ros4hri_reaching_out", 83).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_two_bodies() {
    replay_ros4hri("ros4hri_two_bodies", 84).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn ros4hri_lost_and_found() {
    replay_ros4hri("ros4hri_lost_and_found", 85).await;
}
