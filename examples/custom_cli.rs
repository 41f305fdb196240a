//! Your own `delta-twin`: the whole command line (`run`, `sweep`, `tune`, `report`,
//! `calibrate`, `export fmu`, …) with a controller kind the project does not ship,
//! `pd_gravity` (`shared/pd_gravity.rs`), beside the built-in ones. A scenario names it
//! like any other (`compare = ["pd_gravity"]` and a `[controller.pd_gravity]` table), and
//! the CSV, Rerun, plots, sweeps, tunes and reports all see it.
//!
//!   cargo run --release --example custom_cli -- run my_scenario.toml
//!   cargo run --release --example custom_cli -- --help     # lists the kinds

#[path = "shared/pd_gravity.rs"]
mod pd_gravity;

use delta_twin_cli::core::control::{ControllerSpec, Registry};

fn main() {
    delta_twin_cli::main_with(Registry::builtin().with(ControllerSpec::of::<pd_gravity::PdGravityConfig>()));
}
