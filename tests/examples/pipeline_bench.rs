//! What the distributed pipeline costs in learning: the same run config for the same budget of oracle
//! PPO through `hover-train` (one process) and through a local run (coordinator, learner and actors as
//! processes on loopback) with 1 and 2 actors (`--actors`), which share the config's environments as
//! `hover run --local` has them do. Prints per pipeline the iterations, the wall-clock minutes and
//! iterations per minute, the env steps the learner used, the env steps the actors produced, the stale
//! (dropped) fraction, and a quick evaluation of the final oracle on the training clips (every clip from
//! its start, mean action), with the pace's ratio to `hover-train`'s measured in the same run.
//!
//! The budget is minutes (`--minutes`, every pipeline the same wall-clock time) or iterations
//! (`--iterations`, every pipeline the same number of updates). With equal iterations the evaluations
//! compare what each pipeline's data taught, free of how far each got: early in training survival moves by
//! tens of points within a few dozen iterations.
//!
//! ```sh
//! cargo build --release -p hover-cli -p hover-train -p hover-actor --bins &&
//!   cargo run --release -p hover-tests --example pipeline_bench -- --minutes 5
//! # the same number of updates each, the local run with one actor only:
//! cargo run --release -p hover-tests --example pipeline_bench -- --iterations 300 --actors 1
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use hover_actor::eval::{evaluate, EvalConfig};
use hover_actor::role::RolloutConfig;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_proto::Role;
use hover_tests::{binary, curve_column, phase_name, status, LocalRun};

/// How long every pipeline trains.
#[derive(Clone, Copy)]
enum Budget {
    Minutes(f64),
    Iterations(u64),
}

struct Outcome {
    pipeline: String,
    iterations: usize,
    seconds: f64,
    used_steps: u64,
    produced_steps: u64,
    stale_chunks: u64,
    survival: f64,
    mpjpe_mm: f64,
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut budget, mut config_path) = (Budget::Minutes(5.0), PathBuf::from("configs/quickstart.toml"));
    let mut actor_counts = vec![1, 2];
    while let Some(flag) = args.next() {
        let value = args.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--minutes" => budget = Budget::Minutes(value.parse().expect("--minutes: a number")),
            "--iterations" => budget = Budget::Iterations(value.parse().expect("--iterations: a whole number")),
            "--config" => config_path = value.into(),
            "--actors" => {
                actor_counts = value
                    .split(',')
                    .map(|n| n.trim().parse().expect("--actors: whole numbers, e.g. 1,2"))
                    .collect()
            }
            other => panic!("unknown flag {other} (expected --minutes M, --iterations N, --actors 1,2, --config FILE)"),
        }
    }
    let text = oracle_only(&config_path, budget);
    let config = RolloutConfig::from_toml(&text).expect("the run config");
    let batch = (config.env.num_envs * config.schedule.steps_per_env) as u64;
    let scratch = tempfile::tempdir().expect("a scratch directory");

    let mut outcomes = vec![through_hover_train(&text, scratch.path(), batch, &config)];
    for &actors in &actor_counts {
        outcomes.push(through_local_run(&text, actors, batch, &config));
    }

    let budget = match budget {
        Budget::Minutes(m) => format!("{m} minutes"),
        Budget::Iterations(n) => format!("{n} iterations"),
    };
    println!(
        "\n{budget} of oracle PPO, {} environments × {} steps per update\n",
        config.env.num_envs, config.schedule.steps_per_env
    );
    println!("| pipeline | iterations | minutes | iterations/min | ÷ hover-train | env steps used | env steps produced | stale | survival | E_mpjpe (mm) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let pace = |o: &Outcome| o.iterations as f64 / (o.seconds / 60.0).max(1e-9);
    let base_pace = pace(&outcomes[0]);
    for o in &outcomes {
        let stale = if o.produced_steps == 0 {
            0.0
        } else {
            1.0 - o.used_steps as f64 / o.produced_steps as f64
        };
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.2} | {} | {} | {:.1} % ({} chunks) | {:.1} % | {:.1} |",
            o.pipeline,
            o.iterations,
            o.seconds / 60.0,
            pace(o),
            pace(o) / base_pace,
            o.used_steps,
            o.produced_steps,
            100.0 * stale.max(0.0),
            o.stale_chunks,
            100.0 * o.survival,
            o.mpjpe_mm
        );
    }
}

/// The config at `path` with an oracle phase of the budget (and no other limit before it).
fn oracle_only(path: &Path, budget: Budget) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut table: toml::Table = text.parse().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let schedule = table
        .entry("schedule")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .expect("[schedule] is a table");
    let (minutes, iterations) = match budget {
        Budget::Minutes(m) => (m, 1_000_000),
        Budget::Iterations(n) => (1e6, n as i64),
    };
    schedule.insert("oracle_minutes".into(), minutes.into());
    schedule.insert("oracle_iterations".into(), iterations.into());
    toml::to_string(&table).expect("the config serialises")
}

