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

/// Path in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}
