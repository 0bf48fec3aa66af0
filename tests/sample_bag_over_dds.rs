//! The shared sample bag `../shared/bags/posture_detections_sample` (written by Python
//! rosbags) replayed through the suite over DDS on simulated time at 5× real time, scored
//! against its `ground_truth.json`. Its own test binary: the estimator filters on the node's clock, so
//! this replay is not run next to the other replays (which would share the two cores).

use hsr_handover::motion::poses::NamedPose;
use hsr_handover::{io::bag::BagReader, perception::posture::Posture};
use hsr_handover_msgs::hsr_handover_msgs::ReceiverContext;
use hsr_handover_nodes::demo::{self, DemoOptions};
use hsr_handover_tests::{private_domain, repo};

fn posture(v: u8) -> Posture {
    Posture::from_msg(v).unwrap_or(Posture::Unknown)
}

/// The sample bag written by Python rosbags (`../shared/bags/posture_detections_sample`),
/// replayed through the suite on simulated time at 5× (at real time: 505 of 508 frames
/// right, here 506; 44 s against 12 s): the contexts the node published, indexed
/// by the detection stamp each carries, meet the criteria against the bag's
/// `ground_truth.json` (>= 97 % of scored frames, one change per true change, each within
/// 0.5 s of the end of its transition).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn sample_bag_through_the_node_meets_the_criteria() {
    use hsr_handover::perception::scoring::{score, Truth};
    let input = repo("../shared/bags/posture_detections_sample");
    let (truth, t0) = Truth::from_json_file(&input.join("ground_truth.json"))
        .unwrap_or_else(|e| panic!("the sample's ground truth is needed: {e}"));
    let out = std::env::temp_dir().join(format!("hsr_replay_sample_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = DemoOptions {
        out: out.clone(),
        input: input.clone(),
        domain: private_domain(38).domain_id,
        settle: 1.0,
        verbose: false,
        // the receiver never takes the object: the robot presents and follows them
        receiver: "never_pulls".into(),
        start_pose: NamedPose::Carry,
        receivers: None,
        receiver_name: String::new(),
        world: None,
    };
    demo::run_demo_at(&opts, demo::Replay::sim_time(5.0))
        .await
        .expect("the suite runs");
    let recorded = BagReader::open(&out).expect("the recorded bag opens");
    // (receive time ns, detection stamp s, posture)
    let mut contexts: Vec<(u64, f64, Posture)> = recorded
        .read_topic::<ReceiverContext>("/handover/receiver_context")
        .expect("contexts recorded")
        .into_iter()
        .map(|(log, c)| (log, c.header.stamp.to_secs_f64() - t0, posture(c.posture)))
        .collect();
    // The replay ends with the detections stopping: the node then reports the receiver lost,
    // stamped with the last detection it saw. Contexts received after the last replayed
    // detection are that loss, after the sample, not part of it.
    let last_detection = recorded
        .messages()
        .filter_map(|m| m.ok())
        .filter(|m| m.topic.starts_with("/person_detections"))
        .map(|m| m.log_time_ns)
        .max()
        .expect("the replayed detections were recorded");
    while contexts
        .last()
        .is_some_and(|c| c.2 == Posture::Unknown && c.0 > last_detection)
    {
        contexts.pop();
    }
    let contexts: Vec<(f64, Posture)> = contexts.into_iter().map(|(_, t, p)| (t, p)).collect();
    let mut frames: Vec<f64> = BagReader::open(&input)
        .unwrap()
        .messages()
        .map(|m| m.unwrap().log_time_ns as f64 * 1e-9 - t0)
        .collect();
    frames.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    assert_eq!(frames.len(), 600);
    let samples: Vec<(f64, Posture)> = frames
        .iter()
        .map(|t| {
            let p = contexts
                .iter()
                .rev()
                .find(|c| c.0 <= *t + 1e-6)
                .map(|c| c.1)
                .unwrap_or(Posture::Unknown);
            (*t, p)
        })
        .collect();
    let sc = score(&truth, &samples);
    println!("sample bag through the node over DDS: {sc}");
    sc.check(0.97, 0.5, 0.5)
        .unwrap_or_else(|e| panic!("{e}\n{sc}"));
    let _ = std::fs::remove_dir_all(&out);
}
