//! `handover learn-dmp` and `handover rollout`: the hand-over DMP from a demonstration.

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgMatches, Command};
use tokio::runtime::Runtime;

use super::CmdResult;

pub fn commands() -> Vec<Command> {
    vec![Command::new("learn-dmp")
        .about("Learn the hand-over DMP from a demonstration (PoseStamped topic of a bag)")
        .arg(
            Arg::new("bag")
                .long("bag")
                .required(true)
                .value_parser(value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("topic")
                .long("topic")
                .default_value("/mocap/baton"),
        )
        .arg(
            Arg::new("start")
                .long("start")
                .value_parser(value_parser!(f64))
                .requires("end")
                .help("segment start (s since the bag start) [default: automatic]"),
        )
        .arg(
            Arg::new("end")
                .long("end")
                .value_parser(value_parser!(f64))
                .requires("start"),
        )
        .arg(
            Arg::new("basis")
                .long("basis")
                .value_parser(value_parser!(usize))
                .default_value("50"),
        )
        .arg(
            Arg::new("force-topic")
                .long("force-topic")
                .default_value("/wrench/taker")
                .help("wrench topic whose force rise ends the automatic segment"),
        )
        .arg(
            Arg::new("out")
                .short('o')
                .long("output")
                .required(true)
                .value_parser(value_parser!(PathBuf)),
        )]
}

pub fn dispatch(name: &str, a: &ArgMatches, _rt: &Runtime) -> Option<CmdResult> {
    match name {
        "learn-dmp" => Some(learn_dmp(a)),
        _ => None,
    }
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