fn through_hover_train(text: &str, scratch: &Path, batch: u64, config: &RolloutConfig) -> Outcome {
    let config_file = scratch.join("run.toml");
    std::fs::write(&config_file, text).expect("writing the config");
    let out = scratch.join("hover-train");
    println!("hover-train ...");
    let started = Instant::now();
    let status = Command::new(binary("hover-train"))
        .arg("--config")
        .arg(&config_file)
        .args(["--phases", "oracle", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("hover-train starts");
    assert!(status.success(), "hover-train failed: {status}");
    let seconds = started.elapsed().as_secs_f64();
    let iterations = curve_rows(&out.join("oracle_progress.csv"));
    let (survival, mpjpe_mm) = quick_evaluation(&out.join("oracle/policy.safetensors"), config);
    Outcome {
        pipeline: "hover-train".into(),
        iterations,
        seconds,
        used_steps: iterations as u64 * batch,
        produced_steps: iterations as u64 * batch,
        stale_chunks: 0,
        survival,
        mpjpe_mm,
    }
}

fn through_local_run(text: &str, actors: usize, batch: u64, config: &RolloutConfig) -> Outcome {
    println!("local run, {actors} actor(s) ...");
    let started = Instant::now();
    let run = LocalRun::new(text);
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    // As `hover run --local`: the actors share the config's environments, so that each version's update
    // takes one rollout from every actor.
    let share = config.env.num_envs / actors;
    let _actors: Vec<_> = (0..actors)
        .map(|i| run.actor_with_envs(i, (actors > 1).then_some(share)))
        .collect();
    let address = run.address();
    let limit = Instant::now() + Duration::from_secs(3600);
    let mut produced = 0;
    // Until the run leaves the oracle phase; the actors' counts as last seen in it.
    loop {
        assert!(
            Instant::now() < limit,
            "the oracle phase did not end{}",
            run.logs_text()
        );
        std::thread::sleep(Duration::from_millis(500));
        let Some(reply) = status(&address) else { continue };
        if phase_name(&reply) != "oracle" && !phase_name(&reply).is_empty() {
            break;
        }
        produced = reply
            .participants
            .iter()
            .filter(|p| p.role() == Role::Actor)
            .filter_map(|p| p.stats.as_ref())
            .map(|s| s.env_steps)
            .sum();
    }
    let seconds = started.elapsed().as_secs_f64();
    let curve = run.dir.path().join("learner/oracle_progress.csv");
    let iterations = curve_rows(&curve);
    let stale_chunks = curve_column(&curve, "Perf/stale_chunks").last().copied().unwrap_or(0.0) as u64;
    let policy = newest_oracle_policy(&run.run_dir().join("checkpoints"));
    let (survival, mpjpe_mm) = quick_evaluation(&policy, config);
    Outcome {
        pipeline: format!("local, {actors} actor{}", if actors == 1 { "" } else { "s" }),
        iterations,
        seconds,
        used_steps: iterations as u64 * batch,
        produced_steps: produced,
        stale_chunks,
        survival,
        mpjpe_mm,
    }
}

fn curve_rows(csv: &Path) -> usize {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    text.lines().count().saturating_sub(1)
}

/// The policy of the store's oracle checkpoint of the highest iteration.
fn newest_oracle_policy(store: &Path) -> PathBuf {
    let mut oracles: Vec<PathBuf> = std::fs::read_dir(store)
        .unwrap_or_else(|e| panic!("{}: {e}", store.display()))
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| {
            path.file_name()
                .is_some_and(|n| n.to_string_lossy().contains("-oracle-"))
        })
        .collect();
    oracles.sort();
    oracles.pop().expect("an oracle checkpoint").join("policy.safetensors")
}

/// Survival and E_mpjpe of the oracle at `policy` over the training clips.
fn quick_evaluation(policy: &Path, config: &RolloutConfig) -> (f64, f64) {
    let bytes = std::fs::read(policy).unwrap_or_else(|e| panic!("{}: {e}", policy.display()));
    let policy = MlpPolicy::from_safetensors(&bytes).expect("the oracle's policy");
    let model = RobotModel::h1();
    let motions = config.motions.load(&model).expect("the run's motions");
    let eval = EvalConfig {
        env: config.env.clone(),
        seeds: vec![0],
        randomize: false,
        switches: Vec::new(),
        ..EvalConfig::default()
    };
    let results = evaluate("oracle", &policy, &model, motions, &eval).expect("the evaluation");
    let all = &results.modes[0].summary.mean.all;
    (all.survival, all.mpjpe_mm)
}
