//! Helpers shared by the integration tests: private loopback DDS domains and waiting.

use std::{future::Future, time::Duration};

/// A DDS domain only this test uses (tests run in parallel in one process; each picks its
/// own id, and every participant is restricted to the loopback interface).
pub fn private_domain(offset: u16) -> hsr_handover_nodes::DdsOptions {
    // 120..=170 is outside the range `handover demo` picks by default (60..99).
    hsr_handover_nodes::DdsOptions::loopback(120 + offset)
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
pub fn straight_plan(
    goal: [f64; 3],
    tau: f64,
    stamp: hsr_handover_msgs::builtin_interfaces::Time,
) -> hsr_handover_msgs::hsr_handover_msgs::HandoverPlan {
    use hsr_handover_msgs::{
        geometry_msgs::Point,
        hsr_handover_msgs::{HandoverPlan, ReceiverContext},
        std_msgs::Header,
    };
    HandoverPlan {
        header: Header::new("base_footprint", stamp),
        context: ReceiverContext {
            posture: ReceiverContext::POSTURE_STANDING,
            confidence: 1.0,
            ..Default::default()
        },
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
