//! `gagrasp synth` until the CLI wires it: `cargo run --release -p synth --example synth -- <args>`.

use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: synth::cli::SynthArgs,
}

fn main() {
    let cli = Cli::parse();
    match synth::cli::run_synth(&cli.args) {
        Ok(s) => println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
