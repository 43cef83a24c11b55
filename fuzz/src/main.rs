//! `hover-fuzz`: runs every fuzz target (or one) for a number of inputs or minutes, prints what each
//! tried, accepted and crashed on, and writes each crashing input to `--crashes`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::Parser;
use hover_fuzz::{all, by_name, fuzz, Budget, Report};

#[derive(Parser)]
#[command(about = "Fuzz the parsers that read outside bytes")]
struct Args {
    /// Fuzz only this target (default: all; `--list` names them).
    #[arg(long)]
    target: Option<String>,
    /// Print the targets and exit.
    #[arg(long)]
    list: bool,
    /// Inputs per target.
    #[arg(long, default_value_t = u64::MAX)]
    inputs: u64,
    /// Minutes per target (default 1 when --inputs is not given).
    #[arg(long)]
    minutes: Option<f64>,
    /// Seed of the mutation sequence.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where crashing inputs are written, one file per crash.
    #[arg(long, default_value = "fuzz-crashes")]
    crashes: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.list {
        for target in all() {
            println!("{}", target.name);
        }
        return Ok(());
    }
    let targets = match &args.target {
        Some(name) => vec![by_name(name).with_context(|| format!("--target {name}: no such target (see --list)"))?],
        None => all(),
    };
    let minutes = match (args.minutes, args.inputs) {
        (Some(m), _) if !(m.is_finite() && m > 0.0) => bail!("--minutes {m}: must be a positive number"),
        (Some(m), _) => Some(m),
        (None, u64::MAX) => Some(1.0),
        (None, _) => None,
    };
    let budget = Budget {
        inputs: args.inputs,
        time: minutes.map(|m| Duration::from_secs_f64(m * 60.0)),
    };
    println!(
        "{:<22} {:>10} {:>10} {:>8} {:>9}",
        "target", "inputs", "accepted", "crashes", "inputs/s"
    );
    let mut crashes = 0;
    for target in &targets {
        let report = fuzz(target, budget, args.seed);
        print_row(&report);
        crashes += save_crashes(&report, &args.crashes)?;
    }
    if crashes > 0 {
        bail!("{crashes} crashing inputs written to {}", args.crashes.display());
    }
    Ok(())
}

fn print_row(report: &Report) {
    let rate = report.inputs as f64 / report.elapsed.as_secs_f64().max(1e-9);
    println!(
        "{:<22} {:>10} {:>10} {:>8} {:>9.0}",
        report.target,
        report.inputs,
        report.accepted,
        report.crashes.len(),
        rate
    );
    for crash in &report.crashes {
        println!("  crash: {}", crash.message);
    }
}

fn save_crashes(report: &Report, dir: &std::path::Path) -> anyhow::Result<usize> {
    if report.crashes.is_empty() {
        return Ok(0);
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (index, crash) in report.crashes.iter().enumerate() {
        let path = dir.join(format!("{}-{index}", report.target));
        std::fs::write(&path, &crash.input).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report.crashes.len())
}
