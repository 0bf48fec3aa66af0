//! `handover`: the suite's command line (demo, bags, ...). `handover --help` lists it all.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use hsr_handover_nodes::{
    bag_tools::{self, PlayOptions, Recorder},
    demo,
    ros::{DdsOptions, RosArgs, RosNode},
    topics::SUITE_TOPICS,
};

fn cli() -> Command {
    Command::new("handover")
        .about("Context-aware robot-to-human hand-over for the Toyota HSR")
        .subcommand_required(true)
        .subcommand(
            Command::new("demo")
                .about("Run the four nodes with the fake HSR on a private loopback domain, replay a receiver who stands, sits, lies; record everything")
                .arg(Arg::new("out").long("out").value_parser(value_parser!(PathBuf)).help("output bag directory [default: out/demo-<time>]"))
                .arg(Arg::new("input").long("input").value_parser(value_parser!(PathBuf)).help("detections bag [default: bags/receiver_stand_sit_lie]"))
                .arg(Arg::new("domain").long("domain").value_parser(value_parser!(u16)).help("ROS domain id [default: from the process id, 60..99]")),
        )
        .subcommand(
            Command::new("learn-dmp")
                .about("Learn the hand-over DMP from a demonstration (PoseStamped topic of a bag)")
                .arg(Arg::new("bag").long("bag").required(true).value_parser(value_parser!(PathBuf)))
                .arg(Arg::new("topic").long("topic").default_value("/mocap/baton"))
                .arg(Arg::new("start").long("start").value_parser(value_parser!(f64)).requires("end").help("segment start (s since the bag start) [default: automatic]"))
                .arg(Arg::new("end").long("end").value_parser(value_parser!(f64)).requires("start"))
                .arg(Arg::new("basis").long("basis").value_parser(value_parser!(usize)).default_value("50"))
                .arg(Arg::new("force-topic").long("force-topic").default_value("/wrench/taker").help("wrench topic whose force rise ends the automatic segment"))
                .arg(Arg::new("out").short('o').long("output").required(true).value_parser(value_parser!(PathBuf))),
        )
        .subcommand(
            Command::new("bag")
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
                ),
        )
}

fn main() -> ExitCode {
    let m = cli().get_matches();
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let r = match m.subcommand() {
        Some(("demo", a)) => rt.block_on(demo_cmd(a)),
        Some(("learn-dmp", a)) => learn_dmp(a),
        Some(("bag", b)) => match b.subcommand() {
            Some(("info", a)) => info(a),
            Some(("play", a)) => rt.block_on(play(a)),
            Some(("record", a)) => rt.block_on(record(a)),
            Some(("synth", a)) => synth(a),
            _ => Err("unknown bag command".into()),
        },
        _ => Err("unknown command".into()),
    };
    match r {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

type CmdResult = Result<ExitCode, String>;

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
    };
    let report = demo::run_demo(&opts).await.map_err(|e| e.to_string())?;
    for o in &report.outcomes {
        println!("{o}");
    }
    println!(
        "recorded {} (open it with `handover bag info {}`, Foxglove or `ros2 bag play`)",
        report.bag.display(),
        report.bag.display()
    );
    if demo::all_completed(&report, &expected, 0.02) {
        println!("all {} hand-overs completed", expected.len());
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "NOT all hand-overs completed (expected {:?})",
            expected.iter().map(|p| p.name()).collect::<Vec<_>>()
        );
        Ok(ExitCode::FAILURE)
    }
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
    let (mut node, _): (RosNode, hsr_handover_nodes::ros::params::NoParams) =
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
    let (mut node, _): (RosNode, hsr_handover_nodes::ros::params::NoParams) =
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

fn learn_dmp(a: &ArgMatches) -> CmdResult {
    use hsr_handover::{
        demonstration::{learn_from_bag, DemoLearnOptions},
        dmp::{DmpInfo, Provenance},
    };
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let out = a.get_one::<PathBuf>("out").ok_or("no output")?;
    let segment = match (a.get_one::<f64>("start"), a.get_one::<f64>("end")) {
        (Some(s), Some(e)) => Some((*s, *e)),
        _ => None,
    };
    let opts = DemoLearnOptions {
        topic: a.get_one::<String>("topic").cloned().unwrap_or_default(),
        segment,
        force_topic: a.get_one::<String>("force-topic").cloned(),
        num_basis: *a.get_one::<usize>("basis").unwrap_or(&50),
        ..DemoLearnOptions::default()
    };
    let l = learn_from_bag(bag, &opts).map_err(|e| e.to_string())?;
    let info = DmpInfo {
        name: "handover".into(),
        frame: "base_footprint (demonstration start at the origin, start-to-end along +x)".into(),
        provenance: Some(Provenance {
            source_bag: Some(bag.display().to_string()),
            topic: Some(opts.topic.clone()),
            segment_start: Some(l.segment.0),
            segment_end: Some(l.segment.1),
            notes: Some(format!(
                "seconds since the bag start, {} segment; duplicates removed, resampled at {} s, zero-phase Butterworth {} Hz; reproduction RMSE {:.2} mm, max {:.2} mm",
                if l.automatic_segment { "automatic (rest to receiver grip)" } else { "explicit" },
                opts.period, opts.cutoff_hz, l.rmse * 1e3, l.max_error * 1e3
            )),
        }),
    };
    l.dmp.save_yaml(out, &info).map_err(|e| e.to_string())?;
    println!(
        "segment {:.3} .. {:.3} s ({}), {} samples, {} basis functions",
        l.segment.0,
        l.segment.1,
        if l.automatic_segment {
            "automatic"
        } else {
            "explicit"
        },
        l.demo.t.len(),
        opts.num_basis
    );
    println!(
        "reproduction RMSE {:.2} mm, max error {:.2} mm",
        l.rmse * 1e3,
        l.max_error * 1e3
    );
    println!(
        "DLJ demonstration {:.2}, reproduction {:.2}",
        l.dlj_demo, l.dlj_reproduction
    );
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
