//! `handover launch`: starts the nodes `launch/handover.launch.xml` names, with their params
//! files, on a machine without `ros2 launch` (which does the same with ROS); stops them all on
//! Ctrl-C / SIGTERM, or when one of them exits.

use std::{collections::BTreeMap, path::PathBuf, process::ExitCode, time::Duration};

use clap::{value_parser, Arg, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::CmdResult;
use crate::launch;

pub fn commands() -> Vec<Command> {
    vec![Command::new("launch")
        .about("Start the suite's nodes as launch/handover.launch.xml says, without ROS (ROS_DOMAIN_ID etc. are passed on)")
        .arg(Arg::new("args").num_args(0..).help("launch arguments NAME:=VALUE: fake_hsr:=true, use_sim_time:=true, thread_priority:=P (SCHED_FIFO 1-99 for every node; 0 = normal), perception:=detections|ros4hri|both (the context estimator's input), params_dir:=DIR"))
        .arg(Arg::new("file").long("file").value_parser(value_parser!(PathBuf)).help("another launch file [default: the shipped launch/handover.launch.xml]")),]
}

pub fn dispatch(name: &str, a: &ArgMatches, rt: &Runtime) -> Option<CmdResult> {
    match name {
        "launch" => Some(rt.block_on(launch_cmd(a))),
        _ => None,
    }
}

async fn launch_cmd(a: &ArgMatches) -> CmdResult {
    let mut args = BTreeMap::new();
    for s in a.get_many::<String>("args").into_iter().flatten() {
        let (k, v) = s.split_once(":=").ok_or_else(|| {
            super::args::usage(format!("launch argument {s:?}: expected NAME:=VALUE"))
        })?;
        args.insert(k.to_string(), v.to_string());
    }
    let file = match a.get_one::<PathBuf>("file") {
        Some(f) => f.clone(),
        None => crate::share::find("launch/handover.launch.xml").map_err(|e| e.to_string())?,
    };
    // $(find-pkg-share hsr_handover): the share directory the launch file was found in
    let share = file
        .canonicalize()
        .ok()
        .and_then(|f| f.parent().and_then(|d| d.parent()).map(PathBuf::from))
        .ok_or_else(|| format!("{}: no share directory above it", file.display()))?;
    let nodes = launch::read(&file, &args, &share).map_err(|e| e.to_string())?;
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok())
        .and_then(|e| e.parent().map(PathBuf::from))
        .ok_or("cannot tell where the handover executable is")?;
    let mut children = Vec::new();
    for n in &nodes {
        let exe = exe_dir.join(&n.exec);
        if !exe.exists() {
            stop(&mut children).await;
            return Err(format!(
                "{} not found next to handover in {} (cargo build --release --bins, or scripts/install.sh)",
                n.exec,
                exe_dir.display()
            )
            .into());
        }
        let child = tokio::process::Command::new(&exe)
            .args(n.ros_args())
            .kill_on_drop(true)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        eprintln!(
            "[launch] {} started (pid {}): {} {}",
            n.name,
            child.id().unwrap_or(0),
            n.exec,
            n.ros_args().join(" ")
        );
        children.push((n.name.clone(), child));
    }
    let first_exit = async {
        let waits = children.iter_mut().map(|(name, c)| {
            let name = name.clone();
            Box::pin(async move { (name, c.wait().await) })
        });
        futures::future::select_all(waits).await.0
    };
    let code = tokio::select! {
        (name, status) = first_exit => {
            eprintln!("[launch] {name} exited ({}): stopping the others", status.map(|s| s.to_string()).unwrap_or_else(|e| e.to_string()));
            ExitCode::FAILURE
        }
        _ = crate::shutdown_signal() => {
            eprintln!("[launch] stopping {} nodes", children.len());
            ExitCode::SUCCESS
        }
    };
    stop(&mut children).await;
    Ok(code)
}

/// SIGTERM to every node (they shut down cleanly on it), SIGKILL after 5 s.
async fn stop(children: &mut [(String, tokio::process::Child)]) {
    for (_, c) in children.iter() {
        if let Some(pid) = c.id() {
            #[cfg(unix)]
            // SAFETY: kill(2) on a child's pid; no memory is touched.
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGTERM);
            }
        }
    }
    for (name, c) in children.iter_mut() {
        match tokio::time::timeout(Duration::from_secs(5), c.wait()).await {
            Ok(_) => {}
            Err(_) => {
                eprintln!("[launch] {name} did not stop within 5 s: killing it");
                let _ = c.kill().await;
            }
        }
    }
}
