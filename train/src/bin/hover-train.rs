//! `hover-train`: trains the oracle with PPO and distils the student with DAgger, in one process.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Parser;
use hover_learner::PpoLearner;
use hover_train::{distill_student, load_oracle, train_oracle, RunConfig};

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
    let mut student_curve = Vec::new();
    distill_student(&config, &oracle, &cli.out, |it| {
        student_curve.push([it.episodes.mean_length, it.episodes.survival, it.stats.mean_loss]);
        println!(
            "distill {:>5} | {:>6.0} s | return {:>8.2} | length {:>6.1} | survival {:>4.2} | loss {:>8.4} | {:>5.0} steps/s",
            it.iteration,
            it.elapsed_s,
            it.episodes.mean_return,
            it.episodes.mean_length,
            it.episodes.survival,
            it.stats.mean_loss,
            it.fps
        );
    })?;
    print_change("distill", &["episode length", "survival", "loss"], &student_curve);
    Ok(())
}

/// Trains the oracle, printing one line per iteration and how its curves moved.
fn train_oracle_reporting(config: &RunConfig, out: &Path) -> anyhow::Result<PpoLearner> {
    let mut oracle_curve = Vec::new();
    let oracle = train_oracle(config, out, |it| {
        oracle_curve.push([it.episodes.mean_length, it.mean_tracking_reward, it.episodes.survival]);
        println!(
            "oracle {:>5} | {:>6.0} s | return {:>8.2} | length {:>6.1} | survival {:>4.2} | tracking/step {:>6.3} | \
             value loss {:>8.4} | kl {:>6.4} | lr {:.1e} | {:>5.0} steps/s",
            it.iteration,
            it.elapsed_s,
            it.episodes.mean_return,
            it.episodes.mean_length,
            it.episodes.survival,
            it.mean_tracking_reward,
            it.stats.mean_value_loss,
            it.stats.mean_kl,
            it.stats.learning_rate,
            it.fps
        );
    })?;
    print_change(
        "oracle",
        &["episode length", "tracking/step", "survival"],
        &oracle_curve,
    );
    Ok(oracle)
}

/// How a phase's curves moved: the mean of its first tenth of iterations against its last tenth.
fn print_change<const N: usize>(phase: &str, names: &[&str; N], curve: &[[f64; N]]) {
    let window = (curve.len() / 10).max(1);
    if curve.len() < 2 * window {
        return;
    }
    let mean = |rows: &[[f64; N]], k: usize| rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
    let (first, last) = (&curve[..window], &curve[curve.len() - window..]);
    let changes: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(k, name)| format!("{name} {:.3} → {:.3}", mean(first, k), mean(last, k)))
        .collect();
    println!(
        "{phase}: first {window} vs last {window} of {} iterations: {}",
        curve.len(),
        changes.join(", ")
    );
}
