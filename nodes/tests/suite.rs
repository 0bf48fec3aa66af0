//! The suite's binaries and the `handover` CLI as operators run them, as processes: one
//! test binary, each file a module named after what it tests, each test on its own private
//! loopback domain, so they run side by side. Run one file's tests with
//! `cargo test --release -p hsr_handover_nodes --test suite faults::`.

#[path = "bag_cli.rs"]
mod bag_cli;
#[path = "binaries.rs"]
mod binaries;
#[path = "cli_edges.rs"]
mod cli_edges;
#[path = "faults.rs"]
mod faults;
#[path = "fuzz_decoders.rs"]
mod fuzz_decoders;
#[path = "install.rs"]
mod install;
#[path = "launch.rs"]
mod launch;
#[path = "learn_cli.rs"]
mod learn_cli;
#[path = "rollout_cli.rs"]
mod rollout_cli;
#[path = "security.rs"]
mod security;
