//! The baseline configurations select the student observation and their masks, and a baseline trains
//! with PPO on the student observation and publishes a student-sized acting policy.

use std::path::{Path, PathBuf};

use hover_core::command::{MaskSamplerConfig, NamedMode};
use hover_core::policy::MlpPolicy;
use hover_train::{distill_student, train_oracle, PolicyObservation, RunConfig, POLICY_FILE};

fn baseline(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/baselines")
        .join(name)
}

#[test]
fn every_specialist_config_fixes_its_mode_on_the_student_observation() {
    let modes = [
        NamedMode::ExBody,
        NamedMode::HumanPlus,
        NamedMode::H2o,
        NamedMode::OmniH2o,
        NamedMode::LeftHand,
        NamedMode::RightHand,
        NamedMode::TwoHands,
        NamedMode::Head,
    ];
    for mode in modes {
        let file = baseline(&format!("specialist_{}.toml", mode.name()));
        let config = RunConfig::load(Some(&file), &[]).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert_eq!(
            config.oracle.observation,
            PolicyObservation::Student,
            "{}",
            file.display()
        );
        assert_eq!(config.env.masks.sampler, MaskSamplerConfig::Fixed { mode });
        assert_eq!(config.schedule.distill_iterations, 0);
    }
}

#[test]
fn every_baseline_trains_on_the_quickstart_motions_and_randomisation() {
    let quickstart = RunConfig::load(Some(&baseline("../quickstart.toml")), &[]).unwrap();
    for entry in std::fs::read_dir(baseline("")).unwrap() {
        let file = entry.unwrap().path();
        let config = RunConfig::load(Some(&file), &[]).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert_eq!(config.motions, quickstart.motions, "{}", file.display());
        assert_eq!(
            config.env.randomization,
            quickstart.env.randomization,
            "{}",
            file.display()
        );
        assert_eq!(
            config.env.randomization_curriculum,
            quickstart.env.randomization_curriculum,
            "{}",
            file.display()
        );
    }
}

#[test]
fn multimode_rl_uses_the_distillation_masks() {
    let config = RunConfig::load(Some(&baseline("multimode_rl.toml")), &[]).unwrap();
    let quickstart = RunConfig::load(Some(&baseline("../quickstart.toml")), &[]).unwrap();
    assert_eq!(config.oracle.observation, PolicyObservation::Student);
    assert_eq!(config.env.masks, quickstart.env.masks);
}

#[test]
fn a_specialist_trains_on_the_student_observation_and_cannot_be_distilled() {
    let overrides: Vec<String> = [
        "env.num_envs=2",
        "schedule.steps_per_env=4",
        "schedule.oracle_iterations=1",
        "ppo.actor_hidden=[16]",
        "ppo.critic_hidden=[16]",
    ]
    .map(String::from)
    .to_vec();
    let config = RunConfig::load(Some(&baseline("specialist_h2o.toml")), &overrides).unwrap();
    let out = tempfile::tempdir().unwrap();
    let learner = train_oracle(&config, out.path(), |_| {}).unwrap();
    let bytes = std::fs::read(out.path().join("oracle").join(POLICY_FILE)).unwrap();
    let policy = MlpPolicy::from_safetensors(&bytes).unwrap();
    assert_eq!(policy.input_size(), 1782, "the student observation");
    let e = distill_student(&config, &learner, out.path(), |_| {}).unwrap_err();
    assert!(e.to_string().contains("no distillation phase"), "{e}");
}
