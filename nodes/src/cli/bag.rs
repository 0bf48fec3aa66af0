//! `handover bag info|play|record|synth`: rosbag2 (MCAP) tools.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::CmdResult;
use crate::{
    bag_tools::{self, PlayOptions, Recorder},
    ros::{params::NoParams, DdsOptions, RosArgs, RosNode},
    topics::SUITE_TOPICS,
};

pub fn commands() -> Vec<Command> {
    vec![Command::new("bag")
        .about("rosbag2 (MCAP) tools")
        .subcommand_required(true)
        .subcommand(Command::new("info").about("Topics, types, counts and duration of a bag").arg(Arg::new("bag").required(true).value_parser(value_parser!(PathBuf))))
        .subcommand(
            Command::new("play")
                .about("Publish a bag with its recorded timing and QoS (ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY honoured)")
                .arg(Arg::new("bag").required(true).value_parser(value_parser!(PathBuf)))
                .arg(Arg::new("rate").long("rate").value_parser(value_parser!(f64)).default_value("1.0"))
                .arg(Arg::new("loop").long("loop").action(ArgAction::SetTrue))
                .arg(Arg::new("topics").long("topics").num_args(1..).help("only these topics"))
                .arg(Arg::new("remap").short('r').action(ArgAction::Append).help("FROM:=TO topic remapping")),
        )
        .subcommand(
            Command::new("record")
                .about("Record the suite's topics until Ctrl-C")
                .arg(Arg::new("out").short('o').long("output").required(true).value_parser(value_parser!(PathBuf)))
                .arg(Arg::new("topics").long("topics").num_args(1..).help("only these topics (default: all the suite's topics)")),
        )
        .subcommand(
            Command::new("synth")
                .about("Write the suite's synthetic receiver scenario as a bag (with scenario.yaml)")
                .arg(Arg::new("scenario").long("scenario").default_value("stand-sit-lie"))
                .arg(Arg::new("out").short('o').long("output").required(true).value_parser(value_parser!(PathBuf))),
        ),]
}

pub fn dispatch(name: &str, b: &ArgMatches, rt: &Runtime) -> Option<CmdResult> {
    if name != "bag" {
        return None;
    }
    Some(match b.subcommand() {
        Some(("info", a)) => info(a),
        Some(("play", a)) => rt.block_on(play(a)),
        Some(("record", a)) => rt.block_on(record(a)),
        Some(("synth", a)) => synth(a),
        _ => Err("unknown bag command".into()),
    })
}

fn info(a: &ArgMatches) -> CmdResult {
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let i = hsr_handover::bag::info(bag).map_err(|e| e.to_string())?;
    println!("{i}");
    Ok(ExitCode::SUCCESS)
}

async fn play(a: &ArgMatches) -> CmdResult {
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let mut ros = Vec::new();
    for r in a.get_many::<String>("remap").into_iter().flatten() {
        ros.push("-r".to_string());
        ros.push(r.clone());
    }
    let mut args = RosArgs::parse(std::iter::once("--ros-args".to_string()).chain(ros))
        .map_err(|e| e.to_string())?;
    args.node_name = Some("handover_bag_player".into());
    let dds = DdsOptions::from_env().map_err(|e| e.to_string())?;
    let (mut node, _): (RosNode, NoParams) =
        RosNode::start("handover_bag_player", &args, &dds).map_err(|e| e.to_string())?;
    let opts = PlayOptions {
        rate: *a.get_one::<f64>("rate").unwrap_or(&1.0),
        topics: a
            .get_many::<String>("topics")
            .into_iter()
            .flatten()
            .cloned()
            .collect(),
        progress_every: 2.0,
    };
    loop {
        let n = bag_tools::play(&mut node, bag, &opts)
            .await
            .map_err(|e| e.to_string())?;
        eprintln!("[bag play] published {n} messages");
        if !a.get_flag("loop") {
            break;
        }
    }
    Ok(ExitCode::SUCCESS)
}

async fn record(a: &ArgMatches) -> CmdResult {
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    let only: Vec<String> = a
        .get_many::<String>("topics")
        .into_iter()
        .flatten()
        .cloned()
        .collect();
    let topics: Vec<_> = SUITE_TOPICS
        .iter()
        .copied()
        .filter(|(t, _, _)| only.is_empty() || only.iter().any(|o| o == t))
        .collect();
    if topics.is_empty() {
        return Err(format!(
            "none of {only:?} is a suite topic; known: {:?}",
            SUITE_TOPICS.iter().map(|t| t.0).collect::<Vec<_>>()
        ));
    }
    let dds = DdsOptions::from_env().map_err(|e| e.to_string())?;
    let (mut node, _): (RosNode, NoParams) =
        RosNode::start("handover_bag_recorder", &RosArgs::default(), &dds)
            .map_err(|e| e.to_string())?;
    let rec = Recorder::start(&mut node, out, &topics).map_err(|e| e.to_string())?;
    eprintln!(
        "[bag record] recording {} topics to {} — Ctrl-C to stop",
        topics.len(),
        out.display()
    );
    let _ = tokio::signal::ctrl_c().await;
    rec.finish().map_err(|e| e.to_string())?;
    eprintln!("[bag record] wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

fn synth(a: &ArgMatches) -> CmdResult {
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    let scenario = match a.get_one::<String>("scenario").map(String::as_str) {
        Some("stand-sit-lie") | None => hsr_handover::scenario::stand_sit_lie(),
        Some(other) => return Err(format!("unknown scenario {other:?} (stand-sit-lie)")),
    };
    hsr_handover::scenario::write_bag(&scenario, out).map_err(|e| e.to_string())?;
    println!(
        "wrote {} ({:.1} s of detections)",
        out.display(),
        scenario.duration()
    );
    Ok(ExitCode::SUCCESS)
}
