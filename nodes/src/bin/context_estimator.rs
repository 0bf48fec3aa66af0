//! The `context_estimator` node; see [`hsr_handover_nodes::context_estimator`].
fn main() -> std::process::ExitCode {
    hsr_handover_nodes::context_estimator::main()
}
