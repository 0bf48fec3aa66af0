//! The `fake_hsr` node; see [`hsr_handover_nodes::fake_hsr`].
fn main() -> std::process::ExitCode {
    hsr_handover_nodes::fake_hsr::main()
}
