//! `handover`: the suite's command line (demo, bags, DMP, ...). `handover --help` lists it all;
//! the commands live in `hsr_handover_nodes::cli`.

use std::process::ExitCode;

use hsr_handover_nodes::cli;

fn main() -> ExitCode {
    let m = cli::command().get_matches();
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
    match cli::run(&m, &rt) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
