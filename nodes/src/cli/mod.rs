//! The `handover` command line: one module per command group, each with `commands()` (its
//! clap definitions) and `dispatch()` (runs it when the name is its own).

use std::process::ExitCode;

use clap::{ArgMatches, Command};
use tokio::runtime::Runtime;

pub mod args;
pub mod bag;
pub mod demo;
pub mod dmp;
pub mod handover;
pub mod kinematics;
pub mod launch;
pub mod learn;
pub mod report;
pub mod train;

pub use args::CmdError;

/// What a command returns: its exit code, or why it did not succeed (see [`args`] for the
/// exit codes).
pub type CmdResult = Result<ExitCode, CmdError>;

type Commands = fn() -> Vec<Command>;
type Dispatch = fn(&str, &ArgMatches, &Runtime) -> Option<CmdResult>;

/// Every command group (add a module here and in the list).
const GROUPS: &[(Commands, Dispatch)] = &[
    (demo::commands, demo::dispatch),
    (handover::commands, handover::dispatch),
    (dmp::commands, dmp::dispatch),
    (bag::commands, bag::dispatch),
    (train::commands, train::dispatch),
    (learn::commands, learn::dispatch),
    (report::commands, report::dispatch),
    (kinematics::commands, kinematics::dispatch),
    (launch::commands, launch::dispatch),
];

pub fn command() -> Command {
    GROUPS.iter().fold(
        Command::new("handover")
            .about("Context-aware robot-to-human hand-over for the Toyota HSR")
            .subcommand_required(true),
        |cmd, (commands, _)| cmd.subcommands(commands()),
    )
}

pub fn run(m: &ArgMatches, rt: &Runtime) -> CmdResult {
    let (name, args) = m.subcommand().ok_or("no command")?;
    GROUPS
        .iter()
        .find_map(|(_, dispatch)| dispatch(name, args, rt))
        .unwrap_or_else(|| Err(args::usage(format!("unknown command {name:?}"))))
}
