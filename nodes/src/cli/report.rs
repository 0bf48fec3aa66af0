//! `handover report BAG`: the hand-overs of a recorded bag as one HTML page to look at.

use std::{
    path::{Path, PathBuf},
    process::ExitCode,
};

use clap::{value_parser, Arg, ArgMatches, Command};
use hsr_handover::{
    handover::{params::ExecutorParams, report},
    motion::kinematics::HsrKinematics,
};
use tokio::runtime::Runtime;

use super::CmdResult;

pub fn commands() -> Vec<Command> {
    vec![Command::new("report")
        .about("Write a self-contained HTML page (inline SVG, no network) with one section per hand-over goal of a bag: the timeline of phases and postures, the hand's distance and speed against the speed-and-separation limit, the wrist force and the release detector with the moment it fired, the gripper and the result; prints the page's path")
        .arg(Arg::new("bag").required(true).value_parser(value_parser!(PathBuf)).help("a bag the suite recorded (handover demo, handover bag record): a directory or .mcap"))
        .arg(Arg::new("output").short('o').long("output").value_name("FILE").value_parser(value_parser!(PathBuf)).help("the page [default: report.html in the bag's directory]"))
        .arg(Arg::new("params").long("params").value_name("FILE").value_parser(value_parser!(PathBuf)).help("the executor's parameters the bag was made with (speed and separation limits) [default: params/dmp_executor.yaml]"))]
}

pub fn dispatch(name: &str, a: &ArgMatches, _rt: &Runtime) -> Option<CmdResult> {
    match name {
        "report" => Some(report_cmd(a)),
        _ => None,
    }
}

/// Where a bag's report goes by default: next to its `metadata.yaml` (a bag directory) or
/// its `.mcap` file.
pub fn default_output(bag: &Path) -> PathBuf {
    if bag.is_dir() {
        bag.join("report.html")
    } else {
        bag.with_extension("html")
    }
}

/// Writes the report of `bag` to `out` with the executor parameters of `params`; returns
/// how many hand-overs it shows.
pub fn write(bag: &Path, out: &Path, params: &Path) -> Result<usize, super::CmdError> {
    let speed = ExecutorParams::from_params_file(params, "dmp_executor")
        .map_err(|e| e.to_string())?
        .task_config()
        .map_err(|e| e.to_string())?
        .executor
        .speed;
    let reader = super::bag::open(bag)?;
    let kin = HsrKinematics::default_model();
    let (traces, skipped) = report::traces(&reader, &kin, &speed).map_err(|e| e.to_string())?;
    let title = format!(
        "Hand-overs in {}",
        bag.file_name().map_or_else(
            || bag.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        )
    );
    let page = report::html(&title, &traces, skipped).map_err(|e| e.to_string())?;
    std::fs::write(out, page).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    Ok(traces.len())
}

fn report_cmd(a: &ArgMatches) -> CmdResult {
    let bag = a.get_one::<PathBuf>("bag").ok_or("no bag")?;
    let out = a
        .get_one::<PathBuf>("output")
        .cloned()
        .unwrap_or_else(|| default_output(bag));
    let params = match a.get_one::<PathBuf>("params") {
        Some(p) => p.clone(),
        None => crate::share::find("params/dmp_executor.yaml").map_err(|e| e.to_string())?,
    };
    let n = write(bag, &out, &params)?;
    println!("{} ({n} hand-over(s))", out.display());
    Ok(ExitCode::SUCCESS)
}
