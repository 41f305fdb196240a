//! The `delta-twin` command line as a library: [`main_with`] runs the whole command
//! line (`run`, `sweep`, `tune`, `report`, `calibrate`, `export fmu`, …) with a given
//! controller [`Registry`], so a crate of your own makes its own `delta-twin` with its
//! controller kinds in a few lines:
//!
//! ```no_run
//! use delta_twin_cli::core::control::{ControllerSpec, Registry};
//! # use delta_twin_cli::core::control::{BuildContext, ControlInput, ControlOutput, Controller, ControllerConfig};
//! # // a kind that holds the motors off: the smallest one there is
//! # #[derive(serde::Deserialize)]
//! # struct MyConfig {}
//! # struct Off;
//! # impl Controller for Off {
//! #     fn update(&mut self, _: &ControlInput<'_>) -> ControlOutput { ControlOutput::new([0.0; 3], [false; 3]) }
//! # }
//! # impl ControllerConfig for MyConfig {
//! #     const KIND: &'static str = "mine";
//! #     const SUMMARY: &'static str = "holds the motors off";
//! #     fn build(self, _: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> { Ok(Box::new(Off)) }
//! # }
//! fn main() {
//!     delta_twin_cli::main_with(Registry::builtin().with(ControllerSpec::of::<MyConfig>()));
//! }
//! ```
//!
//! `examples/custom_cli.rs` is a whole one. The work is done by the core library
//! (re-exported as [`core`]); each command wires its inputs to it and prints.

mod bench;
mod cli;
mod commands;
mod interrupt;
mod outputs;
mod plots;
mod recording;

pub use delta_twin_core as core;
use delta_twin_core::control::Registry;
use delta_twin_core::Error;

/// Parses the process's arguments and runs the command with `registry`'s controller
/// kinds, then exits with the command's code (0 ok, 2 bad input, 1 run-time failure,
/// 130 interrupted).
pub fn main_with(registry: Registry) -> ! {
    if let Err(e) = registry.check_collisions().map_err(Error::Input) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
    for kind in registry.replaced() {
        eprintln!("note: controller kind `{kind}` is this program's own, in place of the built-in one");
    }
    cli::set_registry(registry);
    let args = cli::parse();
    if let Err(e) = interrupt::install() {
        eprintln!("warning: Ctrl-C will not stop runs gracefully: {e}");
    }
    match cli::run(args) {
        Ok(()) => {}
        // an interrupt is what the user asked for, not a fault: say what was kept
        Err(Error::Cancelled(what)) => {
            eprintln!("interrupted: {what}");
            std::process::exit(interrupt::exit_code());
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
    std::process::exit(0)
}
