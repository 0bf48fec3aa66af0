//! Every integration test of this package that runs over DDS, in one test binary: each file
//! is a module named after what it tests, and each test has its own private loopback domain
//! (`tests/support`), so they run side by side as before. One binary instead of seven
//! compiles and links the DDS and message code once (the test build was the largest part of
//! the test command). Run one file's tests with `cargo test --release --test over_dds
//! executor_over_dds::`.
//!
//! libtest starts the tests in name order. The longest (`demo_over_dds`, the demo's 50 s bag
//! in real time) therefore starts among the first, so the others run beside it instead of
//! after it.

#[path = "bad_input_over_dds.rs"]
mod bad_input_over_dds;
#[path = "demo_over_dds.rs"]
mod demo_over_dds;
#[path = "executor_over_dds.rs"]
mod executor_over_dds;
#[path = "furniture_over_dds.rs"]
mod furniture_over_dds;
#[path = "handover_action_over_dds.rs"]
mod handover_action_over_dds;
#[path = "learning_over_dds.rs"]
mod learning_over_dds;
#[path = "rclpy_peers.rs"]
mod rclpy_peers;
#[path = "replay_bags.rs"]
mod replay_bags;
#[path = "sample_bag_over_dds.rs"]
mod sample_bag_over_dds;
#[path = "scan_over_dds.rs"]
mod scan_over_dds;
