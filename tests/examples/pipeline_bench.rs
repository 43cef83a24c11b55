//! End-to-end environment steps/s of a local run (coordinator, learner, actors as processes on
//! loopback) against the raw environment steps/s of the same actors in the same run (time inside
//! `VecEnv::step` only), with 1 and 2 actor processes. The pipeline's cost is 1 − pipeline / raw.
//!
//! `cargo build --release -p hover-coordinator -p hover-train -p hover-actor --bins &&
//!  cargo run --release -p hover-tests --example pipeline_bench`

use std::time::{Duration, Instant};

use hover_proto::Role;
use hover_tests::{status, wait_for, LocalRun, TINY_CONFIG};

fn measure(actors: usize, seconds: u64) -> (f64, f64) {
    let config = TINY_CONFIG
        .replace("num_envs = 2", "num_envs = 16")
        .replace("steps_per_env = 4", "steps_per_env = 24")
        .replace("oracle_iterations = 3", "oracle_iterations = 100000")
        .replace("oracle_minutes = 10.0", "oracle_minutes = 60.0");
    let run = LocalRun::new(&config);
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let _actors: Vec<_> = (0..actors).map(|i| run.actor(i)).collect();
    let address = run.address();
    wait_for(&address, Duration::from_secs(120), |s| {
        s.participants
            .iter()
            .filter(|p| p.role() == Role::Actor && p.stats.as_ref().is_some_and(|st| st.env_steps > 0))
            .count()
            == actors
    })
    .unwrap_or_else(|| panic!("actors did not start{}", run.logs_text()));
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(seconds) {
        std::thread::sleep(Duration::from_millis(500));
    }
    let reply = status(&address).expect("status");
    let actor_stats: Vec<_> = reply
        .participants
        .iter()
        .filter(|p| p.role() == Role::Actor)
        .filter_map(|p| p.stats.clone())
        .collect();
    let pipeline: f64 = actor_stats.iter().map(|s| s.steps_per_second).sum();
    let raw: f64 = actor_stats
        .iter()
        .map(|s| s.gauges.get("raw_env_steps_per_second").copied().unwrap_or(0.0))
        .sum();
    (pipeline, raw)
}

fn main() {
    let seconds = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    println!("actors | pipeline env steps/s | raw env steps/s | pipeline / raw");
    for actors in [1, 2] {
        let (pipeline, raw) = measure(actors, seconds);
        println!(
            "{actors:>6} | {pipeline:>20.0} | {raw:>15.0} | {:>14.3}",
            pipeline / raw.max(1e-9)
        );
    }
}
