//! The `dmp_executor` node; see [`hsr_handover_nodes::dmp_executor`].
fn main() -> std::process::ExitCode {
    hsr_handover_nodes::dmp_executor::main()
}
