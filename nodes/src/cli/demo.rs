//! `handover demo`: the whole suite on the fake HSR, replaying a receiver bag.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::{
    args::{number_arg, positive},
    CmdResult,
};
use crate::demo;
use hsr_handover::motion::poses::NamedPose;

pub fn commands() -> Vec<Command> {
    vec![Command::new("demo")
        .about("Run the four nodes with the fake HSR on a private loopback domain, replay a receiver who stands, sits, lies, hand each an object through the ExecuteHandover action; record everything")
        .arg(Arg::new("out").long("out").value_parser(value_parser!(PathBuf)).help("output bag directory [default: out/demo-<time>]"))
        .arg(Arg::new("input").long("input").value_parser(value_parser!(PathBuf)).help("detections bag [default: bags/receiver_stand_sit_lie]"))
        .arg(Arg::new("domain").long("domain").value_parser(value_parser!(u16)).help("ROS domain id [default: from the process id, 60..99]"))
        .arg(Arg::new("receiver").long("receiver").default_value("takes").help("the fake receiver: takes, never_pulls, grabs_early, bumps"))
        .arg(number_arg("sim-rate", positive(), "run every node on simulated time (use_sim_time, /clock from the bag's time) at R times real time").value_name("R"))
        .arg(Arg::new("start-pose").long("start-pose").value_name("POSE").default_value("carry").value_parser(["carry", "go", "neutral"]).help("where the arm is when each goal is sent: the suite's carry pose, or hsrb_interface's move_to_go / move_to_neutral pose (the operator puts the arm back there after each hand-over)"))
            .arg(Arg::new("receivers").long("receivers").value_name("FILE").value_parser(value_parser!(PathBuf)).help("a population of receivers with preferences (params/receivers/*.yaml): the fake receiver is one of them (where they like to take the object, their reach time, how far off they still take it)"))
            .arg(Arg::new("receiver-name").long("receiver-name").value_name("NAME").requires("receivers").help("which member of --receivers [default: the first]"))
            .arg(Arg::new("world").long("world").value_name("FILE").value_parser(value_parser!(PathBuf)).help("a world file for the fake HSR (boxes and cylinders in odom, src/robot/world.rs): its /scan sees them; the suite does not avoid them yet")),]
}

pub fn dispatch(name: &str, a: &ArgMatches, rt: &Runtime) -> Option<CmdResult> {
    match name {
        "demo" => Some(rt.block_on(demo_cmd(a))),
        _ => None,
    }
}

async fn demo_cmd(a: &ArgMatches) -> CmdResult {
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let out = a
        .get_one::<PathBuf>("out")
        .cloned()
        .unwrap_or_else(|| PathBuf::from(format!("out/demo-{stamp}")));
    let input = a
        .get_one::<PathBuf>("input")
        .cloned()
        .unwrap_or_else(demo::default_input);
    let domain = a
        .get_one::<u16>("domain")
        .copied()
        .unwrap_or(60 + (std::process::id() % 40) as u16);
    let expected = demo::expected_postures(&input);
    println!(
        "handover demo: fake HSR + 4 nodes on loopback domain {domain}, replaying {}",
        input.display()
    );
    let opts = demo::DemoOptions {
        out: out.clone(),
        input,
        domain,
        settle: 25.0,
        verbose: true,
        receiver: a
            .get_one::<String>("receiver")
            .cloned()
            .unwrap_or_else(|| "takes".into()),
        start_pose: a
            .get_one::<String>("start-pose")
            .map_or(Ok(NamedPose::Carry), |s| s.parse())
            .map_err(super::args::usage)?,
        receivers: a.get_one::<PathBuf>("receivers").cloned(),
        receiver_name: a
            .get_one::<String>("receiver-name")
            .cloned()
            .unwrap_or_default(),
        world: a.get_one::<PathBuf>("world").cloned(),
    };
    let replay = match a.get_one::<f64>("sim-rate") {
        Some(&r) => demo::Replay::sim_time(r),
        None => demo::Replay::real_time(1.0),
    };
    let report = demo::run_demo_at(&opts, replay)
        .await
        .map_err(|e| e.to_string())?;
    for o in &report.outcomes {
        println!("{o}");
    }
    println!(
        "recorded {} (open it with `handover bag info {}`, Foxglove or `ros2 bag play`)",
        report.bag.display(),
        report.bag.display()
    );
    let page = super::report::default_output(&report.bag);
    match crate::share::find("params/dmp_executor.yaml")
        .map_err(|e| super::CmdError::from(e.to_string()))
        .and_then(|params| super::report::write(&report.bag, &page, &params))
    {
        Ok(_) => println!("report: {} (open it in a browser)", page.display()),
        Err(e) => println!("no report: {}", e.message()),
    }
    if report.object_fell() {
        println!("the object FELL: the gripper opened while nobody held it");
    }
    if demo::all_handed_over(&report, &expected) {
        println!(
            "all {} hand-overs ended HANDED_OVER, nothing fell",
            expected.len()
        );
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "NOT every receiver got the object (expected {:?})",
            expected.iter().map(|p| p.name()).collect::<Vec<_>>()
        );
        Ok(ExitCode::FAILURE)
    }
}
