//! What a fresh ROS 2 peer meets when it talks to the suite: rclpy (Jazzy, Fast DDS, from
//! `.venv-ros`, installed by scripts/test.sh) starts `HANDOVER_BENCH_RUNS` fresh participants
//! (default 100) against the real `fake_hsr` on a private loopback domain:
//! - `ros2 param get`: wait for `/fake_hsr/get_parameters`, then the first call's answer time
//!   (median, p99, worst, share over 100 ms);
//! - `ros2 topic pub --once`: a reliable publisher that waits for a matched subscriber, then
//!   0 or 100 ms, publishes once and leaves; the share a Rust subscriber (the suite's QoS) gets.
//!
//! The targets (issue 11): first call p99 <= 100 ms, one-shot delivery 100 %. What limits it
//! is in RustDDS (see the README's Known limits).
//! Run: `cargo bench -p hsr_handover_benches --bench ros2_discovery`.

use hsr_handover_msgs::std_msgs::String as StringMsg;
use hsr_handover_nodes::{
    fake_hsr,
    ros::{params::NoParams, qos, RosArgs, RosNode},
    DdsOptions,
};
use hsr_handover_tests::{collect, median_and_p99, private_domain, rclpy, ros_args};

fn python(dds: &DdsOptions, args: &[String]) -> String {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = rclpy(dds, "tests/python/ros2_discovery.py", &args)
        .output()
        .expect("the rclpy interpreter starts");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn main() {
    let runs: usize = std::env::var("HANDOVER_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async move {
        let dds = private_domain(44);
        let _hsr = tokio::spawn(fake_hsr::run(ros_args(&[]), dds.clone()));
        let (mut h, _): (RosNode, NoParams) =
            RosNode::start("discovery_bench", &RosArgs::default(), &dds).unwrap();
        let got = collect(
            h.subscription::<StringMsg>("/discovery_probe", qos::reliable(10))
                .unwrap(),
        );
        tokio::time::sleep(std::time::Duration::from_secs(1)).await;

        let n = runs.to_string();
        let py_dds = dds.clone();
        let text = tokio::task::spawn_blocking(move || {
            python(&py_dds, &["services".into(), n, "fake_hsr".into()])
        })
        .await
        .unwrap();
        let rows: Vec<serde_json::Value> = text
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect();
        let calls: Vec<f64> = rows
            .iter()
            .filter(|r| r["answered"] == true)
            .map(|r| r["first_call_s"].as_f64().unwrap() * 1e3)
            .collect();
        let unanswered = rows.len() - calls.len();
        let (dmed, dp99) = median_and_p99(
            rows.iter()
                .map(|r| r["discovered_s"].as_f64().unwrap() * 1e3)
                .collect(),
        );
        println!(
            "fresh rclpy client until the service is available (wait_for_service): median {dmed:.0} ms, p99 {dp99:.0} ms"
        );
        let slow = calls.iter().filter(|&&c| c > 100.0).count();
        let worst = calls.iter().cloned().fold(0.0, f64::max);
        let (med, p99) = median_and_p99(calls.clone());
        println!(
            "first get_parameters call of a fresh rclpy client ({} tries): median {med:.1} ms, p99 {p99:.1} ms, worst {worst:.0} ms, {slow} over 100 ms, {unanswered} unanswered in 10 s",
            rows.len()
        );

        for delay in [0, 100] {
            let n = runs.to_string();
            let dds = dds.clone();
            let text = tokio::task::spawn_blocking(move || {
                python(
                    &dds,
                    &[
                        "oneshot".into(),
                        n,
                        "/discovery_probe".into(),
                        delay.to_string(),
                    ],
                )
            })
            .await
            .unwrap();
            let sent: Vec<String> = text
                .lines()
                .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
                .filter_map(|r| r["published"].as_str().map(str::to_string))
                .collect();
            // a late sample arrives at the next heartbeat of a writer that is already gone:
            // give it the peers' 3 s heartbeat period
            tokio::time::sleep(std::time::Duration::from_secs(4)).await;
            let received: std::collections::BTreeSet<String> = got
                .lock()
                .unwrap()
                .iter()
                .map(|(_, m)| m.data.clone())
                .collect();
            let delivered = sent.iter().filter(|s| received.contains(*s)).count();
            println!(
                "one-shot publishes from fresh rclpy participants ({delay} ms after matching, then gone): {delivered}/{} delivered to the Rust subscriber",
                sent.len()
            );
        }
    });
}
