//! `handover`: the suite's command line (demo, bags, DMP, ...). `handover --help` lists it all;
//! the commands live in `hsr_handover_nodes::cli`.

use std::process::ExitCode;

use hsr_handover_nodes::cli;

fn main() -> ExitCode {
    // Output into a closed pipe (`handover fk ... | head -1`) ends the program quietly, as
    // it does any Unix tool, instead of a panic in println!.
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
            eprintln!("error: {}", e.message());
            if matches!(e, cli::CmdError::Usage(_)) {
                eprintln!("\nFor more information, try '--help'.");
            }
            e.exit_code()
        }
    }
}
