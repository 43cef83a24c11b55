//! `hover-train`: trains the oracle with PPO and distils the student with DAgger, in one process.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Parser;
use hover_learner::PpoLearner;
use hover_train::{distill_student, load_oracle, train_oracle, IterationRecord, RunConfig};

#[derive(Parser)]
#[command(
    version,
    about = "Train a HOVER oracle and distil its student in one process",
    args_override_self = true
)]
struct Cli {
    /// Run configuration (TOML); the defaults when absent.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Dotted overrides, e.g. `--set ppo.learning_rate=3e-4 --set env.num_envs=64`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Where the run writes its resolved config, curves and checkpoints (the last one given wins).
    #[arg(long, default_value = "runs/latest")]
    out: PathBuf,
    /// Which phases to run.
    #[arg(long, value_enum, default_value = "all")]
    phases: Phases,
    /// With `--phases distill`: the oracle checkpoint directory to distil (an earlier run's `oracle/`).
    #[arg(long, value_name = "DIR")]
    oracle: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum Phases {
    Oracle,
    /// Distil an oracle trained earlier (`--oracle`) into a new student.
    Distill,
    All,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let config = RunConfig::load(cli.config.as_deref(), &cli.overrides)?;
    // Refused or loaded before anything is written into the run directory.
    let trained_oracle = match (cli.phases, &cli.oracle) {
        (Phases::Distill, Some(dir)) => {
            Some(load_oracle(dir).with_context(|| format!("loading the oracle in {}", dir.display()))?)
        }
        (Phases::Distill, None) => bail!("--phases distill needs --oracle DIR, the oracle checkpoint to distil"),
        (_, Some(_)) => bail!("--oracle is for --phases distill; the other phases train their own oracle"),
        (_, None) => None,
    };
    std::fs::create_dir_all(&cli.out).with_context(|| format!("creating {}", cli.out.display()))?;
    let resolved = cli.out.join(hover_core::file_names::RUN_CONFIG_FILE);
    std::fs::write(&resolved, config.to_toml()?).with_context(|| format!("writing {}", resolved.display()))?;
    println!(
        "run '{}': {} environments, writing to {}",
        config.name,
        config.env.num_envs,
        cli.out.display()
    );

    let oracle = match trained_oracle {
        Some(oracle) => oracle,
        None => train_oracle_reporting(&config, &cli.out)?,
    };
    if cli.phases == Phases::Oracle {
        return Ok(());
    }
    let student_curve = Curve::new(&["Train/mean_episode_length", "Train/survival", "Loss/distillation"]);
    let mut rows = Vec::new();
    distill_student(&config, &oracle, &cli.out, |it| {
        rows.push(student_curve.row(it));
        println!("{}", it.line("distill"));
    })?;
    student_curve.print_change("distill", &rows);
    Ok(())
}

/// Trains the oracle, printing one line per iteration and how its curves moved.
fn train_oracle_reporting(config: &RunConfig, out: &Path) -> anyhow::Result<PpoLearner> {
    let oracle_curve = Curve::new(&[
        "Train/mean_episode_length",
        "Train/mean_tracking_reward",
        "Train/survival",
    ]);
    let mut rows = Vec::new();
    let oracle = train_oracle(config, out, |it| {
        rows.push(oracle_curve.row(it));
        println!(
            "{} | lr {:.1e} | σ {:.3}",
            it.line("oracle"),
            it.value("Loss/learning_rate").unwrap_or(f64::NAN),
            it.value("Policy/mean_noise_std").unwrap_or(f64::NAN)
        );
    })?;
    oracle_curve.print_change("oracle", &rows);
    Ok(oracle)
}

/// Columns of a phase's curve whose change over the phase is printed at its end.
struct Curve<'a> {
    columns: &'a [&'a str],
}

impl<'a> Curve<'a> {
    fn new(columns: &'a [&'a str]) -> Self {
        Curve { columns }
    }

    fn row(&self, record: &IterationRecord) -> Vec<f64> {
        self.columns
            .iter()
            .map(|c| record.value(c).unwrap_or(f64::NAN))
            .collect()
    }

    /// How the columns moved: the mean of the phase's first tenth of iterations against its last tenth.
    fn print_change(&self, phase: &str, rows: &[Vec<f64>]) {
        let window = (rows.len() / 10).max(1);
        if rows.len() < 2 * window {
            return;
        }
        let mean = |part: &[Vec<f64>], k: usize| part.iter().map(|r| r[k]).sum::<f64>() / part.len() as f64;
        let (first, last) = (&rows[..window], &rows[rows.len() - window..]);
        let changes: Vec<String> = self
            .columns
            .iter()
            .enumerate()
            .map(|(k, name)| format!("{name} {:.3} → {:.3}", mean(first, k), mean(last, k)))
            .collect();
        println!(
            "{phase}: first {window} vs last {window} of {} iterations: {}",
            rows.len(),
            changes.join(", ")
        );
    }
}
