use clap::Parser;

fn main() {
    let cli = delta_twin::cli::Cli::parse();
    if let Err(e) = delta_twin::sim::interrupt::install() {
        eprintln!("warning: Ctrl-C will not stop runs gracefully: {e}");
    }
    if let Err(e) = delta_twin::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
