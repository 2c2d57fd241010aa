//! The `vrt` command: render, bench, info.

use clap::Parser;

fn main() {
    let cli = vrt::cli::Cli::parse();
    if let Err(e) = vrt::cli::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
