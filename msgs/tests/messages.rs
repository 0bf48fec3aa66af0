//! The interface package's integration tests in one test binary: each file is a module named
//! after what it checks, sharing the sample values of `common`. One binary instead of three
//! compiles the samples of every type once (they were most of this package's test build).
//! Run one file's tests with `cargo test --release -p hsr_handover_msgs --test messages layout::`.

#[macro_use]
mod common;

#[path = "cdr_roundtrip.rs"]
mod cdr_roundtrip;
#[path = "layout.rs"]
mod layout;
#[path = "real_bags.rs"]
mod real_bags;
