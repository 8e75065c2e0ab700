//! `gagrasp selftest`: the algebra's self-check as a table (and optionally JSON).

use crate::output::write_atomically;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `gagrasp selftest`.
#[derive(clap::Args)]
pub struct Args {
    /// Seed of the random multivectors and versors.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Random trials per property.
    #[arg(long, default_value_t = 1000)]
    trials: usize,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Runs the checks, prints the table; exits non-zero if any check fails.
pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let checks = pga::selfcheck::run(args.seed, args.trials);
    println!(
        "{:<44} {:>12} {:>10}  result",
        "property", "max error", "tolerance"
    );
    for c in &checks {
        let verdict = if c.passed() { "ok" } else { "FAILED" };
        println!(
            "{:<44} {:>12.3e} {:>10.0e}  {verdict}",
            c.name, c.max_error, c.tolerance
        );
    }
    let failed = checks.iter().filter(|c| !c.passed()).count();
    println!(
        "{} passed, {} failed (seed {}, {} trials)",
        checks.len() - failed,
        failed,
        args.seed,
        args.trials
    );
    if let Some(path) = &args.json {
        let rows: Vec<_> = checks
            .iter()
            .map(|c| serde_json::json!({"property": c.name, "max_error": c.max_error, "tolerance": c.tolerance, "passed": c.passed()}))
            .collect();
        let report = serde_json::json!({"seed": args.seed, "trials": args.trials, "checks": rows});
        let text =
            serde_json::to_string_pretty(&report).context("serialising the self-check report")?;
        write_atomically(path, text.as_bytes())?;
    }
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
