//! One round of the learning loop over DDS with the real nodes: the fake HSR's receiver is a
//! person of a population (they like the object higher and nearer to them than the policy
//! puts it), the policy node explores, every goal's episode is recorded in a bag, `handover
//! improve` makes a new policy from the bag, and an operator sets it live (`ros2 param set`
//! from rclpy): the next plan and episode name the new version; a bad file is refused with
//! its reason and the old one taken back (rollback).

use std::time::Duration;

use hsr_handover_msgs::hsr_handover_msgs::{
    ExecuteHandoverGoal, ExecuteHandoverResult as R, HandoverEpisode, HandoverPlan,
};
use hsr_handover_nodes::{
    bag_tools::Recorder,
    dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, qos, RosArgs, RosNode},
    topics::SUITE_TOPICS,
};
use hsr_handover_tests::{
    collect, perceive_training_receiver, private_domain, rclpy, repo, ros_args, Operator,
};

/// A standing person at the training receiver's place who likes the object 10 cm nearer to
/// them and 10 cm higher than the shipped policy's (0.4, 0.078, 1.0) m.
const POPULATION: &str = "receivers:
  - name: likes_it_higher
    posture: standing
    height: 1.85
    position: [1.0, 0.078]
    preferred: {toward_robot: 0.5, sideways: 0.0, height: 1.1}
    reach_time: {base: 0.3, per_m: 4.0}
    max_distance: 0.3
";

const GOALS: usize = 3;

