//! The shipped configurations load, and a tiny run trains, distils and leaves checkpoints.

use std::path::Path;

use hover_learner::{Checkpoint, DistillationLoss, PpoDims, PpoLearner};
use hover_train::{distill_student, train_oracle, RunConfig};

fn config_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs").join(name)
}

#[test]
fn quickstart_config_loads() {
    let config = RunConfig::load(Some(&config_path("quickstart.toml")), &[]).unwrap();
    assert_eq!(config.name, "quickstart");
    assert!(config.env.rewards.scale_by_dt);
}

#[test]
fn the_quickstart_randomises_only_the_students_command() {
    let config = RunConfig::load(Some(&config_path("quickstart.toml")), &[]).unwrap();
    let r = &config.env.randomization;
    let physical = [
        r.friction.enabled,
        r.link_mass.enabled,
        r.torso_com.enabled,
        r.pd_gains.enabled,
        r.torque_noise.enabled,
        r.push.enabled,
        r.control_delay.enabled,
    ];
    assert_eq!(physical, [false; 7]);
    assert!(
        !config.env.randomization_curriculum.enabled,
        "the noise at full amplitude from the start"
    );
    assert!(r.observation_noise.enabled);
    let scales: Vec<_> = r
        .observation_noise
        .scales
        .iter()
        .map(|(k, &v)| (k.as_str(), v))
        .collect();
    assert_eq!(scales, [("command", 0.02)]);
}

#[test]
fn the_official_config_loads_with_the_official_student_trainer() {
    let config = RunConfig::load(Some(&config_path("hover_official.toml")), &[]).unwrap();
    let dagger = &config.dagger;
    assert_eq!(dagger.loss, DistillationLoss::Norm);
    assert_eq!((dagger.num_learning_epochs, dagger.num_mini_batches), (1, 1));
    assert_eq!((dagger.max_grad_norm, dagger.replay_batches), (Some(0.2), 1));
    assert_eq!(dagger.learning_rate, 5e-4);
}

#[test]
fn tiny_run_trains_distils_and_checkpoints() {
    let overrides: Vec<String> = [
        "env.num_envs=2",
        "schedule.steps_per_env=4",
        "schedule.oracle_iterations=2",
        "schedule.distill_iterations=2",
        "ppo.actor_hidden=[32]",
        "ppo.critic_hidden=[32]",
        "dagger.hidden=[32]",
    ]
    .map(String::from)
    .to_vec();
    let config = RunConfig::load(Some(&config_path("quickstart.toml")), &overrides).unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut oracle_iterations = 0;
    let oracle = train_oracle(&config, out.path(), |_| oracle_iterations += 1).unwrap();
    assert_eq!(oracle_iterations, 2);
    assert_eq!(oracle.iteration(), 2);
    let mut distill_iterations = 0;
    distill_student(&config, &oracle, out.path(), |it| {
        distill_iterations += 1;
        assert!(it.value("Loss/distillation").is_some_and(f64::is_finite));
    })
    .unwrap();
    assert_eq!(distill_iterations, 2);
    for dir in ["oracle", "student"] {
        Checkpoint::read_from_dir(&out.path().join(dir))
            .unwrap()
            .verify()
            .unwrap();
    }
    let csv = std::fs::read_to_string(out.path().join("oracle_progress.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    assert!(csv.starts_with("iteration,Train/mean_reward,Train/mean_episode_length"));
    assert!(csv.lines().next().unwrap().contains("Episode_Reward/"));
}

#[test]
fn an_oracle_of_other_widths_is_refused_naming_both() {
    let config = RunConfig::load(Some(&config_path("quickstart.toml")), &["env.num_envs=2".into()]).unwrap();
    let dims = PpoDims {
        observations: 5,
        critic_observations: 6,
        actions: 19,
    };
    let oracle = PpoLearner::new(config.ppo.clone(), dims).unwrap();
    let out = tempfile::tempdir().unwrap();
    let error = distill_student(&config, &oracle, out.path(), |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("takes 5 observations") && error.contains("913"),
        "{error}"
    );
}
