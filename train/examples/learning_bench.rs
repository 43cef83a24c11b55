//! The learning benchmark: trains the oracle and the student with a fixed budget, evaluates both with
//! the paper's protocol (every clip from its start, mean action, no randomisation), and prints one
//! table — per clip survival and E_mpjpe of the oracle, per mode survival, E_mpjpe and E_g-mpjpe of the
//! student — on the training clips and on held-out clips the policies never trained on: the built-in
//! standing clips the run's motions leave out, and, where the reference motions are present
//! (`shared/reference/motions` beside the workspace, or `--reference DIR`), their standing clips
//! retargeted on the fly.
//!
//! ```sh
//! cargo run --release -p hover-train --example learning_bench -- --config configs/quickstart.toml
//! # evaluate a finished run instead of training one:
//! cargo run --release -p hover-train --example learning_bench -- --evaluate runs/learning_bench
//! # a new student from an oracle trained earlier:
//! cargo run --release -p hover-train --example learning_bench -- --oracle runs/learning_bench/oracle --out runs/student_b
//! ```
//!
//! It writes `learning_bench.md` and `learning_bench.json` into the run directory.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::Parser;
use hover_actor::eval::{evaluate, table_modes, EvalConfig, EvalResults};
use hover_actor::role::env_spec;
use hover_core::file_names::{ENV_SPEC_FILE, RUN_CONFIG_FILE};
use hover_core::math::{wrap_angle, yaw, DQuat};
use hover_core::motion::{builtin, gait_summary, import_file, ImportOptions, MotionClip, MotionLibrary};
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_learner::PpoLearner;
use hover_train::{distill_student, load_motions, load_oracle, save_phase, train_oracle, RunConfig, POLICY_FILE};

#[derive(Parser)]
#[command(about = "Train with a fixed budget, evaluate on training and held-out clips, print one table")]
struct Cli {
    /// Run configuration (TOML).
    #[arg(long, default_value = "configs/quickstart.toml")]
    config: PathBuf,
    /// Dotted overrides, as `hover-train --set`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Minutes of oracle PPO (default: the config's schedule).
    #[arg(long)]
    oracle_minutes: Option<f64>,
    /// Minutes of DAgger (default: the config's schedule).
    #[arg(long)]
    distill_minutes: Option<f64>,
    /// Distil this oracle checkpoint (an earlier run's `oracle/`) instead of training one; its policy is
    /// copied into the run directory and evaluated with the student.
    #[arg(long, value_name = "DIR")]
    oracle: Option<PathBuf>,
    /// The run directory.
    #[arg(long, default_value = "runs/learning_bench")]
    out: PathBuf,
    /// Evaluate the run in this directory (its config.toml, oracle/ and student/) instead of training.
    #[arg(long)]
    evaluate: Option<PathBuf>,
    /// The reference motions (default: `shared/reference/motions` beside the workspace, if present).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Play at most this many seconds of each held-out reference clip.
    #[arg(long, default_value_t = 10.0)]
    max_reference_seconds: f64,
    /// Also write the evaluated policies as a deployable set into this directory: `config.toml`,
    /// `oracle/` and `student/` with `policy.safetensors` and `env_spec.pb`, and the tables.
    #[arg(long)]
    export: Option<PathBuf>,
}

/// Built-in clips of the standing family: what a standing tracker is asked to generalise to.
const STANDING_PREFIXES: [&str; 6] = ["stand_", "wave_", "reach_", "torso_turn_", "crouch_", "squat_"];

/// A reference clip counts as standing when its pelvis travels less than this (m) ...
const STANDING_MAX_TRAVEL_M: f64 = 0.5;
/// ... and stays within this fraction of its first height (no crawling, rolling or jumping) ...
const STANDING_HEIGHT_BAND: f64 = 0.15;
/// ... and its heading spans less than this (rad): a turn on the spot (DeepMimic's `dance_spin`, a full
/// turn in one second) belongs with the turning clips, not the standing ones.
const STANDING_MAX_TURN_RAD: f64 = std::f64::consts::FRAC_PI_2;

