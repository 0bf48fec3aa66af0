//! The `handover_policy` node; see [`hsr_handover_nodes::handover_policy`].
fn main() -> std::process::ExitCode {
    hsr_handover_nodes::handover_policy::main()
}
