//! `handover launch` brings the suite up from the shipped launch file without ROS, and takes
//! it down again on SIGTERM: every node it names starts and logs that it is up, and none is
//! left running afterwards.

use std::{
    io::{BufRead, BufReader},
    process::{Command, Stdio},
    sync::mpsc,
    time::{Duration, Instant},
};

#[test]
fn handover_launch_starts_every_node_and_stops_them_all() {
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_handover"))
        .args(["launch", "fake_hsr:=true"])
        .env("ROS_DOMAIN_ID", "174")
        .env("ROS_LOCALHOST_ONLY", "1")
        .stderr(Stdio::piped())
        .spawn()
        .expect("handover launch starts");
    let (tx, rx) = mpsc::channel();
    let stderr = launcher.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let up = [
        ("context_estimator", "estimating the receiver context"),
        ("handover_policy", "DMP with"),
        ("dmp_executor", "hand-over action on"),
        ("fake_hsr", "fake HSR up"),
    ];
    let mut seen = vec![false; up.len()];
    let mut pids = Vec::new();
    let mut log = Vec::new();
    let t0 = Instant::now();
    while !seen.iter().all(|s| *s) && t0.elapsed() < Duration::from_secs(30) {
        let Ok(line) = rx.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        if let Some(pid) = line
            .split("(pid ")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .and_then(|s| s.parse::<u32>().ok())
        {
            pids.push(pid);
        }
        for (i, (node, msg)) in up.iter().enumerate() {
            if line.contains(&format!("[{node}]")) && line.contains(msg) {
                seen[i] = true;
            }
        }
        log.push(line);
    }
    assert!(seen.iter().all(|s| *s), "not every node came up: {log:#?}");
    assert_eq!(pids.len(), 4, "{log:#?}");
    let _ = Command::new("kill")
        .args(["-TERM", &launcher.id().to_string()])
        .status();
    let status = launcher.wait().unwrap();
    while let Ok(line) = rx.recv_timeout(Duration::from_millis(500)) {
        log.push(line);
    }
    assert!(status.success(), "{status}: {log:#?}");
    assert!(
        log.iter().any(|l| l.contains("[launch] stopping 4 nodes")),
        "{log:#?}"
    );
    for pid in pids {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        assert!(stat.is_empty(), "node {pid} still running: {stat}");
    }
}
