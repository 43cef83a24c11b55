//! `hover eval` and `hover report`.

use std::path::PathBuf;
use std::time::Instant;

use crate::report::{write_report, Comparison, View};
use anyhow::{bail, Context, Result};
use clap::Args;
use hover_actor::eval::{evaluate, table_modes, EvalConfig, EvalResults, PolicyInput};
use hover_actor::sim::Engine;
use hover_coordinator::evaluation::{
    find_run_config, motion_source_from_arg, read_eval_file, resolve_policy, write_eval_outputs, EvalFile, Role,
    RunEnvironment, EVAL_JSON, EVAL_MARKDOWN,
};
use hover_core::command::NamedMode;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A policy.safetensors, a phase directory holding one (RUN/student, RUN/oracle), or a run
    /// directory (its student, else its oracle).
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// `builtin` or a motion library file; by default the run's motions.
    #[arg(long)]
    pub motions: Option<String>,
    /// The run configuration whose environment is used; by default the run's config.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// `all` (the eight table modes) or a comma-separated list (exbody, humanplus, h2o, omnih2o,
    /// left_hand, right_hand, two_hands, head, full). Ignored for an oracle.
    #[arg(long, default_value = "all")]
    pub modes: String,
    /// Number of seeds (0, 1, ...); spreads are over these.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Keep the run's domain randomisation.
    #[arg(long)]
    pub randomize: bool,
    /// Play at most this many seconds of each clip.
    #[arg(long)]
    pub max_clip_seconds: Option<f64>,
    /// Skip the scripted mode switches (ExBody → H2O, HumanPlus → OmniH2O at mid-clip).
    #[arg(long)]
    pub no_switches: bool,
    /// The policy's role in the report (a teacher-observation policy is always the oracle).
    #[arg(long, value_enum, default_value = "generalist")]
    pub role: Role,
    /// Name in reports; by default the run directory's name.
    #[arg(long)]
    pub label: Option<String>,
    /// The physics engine to evaluate in (`rapier`, `mujoco`); by default the run's. An engine other
    /// than the run's is a sim2sim evaluation: the policy is also evaluated in the run's engine and
    /// sim2sim.md puts the two side by side.
    #[arg(long)]
    pub engine: Option<Engine>,
    /// Directory for eval.json and eval.md.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Evaluation directories (or eval.json files) of `hover eval`: one generalist, the specialists,
    /// optionally multi-mode RL baselines and the oracle.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Episodes the tables average over.
    #[arg(long, value_enum, default_value = "all")]
    pub episodes: View,
    /// Directory for report.md, report.csv and the radar charts.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_modes(text: &str) -> Result<Vec<NamedMode>> {
    if text == "all" {
        return Ok(table_modes().to_vec());
    }
    text.split(',')
        .map(|name| name.parse::<NamedMode>().context("--modes (or `all`)"))
        .collect()
}

