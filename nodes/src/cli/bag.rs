//! `handover bag info|play|record|synth`: rosbag2 (MCAP) tools.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::{
    args::{number_arg, positive, usage},
    CmdResult,
};
use crate::{
    bag_tools::{self, PlayOptions, Recorder},
    ros::{params::NoParams, DdsOptions, RosArgs, RosNode},
    topics::{QosKind, SUITE_TOPICS},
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
                .arg(number_arg("rate", positive(), "multiples of real time").default_value("1.0"))
                .arg(Arg::new("loop").long("loop").action(ArgAction::SetTrue))
                .arg(number_arg("clock", positive(), "publish the bag's time on /clock at HZ (default 40, as ros2 bag play) for nodes with use_sim_time").value_name("HZ").num_args(0..=1).default_missing_value("40"))
                .arg(Arg::new("topics").long("topics").num_args(1..).help("only these topics"))
                .arg(Arg::new("remap").short('r').action(ArgAction::Append).help("FROM:=TO topic remapping")),
        )
        .subcommand(
            Command::new("record")
                .about("Record topics until Ctrl-C (default: the suite's topics)")
                .arg(Arg::new("out").short('o').long("output").required(true).value_parser(value_parser!(PathBuf)))
                .arg(Arg::new("topics").long("topics").num_args(1..).conflicts_with("all").help("only these topics: suite topics, or any discovered topic of a type the suite knows"))
                .arg(Arg::new("all").long("all").action(ArgAction::SetTrue).help("the suite's topics plus every topic discovered while recording whose type the suite knows"))
                .arg(number_arg("duration", positive(), "stop after this many seconds instead of Ctrl-C")),
        )
        .subcommand(
            Command::new("synth")
                .about("Write one of the suite's synthetic receiver scenarios as a bag (with scenario.yaml: the expected outcome)")
                .arg(Arg::new("scenario").long("scenario").default_value("receiver_stand_sit_lie").help("scenario name (--list)"))
                .arg(Arg::new("list").long("list").action(ArgAction::SetTrue).help("list the scenarios"))
                .arg(Arg::new("world").long("world").conflicts_with("scenario").help("write one of the furniture scenarios' world file (for fake_hsr's world_file, handover demo --world) instead of a bag (--list)"))
                .arg(Arg::new("out").short('o').long("output").value_parser(value_parser!(PathBuf)).required_unless_present("list")),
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
        _ => Err(usage("unknown bag command")),
    })
}

/// Opens a bag, saying on stderr if a file of it was cut short (it is then read up to its
/// last complete record).
pub(super) fn open(
    path: &std::path::Path,
) -> Result<hsr_handover::io::bag::BagReader, super::CmdError> {
    let r = hsr_handover::io::bag::BagReader::open(path).map_err(|e| e.to_string())?;
    for t in r.truncated() {
        eprintln!("warning: {t}");
    }
    Ok(r)
}

