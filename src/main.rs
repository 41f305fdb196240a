//! `delta-twin`: the command line over the `delta-twin-core` library, with the twin's
//! own controller kinds (`src/lib.rs` runs it; a crate of yours can add kinds).

fn main() {
    delta_twin_cli::main_with(delta_twin_cli::core::control::Registry::builtin());
}
