//! Contract: the same seed and actions give bit-identical outputs whatever the thread count.

use hover_actor::sim::Engine;

use crate::env_support::{random_actions, small_env_on};
use crate::sim_support::engines;

fn run(engine: Engine, threads: usize, seed: u64) -> Vec<Vec<u32>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut env = small_env_on(engine, 6, seed);
        let actions = random_actions(40, env.num_envs() * env.num_actions(), 11);
        let mut trace = Vec::new();
        for a in &actions {
            let b = env.step(a).unwrap();
            let mut bits: Vec<u32> = b
                .teacher
                .iter()
                .chain(&b.critic)
                .chain(&b.student)
                .map(|v| v.to_bits())
                .collect();
            bits.extend(b.rewards.iter().map(|v| v.to_bits()));
            bits.extend(b.terminated.iter().chain(&b.truncated).map(|&d| d as u32));
            trace.push(bits);
        }
        trace
    })
}

#[test]
fn same_seed_same_outputs_on_one_and_two_threads() {
    for engine in engines("same_seed_same_outputs_on_one_and_two_threads") {
        let one = run(engine, 1, 5);
        let two = run(engine, 2, 5);
        assert_eq!(one.len(), two.len());
        for (step, (a, b)) in one.iter().zip(&two).enumerate() {
            assert!(a == b, "{engine}: outputs differ at step {step}");
        }
    }
}

#[test]
fn different_seeds_give_different_episodes() {
    for engine in engines("different_seeds_give_different_episodes") {
        assert_ne!(run(engine, 2, 5)[0], run(engine, 2, 6)[0], "{engine}");
    }
}
