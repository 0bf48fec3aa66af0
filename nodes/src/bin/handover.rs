//! `handover`: the suite's command line (demo, bags, DMP, ...). `handover --help` lists it all;
//! the commands live in `hsr_handover_nodes::cli`.

use std::process::ExitCode;

use hsr_handover_nodes::cli;

fn main() -> ExitCode {
    let m = cli::command().get_matches();
    let rt = match hsr_handover_nodes::runtime() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    match cli::run(&m, &rt) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