fn main() -> Result<()> {
    let cli = Cli::parse();
    let model = RobotModel::h1();
    let run_dir = cli.evaluate.clone().unwrap_or_else(|| cli.out.clone());
    let config = if let Some(run) = &cli.evaluate {
        RunConfig::load(Some(&run.join(RUN_CONFIG_FILE)), &[])?
    } else {
        let mut overrides = cli.overrides.clone();
        if let Some(m) = cli.oracle_minutes {
            overrides.push(format!("schedule.oracle_minutes={m}"));
        }
        if let Some(m) = cli.distill_minutes {
            overrides.push(format!("schedule.distill_minutes={m}"));
        }
        let config = RunConfig::load(Some(&cli.config), &overrides)?;
        train(&config, &cli.out, cli.oracle.as_deref())?;
        config
    };

    let training = load_motions(&config.motions, &model)?;
    let held_out = held_out_clips(
        &model,
        &training,
        reference_dir(&cli).as_deref(),
        cli.max_reference_seconds,
    )?;
    println!(
        "evaluating on {} training clips and {} held-out clips",
        training.len(),
        held_out.len()
    );
    let oracle = read_policy(&run_dir.join("oracle"))?;
    let student = read_policy(&run_dir.join("student"))?;
    let mut sets = vec![("training", training)];
    if !held_out.is_empty() {
        sets.push(("held-out", Arc::new(held_out)));
    }
    let mut results = Vec::new();
    for (name, motions) in &sets {
        let oracle_results = evaluate_policy("oracle", &oracle, &model, motions, &config, None)?;
        let student_results = evaluate_policy(
            "student",
            &student,
            &model,
            motions,
            &config,
            Some(max_seconds(&cli, name)),
        )?;
        results.push((name.to_string(), oracle_results, student_results));
    }
    let table = markdown(&results);
    println!("\n{table}");
    let md = run_dir.join("learning_bench.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    let json = run_dir.join("learning_bench.json");
    let values: Vec<_> = results
        .iter()
        .map(|(set, o, s)| serde_json::json!({ "set": set, "oracle": o, "student": s }))
        .collect();
    std::fs::write(&json, serde_json::to_string_pretty(&values)?)
        .with_context(|| format!("writing {}", json.display()))?;
    println!("wrote {} and {}", md.display(), json.display());
    if let Some(dir) = &cli.export {
        export(&run_dir, dir, &config, &model)?;
        println!("exported the policies to {}", dir.display());
    }
    Ok(())
}

/// Copies the run's acting policies, its config and the benchmark's tables into `dir`, with the
/// environment spec each phase's checkpoints carry.
fn export(run_dir: &Path, dir: &Path, config: &RunConfig, model: &RobotModel) -> Result<()> {
    use prost::Message;

    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join(RUN_CONFIG_FILE), config.to_toml()?)?;
    for name in ["learning_bench.md", "learning_bench.json"] {
        std::fs::copy(run_dir.join(name), dir.join(name)).with_context(|| format!("copying {name}"))?;
    }
    for (phase, env) in [
        ("oracle", config.env.clone()),
        ("student", config.env.clone().for_student_policy()),
    ] {
        let out = dir.join(phase);
        std::fs::create_dir_all(&out)?;
        std::fs::copy(run_dir.join(phase).join(POLICY_FILE), out.join(POLICY_FILE))
            .with_context(|| format!("copying the {phase} policy"))?;
        let spec = env_spec(model, &env).map_err(|e| anyhow::anyhow!("{phase} environment spec: {e}"))?;
        std::fs::write(out.join(ENV_SPEC_FILE), spec.encode_to_vec())?;
    }
    Ok(())
}

fn max_seconds(cli: &Cli, set: &str) -> f64 {
    if set == "training" {
        f64::INFINITY
    } else {
        cli.max_reference_seconds
    }
}

fn train(config: &RunConfig, out: &Path, trained_oracle: Option<&Path>) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join(RUN_CONFIG_FILE), config.to_toml()?)?;
    let oracle = match trained_oracle {
        Some(dir) => copy_oracle(dir, &out.join("oracle"))?,
        None => train_oracle(config, out, |it| {
            if it.iteration % 50 == 0 {
                println!("{}", it.line("oracle"));
            }
        })?,
    };
    distill_student(config, &oracle, out, |it| {
        if it.iteration % 50 == 0 {
            println!("{}", it.line("distill"));
        }
    })?;
    Ok(())
}

/// Loads the oracle checkpoint in `dir` and writes it with its acting policy into `copy`.
fn copy_oracle(dir: &Path, copy: &Path) -> Result<PpoLearner> {
    let oracle = load_oracle(dir).with_context(|| format!("loading the oracle in {}", dir.display()))?;
    save_phase(copy, &oracle.checkpoint()?, &oracle.export_acting_policy()?)?;
    Ok(oracle)
}

fn read_policy(phase_dir: &Path) -> Result<MlpPolicy> {
    let path = phase_dir.join(POLICY_FILE);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    MlpPolicy::from_safetensors(&bytes).with_context(|| format!("loading {}", path.display()))
}

fn evaluate_policy(
    label: &str,
    policy: &MlpPolicy,
    model: &RobotModel,
    motions: &Arc<MotionLibrary>,
    config: &RunConfig,
    max_clip_seconds: Option<f64>,
) -> Result<EvalResults> {
    let eval = EvalConfig {
        env: config.env.clone(),
        modes: table_modes().to_vec(),
        seeds: vec![0],
        randomize: false,
        max_clip_seconds: max_clip_seconds.filter(|s| s.is_finite()),
        switches: Vec::new(),
        ..EvalConfig::default()
    };
    Ok(evaluate(label, policy, model, motions.clone(), &eval)?)
}