pub fn run_eval(args: &EvalArgs) -> Result<()> {
    let model = RobotModel::h1();
    let policy_path = resolve_policy(&args.checkpoint)?;
    let config_path = args.config.clone().or_else(|| find_run_config(&policy_path));
    let run = match &config_path {
        Some(path) => RunEnvironment::read(path)?,
        None => RunEnvironment::defaults(),
    };
    let motion_source = args
        .motions
        .as_deref()
        .map_or(run.motions.clone(), motion_source_from_arg);
    let motions = motion_source
        .load(&model)
        .with_context(|| format!("loading the motions {motion_source:?}"))?;
    let bytes = std::fs::read(&policy_path).with_context(|| format!("reading {}", policy_path.display()))?;
    let policy = MlpPolicy::from_safetensors(&bytes).with_context(|| format!("loading {}", policy_path.display()))?;
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let mut config = EvalConfig {
        env: run.env,
        modes: parse_modes(&args.modes)?,
        seeds: (0..args.seeds).collect(),
        randomize: args.randomize,
        max_clip_seconds: args.max_clip_seconds,
        ..EvalConfig::default()
    };
    if args.no_switches {
        config.switches.clear();
    }
    let label = args.label.clone().unwrap_or_else(|| run_label(&policy_path));
    let trained_in = config.env.sim.engine;
    let engine = args.engine.unwrap_or(trained_in);
    println!(
        "evaluating {} in {engine} ({} clips, {} seeds, environment from {})",
        policy_path.display(),
        motions.len(),
        args.seeds,
        config_path
            .as_ref()
            .map_or("the defaults".into(), |p| p.display().to_string())
    );
    let started = Instant::now();
    let mut in_engine = |engine: Engine, out: &std::path::Path| -> Result<EvalResults> {
        config.env.sim.engine = engine;
        let results = evaluate(&label, &policy, &model, motions.clone(), &config)
            .with_context(|| format!("evaluating in {engine}"))?;
        let role = if results.policy_input == PolicyInput::Teacher {
            Role::Oracle
        } else {
            args.role
        };
        let file = EvalFile {
            role,
            policy: policy_path.display().to_string(),
            results,
        };
        write_eval_outputs(out, &file)?;
        print_modes(engine, &file.results);
        Ok(file.results)
    };
    let results = in_engine(engine, &args.out)?;
    if engine != trained_in {
        let reference_dir = args.out.join(trained_in.name());
        let reference = in_engine(trained_in, &reference_dir)?;
        let table = sim2sim_table(&policy_path, trained_in, &reference, engine, &results);
        let path = args.out.join(SIM2SIM_MARKDOWN);
        hover_core::durable::replace_file(&path, table.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        print!("{table}");
        println!("wrote {}", path.display());
    }
    println!(
        "wrote {} and {} in {} ({:.1} s)",
        EVAL_JSON,
        EVAL_MARKDOWN,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The side-by-side table of a sim2sim evaluation.
const SIM2SIM_MARKDOWN: &str = "sim2sim.md";

fn print_modes(engine: Engine, results: &EvalResults) {
    for mode in &results.modes {
        let m = &mode.summary.mean.all;
        println!(
            "{engine:<7} {:<11} survival {:5.1}%  E_g-mpjpe {:7.1} mm  E_mpjpe {:6.1} mm  E_upper-j {:.3}  E_lower-j {:.3}",
            mode.mode,
            m.survival * 100.0,
            m.g_mpjpe_mm,
            m.mpjpe_mm,
            m.upper_joint_rad,
            m.lower_joint_rad
        );
    }
}

/// Survival and tracking per mode in the engine the policy was trained in and in the other.
fn sim2sim_table(
    policy: &std::path::Path,
    trained_in: Engine,
    reference: &EvalResults,
    engine: Engine,
    results: &EvalResults,
) -> String {
    let mut table = format!(
        "# sim2sim: {}\n\nTrained in {trained_in}, evaluated in {trained_in} and {engine} on the same clips and seeds.\n\n\
         | mode | survival {trained_in} | survival {engine} | E_mpjpe {trained_in} (mm) | E_mpjpe {engine} (mm) | E_g-mpjpe {trained_in} (mm) | E_g-mpjpe {engine} (mm) |\n\
         |---|---|---|---|---|---|---|\n",
        policy.display()
    );
    for (a, b) in reference.modes.iter().zip(&results.modes) {
        let mode = &b.mode;
        let (a, b) = (&a.summary.mean.all, &b.summary.mean.all);
        table.push_str(&format!(
            "| {mode} | {:.1} % | {:.1} % | {:.1} | {:.1} | {:.1} | {:.1} |\n",
            a.survival * 100.0,
            b.survival * 100.0,
            a.mpjpe_mm,
            b.mpjpe_mm,
            a.g_mpjpe_mm,
            b.g_mpjpe_mm
        ));
    }
    table
}

/// The run directory's name for `RUN/phase/policy.safetensors`, else the file's parent's name.
fn run_label(policy: &std::path::Path) -> String {
    let phase = policy.parent();
    let run = phase.and_then(|p| {
        let name = p.file_name()?.to_str()?;
        if matches!(name, "student" | "oracle") {
            p.parent()?.file_name()
        } else {
            p.file_name()
        }
    });
    run.map_or_else(|| "policy".into(), |n| n.to_string_lossy().into_owned())
}

pub fn run_report(args: &ReportArgs) -> Result<()> {
    let files = args
        .runs
        .iter()
        .map(|p| read_eval_file(p).map_err(anyhow::Error::from))
        .collect::<Result<Vec<_>>>()?;
    let comparison = Comparison::new(files, args.episodes)?;
    let written = write_report(&comparison, &args.out)?;
    println!("wrote {}", written.markdown.display());
    println!("wrote {}", written.csv.display());
    for chart in &written.charts {
        println!("wrote {}", chart.display());
    }
    Ok(())
}