/// Sets a string parameter from rclpy; panics unless the answer is `expect` (`ok` or
/// `refused`).
async fn ros2_param_set(
    dds: &hsr_handover_nodes::DdsOptions,
    name: &str,
    value: &str,
    expect: &str,
) -> String {
    let mut cmd = rclpy(
        dds,
        "tests/python/ros2_peer.py",
        &["set", "/handover_policy", name, value, expect],
    );
    let out = tokio::task::spawn_blocking(move || cmd.output())
        .await
        .expect("the peer ran")
        .expect("the rclpy interpreter starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "ros2 param set {name} {value}:\n{text}"
    );
    println!("{text}");
    text
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_round_of_learning_over_dds_improves_the_policy_and_it_is_set_live() {
    let dds = private_domain(67);
    let dir = std::env::temp_dir().join(format!("hsr_learning_round_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let population = dir.join("population.yaml");
    std::fs::write(&population, POPULATION).unwrap();
    let shipped = repo("params/models/handover_policy.yaml");
    let bag = dir.join("round_0");

    for (name, params) in [
        ("dmp_executor", vec![]),
        (
            "handover_policy",
            vec![
                "exploration:=1.0".to_string(),
                "exploration_seed:=7".to_string(),
                format!("policy_file:={}", shipped.display()),
            ],
        ),
        (
            "fake_hsr",
            vec![
                "receiver.position:=[1.0, 0.078]".to_string(),
                format!("receiver.receivers_file:={}", population.display()),
            ],
        ),
    ] {
        let refs: Vec<&str> = params.iter().map(String::as_str).collect();
        let (args, d) = (ros_args(&refs), dds.clone());
        match name {
            "dmp_executor" => drop(tokio::spawn(
                async move { dmp_executor::run(args, d).await },
            )),
            "handover_policy" => drop(tokio::spawn(
                async move { handover_policy::run(args, d).await },
            )),
            _ => drop(tokio::spawn(async move { fake_hsr::run(args, d).await })),
        }
    }
    let (mut h, _): (RosNode, NoParams) =
        RosNode::start("learning_round_operator", &RosArgs::default(), &dds).unwrap();
    let perception = perceive_training_receiver(&mut h);
    let recorder = Recorder::start(&mut h, &bag, SUITE_TOPICS).expect("a recorder");
    let plans = collect(
        h.subscription::<HandoverPlan>("/handover/plan", qos::reliable(10))
            .unwrap(),
    );
    let episodes = collect(
        h.subscription::<HandoverEpisode>("/handover/episodes", qos::history(qos::EPISODE_HISTORY))
            .unwrap(),
    );
    let gripper = h
        .publisher::<hsr_handover_msgs::trajectory_msgs::JointTrajectory>(
            "/gripper_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap();
    let operator = Operator::new(&mut h);
    // the operator puts the next object into the gripper (closing the empty gripper loads it)
    let reload = || {
        let _ = gripper.publish(hsr_handover_msgs::trajectory_msgs::JointTrajectory {
            header: Default::default(),
            joint_names: vec![hsr_handover::handover::task::GRIPPER_JOINT.into()],
            points: vec![hsr_handover_nodes::convert::point_msg(
                1.3,
                vec![0.0],
                vec![0.0],
            )],
        });
    };
    let mut outcomes = Vec::new();
    for _ in 0..GOALS {
        let r = operator
            .result_once_ready(ExecuteHandoverGoal::default(), 90.0)
            .await;
        println!("round 0: {} ({})", R::outcome_name(r.outcome), r.reason);
        outcomes.push(r.outcome);
        reload();
        tokio::time::sleep(Duration::from_millis(1500)).await;
    }
    // the operator rates the last one (`handover rate --last 2`): a follow-up record of
    // that goal carries it, and so does the bag
    let last_goal = episodes
        .lock()
        .unwrap()
        .last()
        .expect("episodes")
        .1
        .goal_id
        .clone();
    let rated = hsr_handover_nodes::cli::learn::rate_on(&dds, "", 2, Duration::from_secs(20))
        .await
        .expect("handover rate runs");
    assert_eq!(rated.as_deref(), Some(last_goal.as_str()));
    recorder.finish().expect("the bag is written");
    let (in_bag, refused) = hsr_handover::learning::episodes::read_bags(&[bag.as_path()]);
    assert!(refused.is_empty(), "{refused:?}");
    assert_eq!(
        in_bag.len(),
        GOALS,
        "the follow-up record replaces its goal's first one"
    );
    assert!(in_bag
        .iter()
        .any(|e| e.goal_id == last_goal && e.rated && e.rating == 2));
    assert!(
        outcomes.iter().all(|o| [R::HANDED_OVER, R::NOT_TAKEN].contains(o)),
        "every explored hand-over was taken or not taken by the receiver, none failed: {outcomes:?}"
    );
    let old_version = {
        let p = plans.lock().unwrap();
        let v = p
            .last()
            .expect("plans were published")
            .1
            .policy_version
            .clone();
        assert!(!v.is_empty());
        assert!(
            p.iter().all(|(_, p)| p.policy_version == v
                && p.exploration.len() == p.omega.len()
                && p.exploration.iter().any(|d| *d != 0.0)),
            "every plan names the shipped policy and carries its exploration draw"
        );
        v
    };
    {
        let e = episodes.lock().unwrap();
        assert_eq!(
            e.len(),
            GOALS + 1,
            "one episode per goal, and the rated one again"
        );
        assert!(e
            .iter()
            .all(|(_, e)| e.policy_version == old_version && !e.omega.is_empty()));
    }

    // `handover improve --episodes BAG --policy IN -o OUT`, as the operator runs it
    let out = dir.join("improved.yaml");
    let report = dir.join("report.json");
    let argv: Vec<String> = [
        "handover",
        "improve",
        "--episodes",
        bag.to_str().unwrap(),
        "--policy",
        shipped.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let code = tokio::task::spawn_blocking(move || {
        let m = hsr_handover_nodes::cli::command().get_matches_from(argv);
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        hsr_handover_nodes::cli::run(&m, &rt).map_err(|e| format!("{e:?}"))
    })
    .await
    .unwrap()
    .expect("handover improve runs");
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    println!("{report:#}");
    assert_eq!(report["parent_version"], old_version.as_str());
    assert_eq!(report["episodes_used"], GOALS);
    let new_version = report["version"].as_str().unwrap().to_string();
    assert_ne!(new_version, old_version);
    assert!(
        report["largest_point_move_m"].as_f64().unwrap()
            <= report["bound_m"].as_f64().unwrap() + 1e-9
    );

    // set live, then the next plan and episode are the new version's
    ros2_param_set(&dds, "policy_file", out.to_str().unwrap(), "ok").await;
    let r = operator
        .result_once_ready(ExecuteHandoverGoal::default(), 90.0)
        .await;
    assert!(
        [R::HANDED_OVER, R::NOT_TAKEN].contains(&r.outcome),
        "{}",
        r.reason
    );
    assert_eq!(
        plans.lock().unwrap().last().unwrap().1.policy_version,
        new_version,
        "the plan after the set names the new version"
    );
    hsr_handover_tests::wait_for(10.0, "the new version's episode", || {
        episodes
            .lock()
            .unwrap()
            .last()
            .is_some_and(|(_, e)| e.policy_version == new_version)
    })
    .await;
    // a bad file is refused with its reason and changes nothing; rollback is one set
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "frame: base_footprint\n").unwrap();
    let refused = ros2_param_set(&dds, "policy_file", bad.to_str().unwrap(), "refused").await;
    assert!(
        refused.contains("bad.yaml"),
        "the refusal names the file: {refused}"
    );
    ros2_param_set(&dds, "policy_file", shipped.to_str().unwrap(), "ok").await;
    perception.abort();
    let _ = std::fs::remove_dir_all(&dir);
}
