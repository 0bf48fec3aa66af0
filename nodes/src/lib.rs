//! The hand-over suite's ROS 2 nodes — thin adapters from topics to `hsr_handover` — and
//! the `handover` CLI.
//!
//! Each node is a module with `NAME`, a `Params` struct (its ROS parameters, see `params/`),
//! `async fn run(args, dds)` and `main()`, which its binary in `src/bin/` calls ([`node_main`]
//! over `run`).
//! `handover demo` runs the same `run` functions in one process, each node on its own DDS
//! participant (like a ROS 2 component container).

// `!(x > 0.0)` is deliberate: it also rejects NaN parameters and inputs.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

pub mod bag_tools;
pub mod cli;
pub mod context_estimator;
pub mod convert;
pub mod demo;
pub mod dmp_executor;
pub mod fake_hsr;
pub mod handover_client;
pub mod handover_policy;
pub mod launch;
pub mod ros;
pub mod share;
pub mod topics;

use std::{future::Future, process::ExitCode};

pub use ros::{DdsOptions, RosArgs};

/// Why a node stopped.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Args(#[from] ros::args::ArgsError),
    #[error(transparent)]
    Session(#[from] ros::SessionError),
    #[error("configuration: {0}")]
    Config(String),
}

/// `main` of a node binary: parses `--ros-args`, reads `ROS_DOMAIN_ID` /
/// `ROS_LOCALHOST_ONLY`, runs the node until Ctrl-C or SIGTERM.
///
/// Each node module calls it in its own non-generic `main()`, which its binary calls: so the
/// node's async code is compiled once, in this library, and the binary only links (called
/// from `src/bin/`, each binary compiled its own copy, 15–27 s apiece in release).
pub fn node_main<F, Fut>(name: &str, run: F) -> ExitCode
where
    F: FnOnce(RosArgs, DdsOptions) -> Fut,
    Fut: Future<Output = Result<(), NodeError>>,
{
    let args = match RosArgs::parse(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("[ERROR] [{name}]: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(extra) = args.rest.first() {
        if extra == "-h" || extra == "--help" {
            println!("usage: {name} [--ros-args [--params-file FILE] [-p NAME:=VALUE] [-r FROM:=TO] [--log-level LEVEL]]\nEnvironment: ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 (or ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).");
            return ExitCode::SUCCESS;
        }
        eprintln!(
            "[ERROR] [{name}]: unexpected argument {extra:?} (node options go after --ros-args)"
        );
        return ExitCode::from(2);
    }
    let dds = match DdsOptions::from_env() {
        Ok(d) => d,
        Err(e) => {
            eprintln!("[ERROR] [{name}]: {e}");
            return ExitCode::from(2);
        }
    };
    let rt = match runtime() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("[ERROR] [{name}]: {e}");
            return ExitCode::FAILURE;
        }
    };
    rt.block_on(async move {
        tokio::select! {
            r = run(args, dds) => match r {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => { eprintln!("[FATAL] [{name}]: {e}"); ExitCode::FAILURE }
            },
            _ = shutdown_signal() => { eprintln!("[INFO] [{name}]: shutting down"); ExitCode::SUCCESS }
        }
    })
}

/// The async runtime of every binary: two workers (the HSR's PC and the test machine have
/// few cores to spare).
pub fn runtime() -> Result<tokio::runtime::Runtime, String> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the async runtime: {e}"))
}

/// Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => return std::future::pending().await,
            };
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {},
            _ = term.recv() => {},
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