fn reference_dir(cli: &Cli) -> Option<PathBuf> {
    if let Some(dir) = &cli.reference {
        return Some(dir.clone());
    }
    let beside = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/motions");
    if beside.is_dir() {
        Some(beside)
    } else {
        println!(
            "no reference motions at {}: the held-out set is the built-in clips alone",
            beside.display()
        );
        None
    }
}

/// The built-in standing clips the training set leaves out, then the reference's standing clips.
fn held_out_clips(
    model: &RobotModel,
    training: &MotionLibrary,
    reference: Option<&Path>,
    max_seconds: f64,
) -> Result<MotionLibrary> {
    let mut held_out = MotionLibrary::new();
    for clip in builtin::library().clips() {
        let standing = STANDING_PREFIXES.iter().any(|p| clip.name.starts_with(p));
        if standing && training.by_name(&clip.name).is_none() {
            held_out.push(clip.clone())?;
        }
    }
    let Some(dir) = reference else {
        return Ok(held_out);
    };
    for file in reference_files(dir)? {
        let clip = match import_file(model, &file, &ImportOptions::default()) {
            Ok(clip) => clip,
            Err(e) => {
                println!("held-out: skipping {}: {e}", file.display());
                continue;
            }
        };
        if is_standing(model, &clip, max_seconds) {
            println!("held-out: {} ({:.1} s)", clip.name, clip.duration().min(max_seconds));
            held_out.push(clip)?;
        }
    }
    Ok(held_out)
}

fn reference_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let sub = entry?.path();
        if !sub.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&sub)? {
            let path = file?.path();
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let motion = name.ends_with(".bvh") || (name.ends_with(".txt") && name.starts_with("humanoid3d_"));
            if motion {
                files.push(path);
            }
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("no BVH or DeepMimic motions under {}", dir.display());
    }
    Ok(files)
}

/// Little travel, a steady pelvis height and little turning over the part that is played.
fn is_standing(model: &RobotModel, clip: &MotionClip, max_seconds: f64) -> bool {
    let frames = clip.frames();
    let played = ((max_seconds * clip.fps).ceil() as usize + 1).min(frames.root_positions.len());
    let first = frames.root_positions[0].z;
    let steady = frames.root_positions[..played]
        .iter()
        .all(|p| (p.z - first).abs() <= STANDING_HEIGHT_BAND * first);
    steady
        && heading_span(&frames.root_rotations[..played]) < STANDING_MAX_TURN_RAD
        && gait_summary(model, clip).travel < STANDING_MAX_TRAVEL_M
}

/// The range of the unwrapped heading (rad): 2π for a full turn, while frame-to-frame jitter, which a sum
/// of the steps would add up, stays small.
fn heading_span(rotations: &[DQuat]) -> f64 {
    let (mut heading, mut low, mut high) = (0.0f64, 0.0f64, 0.0f64);
    for pair in rotations.windows(2) {
        heading += wrap_angle(yaw(pair[1]) - yaw(pair[0]));
        (low, high) = (low.min(heading), high.max(heading));
    }
    high - low
}

fn markdown(results: &[(String, EvalResults, EvalResults)]) -> String {
    let mut out = String::new();
    for (set, oracle, student) in results {
        let m = &oracle.modes[0];
        let seed = &m.seeds[0];
        let survived = seed.episodes.iter().filter(|e| e.survived).count();
        out += &format!(
            "### Oracle, {set} clips: {survived} of {} survive, E_mpjpe {:.1} mm, E_g-mpjpe {:.1} mm\n\n",
            seed.episodes.len(),
            m.summary.mean.all.mpjpe_mm,
            m.summary.mean.all.g_mpjpe_mm
        );
        out += "| clip | survived | end | E_mpjpe (mm) |\n|---|---|---|---|\n";
        for e in &seed.episodes {
            out += &format!(
                "| {} | {} | {} | {:.1} |\n",
                e.clip,
                if e.survived { "yes" } else { "no" },
                e.end,
                e.mpjpe_mm
            );
        }
        out += &format!(
            "\n### Student, {set} clips\n\n| mode | survival | E_mpjpe (mm) | E_g-mpjpe (mm) |\n|---|---|---|---|\n"
        );
        for mode in &student.modes {
            let a = &mode.summary.mean.all;
            out += &format!(
                "| {} | {:.1} % | {:.1} | {:.1} |\n",
                mode.mode,
                a.survival * 100.0,
                a.mpjpe_mm,
                a.g_mpjpe_mm
            );
        }
        out += "\n";
    }
    out
}
