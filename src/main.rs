//! `delta-twin`: the command line over the `delta-twin-core` library, with the twin's
//! own controller kinds (`src/lib.rs` runs it; a crate of yours can add kinds).

fn main() {
    delta_twin::main_with(delta_twin::core::control::Registry::builtin());
}