fn info(a: &ArgMatches) -> CmdResult {
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let i = hsr_handover::io::bag::info(bag).map_err(|e| e.to_string())?;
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
        clock_hz: a.get_one::<f64>("clock").copied(),
        start_at: None,
    };
    let reader = open(bag)?;
    loop {
        let st = bag_tools::play_opened(&mut node, &reader, &opts)
            .await
            .map_err(|e| e.to_string())?;
        eprintln!(
            "[bag play] published {} messages: {:.1} s of bag in {:.2} s ({:.1}x real time)",
            st.messages,
            st.bag_seconds,
            st.wall_seconds,
            st.speed()
        );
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
    let all = a.get_flag("all");
    let duration = a.get_one::<f64>("duration").copied();
    let dds = DdsOptions::from_env().map_err(|e| e.to_string())?;
    let (mut node, _): (RosNode, NoParams) =
        RosNode::start("handover_bag_recorder", &RosArgs::default(), &dds)
            .map_err(|e| e.to_string())?;
    let suite: Vec<_> = SUITE_TOPICS
        .iter()
        .copied()
        .filter(|(t, _, _)| only.is_empty() || only.iter().any(|o| o == t))
        .collect();
    // Requested topics outside the suite's table: look for them on the network.
    let mut wanted: Vec<String> = only
        .iter()
        .filter(|o| !SUITE_TOPICS.iter().any(|(t, _, _)| t == *o))
        .cloned()
        .collect();
    let mut rec = Recorder::start(&mut node, out, &suite).map_err(|e| e.to_string())?;
    if !wanted.is_empty() {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(3);
        while !wanted.is_empty() && std::time::Instant::now() < deadline {
            for d in node.discovered_topics_qos() {
                let (topic, ty) = (d.name.clone(), d.type_name.clone());
                if let Some(i) = wanted.iter().position(|w| *w == topic) {
                    if !bag_tools::is_known_type(&ty) {
                        let _ = rec.finish();
                        let _ = std::fs::remove_dir_all(out);
                        return Err(format!("{topic}: type {ty} is not one the suite knows").into());
                    }
                    rec.add(&mut node, &topic, &ty, QosKind::offered(&d))
                        .map_err(|e| e.to_string())?;
                    wanted.remove(i);
                }
            }
            tokio::time::sleep(std::time::Duration::from_millis(200)).await;
        }
        if !wanted.is_empty() {
            let _ = rec.finish();
            let _ = std::fs::remove_dir_all(out);
            return Err(format!(
                "{wanted:?}: neither suite topics nor discovered within 3 s; suite topics: {:?}",
                SUITE_TOPICS.iter().map(|t| t.0).collect::<Vec<_>>()
            )
            .into());
        }
    }
    eprintln!(
        "[bag record] recording {} topics{} to {} — {}",
        rec.topics().len(),
        if all { " (and any discovered)" } else { "" },
        out.display(),
        duration
            .map(|d| format!("for {d} s"))
            .unwrap_or_else(|| "Ctrl-C to stop".into())
    );
    let stop = async {
        match duration {
            Some(d) => tokio::time::sleep(std::time::Duration::from_secs_f64(d)).await,
            None => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    };
    let mut stop = std::pin::pin!(stop);
    let mut poll = tokio::time::interval(std::time::Duration::from_secs(1));
    loop {
        tokio::select! {
            _ = &mut stop => break,
            _ = poll.tick(), if all => {
                for t in rec.add_discovered(&mut node) {
                    eprintln!("[bag record] discovered {t}: recording it");
                }
            }
        }
    }
    rec.finish().map_err(|e| e.to_string())?;
    eprintln!("[bag record] wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

fn synth(a: &ArgMatches) -> CmdResult {
    use hsr_handover::perception::{body_scenarios, scenario};
    use hsr_handover::robot::furniture;
    if a.get_flag("list") {
        for n in scenario::NAMES {
            let s = scenario::by_name(n).ok_or("scenario table")?;
            println!("{n:32} {:5.1} s  {}", s.duration(), s.description);
        }
        for b in body_scenarios::all() {
            println!(
                "{:32} {:5.1} s  {} (REP 155)",
                b.name,
                b.duration(),
                b.description
            );
        }
        for f in furniture::scenarios() {
            println!(
                "{:32} world  {} receiver at ({:.2}, {:.2}) m (--world)",
                f.name, f.scenario.posture, f.scenario.receiver.x, f.scenario.receiver.y
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    if let Some(name) = a.get_one::<String>("world") {
        let all = furniture::scenarios();
        let f = all.iter().find(|f| f.name == name).ok_or_else(|| {
            usage(format!(
                "unknown world {name:?}; known: {}",
                all.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
            ))
        })?;
        let s = &f.scenario;
        let yaml = serde_yaml::to_string(&s.world).map_err(|e| e.to_string())?;
        let text = format!(
            "# furniture scenario {}: a {} receiver at ({:.3}, {:.3}) m in odom\n# (fake_hsr receiver.position:=[{:.3}, {:.3}]); the robot starts at the origin\n{yaml}",
            f.name, s.posture, s.receiver.x, s.receiver.y, s.receiver.x, s.receiver.y
        );
        std::fs::write(out, text).map_err(|e| format!("{}: {e}", out.display()))?;
        println!(
            "wrote {} ({} obstacle(s), scenario {})",
            out.display(),
            s.world.obstacles.len(),
            f.name
        );
        return Ok(ExitCode::SUCCESS);
    }
    let name = a
        .get_one::<String>("scenario")
        .map(String::as_str)
        .unwrap_or("receiver_stand_sit_lie");
    if let Some(b) = body_scenarios::by_name(name) {
        b.write_bag(out).map_err(|e| e.to_string())?;
        println!(
            "wrote {} ({:.1} s of REP 155 bodies and TF, scenario {}; play it into context_estimator with input:=ros4hri)",
            out.display(),
            b.duration(),
            b.name
        );
        return Ok(ExitCode::SUCCESS);
    }
    let s = scenario::by_name(name).ok_or_else(|| {
        usage(format!(
            "unknown scenario {name:?}; known: {}, {}",
            scenario::NAMES.join(", "),
            body_scenarios::all()
                .iter()
                .map(|b| b.name)
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    scenario::write_bag(&s, out).map_err(|e| e.to_string())?;
    println!(
        "wrote {} ({:.1} s of detections, scenario {})",
        out.display(),
        s.duration(),
        s.name
    );
    Ok(ExitCode::SUCCESS)
}
