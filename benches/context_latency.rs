//! Detection → published context latency over loopback DDS: a `context_estimator` node runs
//! in-process on a private domain; this harness publishes `Detection3DArray`s at 100 Hz that
//! alternate between a standing and a sitting receiver and, for every context that reports a
//! posture change (filter time constant shortened so a change takes a few frames), measures the time from publishing the detection whose stamp the context
//! carries to receiving the context. Prints median and p99; criterion reports the mean.
//! Run: `cargo bench -p hsr_handover_benches --bench context_latency`.

use std::{
    collections::HashMap,
    sync::{Arc, Mutex},
    time::{Duration, Instant},
};

use criterion::{criterion_group, criterion_main, Criterion};
use futures::StreamExt;
use hsr_handover::{perception::posture::Posture, perception::scenario};
use hsr_handover_msgs::{
    builtin_interfaces::Time, hsr_handover_msgs::ReceiverContext, vision_msgs::Detection3DArray,
};
use hsr_handover_nodes::{
    context_estimator,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{median_and_p99, private_domain};

/// One frame of each posture from the generator (3-D boxes).
fn templates() -> HashMap<Posture, Detection3DArray> {
    let s = scenario::stand_sit_lie();
    let mut out = HashMap::new();
    for f in s.frames() {
        let t = (f.t_ns - s.start_ns) as f64 * 1e-9;
        if let Some(p) = s.posture_at(t) {
            if p != Posture::Unknown && !f.d3.detections.is_empty() {
                out.entry(p).or_insert(f.d3);
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(4)
        .enable_all()
        .build()
        .unwrap();
    let dds = private_domain(40);
    let frames = templates();
    let samples: Arc<Mutex<Vec<f64>>> = Arc::default();
    let _guard = rt.enter();
    let mut args = RosArgs::default();
    args.params.push(("use_2d".into(), "false".into()));
    // A fast filter so that a change takes a few frames (more samples per second); what is
    // measured — the cost of the frame that completes a change, through DDS both ways — is
    // the same with the defaults. The instant size jump between postures is not an occlusion.
    for (k, v) in [
        ("filter.time_constant", "0.05"),
        ("filter.switch_dwell", "0.0"),
        ("evidence.occlusion_drop", "0.9"),
    ] {
        args.params.push((k.into(), v.into()));
    }
    let node_dds = dds.clone();
    let node_task = rt.spawn(async move { context_estimator::run(args, node_dds).await });
    let (mut harness, _): (RosNode, NoParams) =
        RosNode::start("latency_bench", &RosArgs::default(), &dds).unwrap();
    let publisher = harness
        .publisher::<Detection3DArray>("/person_detections_3d", qos::sensor())
        .unwrap();
    let sub = harness
        .subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
        .unwrap();
    let stream = Arc::new(tokio::sync::Mutex::new(Box::pin(sub.async_stream())));
    let sent: Arc<Mutex<HashMap<(i32, u32), Instant>>> = Arc::default();
    let mut stamp_ns: i64 = 1_000_000_000;
    let mut target = Posture::Standing;

    // One posture change: publish frames of `target` until the context reports it.
    let mut change = |rt: &tokio::runtime::Runtime| -> Option<Duration> {
        target = if target == Posture::Standing {
            Posture::Sitting
        } else {
            Posture::Standing
        };
        let deadline = Instant::now() + Duration::from_secs(10);
        rt.block_on(async {
            let mut s = stream.lock().await;
            let mut tick = tokio::time::interval(Duration::from_millis(10));
            loop {
                tokio::select! {
                    _ = tick.tick() => {
                        if Instant::now() > deadline {
                            return None;
                        }
                        stamp_ns += 10_000_000;
                        let mut m = frames[&target].clone();
                        m.header.stamp = Time::from_nanos(stamp_ns);
                        sent.lock().unwrap().insert((m.header.stamp.sec, m.header.stamp.nanosec), Instant::now());
                        let _ = publisher.publish(m);
                    }
                    Some(Ok((ctx, _))) = s.next() => {
                        let now = Instant::now();
                        if Posture::from_msg(ctx.posture) == Some(target) {
                            let at = sent.lock().unwrap().get(&(ctx.header.stamp.sec, ctx.header.stamp.nanosec)).copied();
                            if let Some(at) = at {
                                let d = now - at;
                                samples.lock().unwrap().push(d.as_secs_f64());
                                return Some(d);
                            }
                        }
                    }
                }
            }
        })
    };
    // Discovery and the first acquisition.
    std::thread::sleep(Duration::from_secs(2));
    for _ in 0..3 {
        change(&rt);
    }
    samples.lock().unwrap().clear();
    let mut g = c.benchmark_group("context_estimator_over_dds");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(30));
    g.bench_function("detection_to_context_change", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                total += change(&rt).expect("the context follows the detections");
            }
            total
        })
    });
    g.finish();
    let v = samples.lock().unwrap().clone();
    let (med, p99) = median_and_p99(v.clone());
    println!(
        "detection -> context change over loopback DDS, {} changes: median {:.3} ms, p99 {:.3} ms",
        v.len(),
        med * 1e3,
        p99 * 1e3
    );
    node_task.abort();
}

criterion_group!(benches, bench);
criterion_main!(benches);
