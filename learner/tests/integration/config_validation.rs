//! Config defaults are HOVER's settings; unknown fields and out-of-range values are rejected by name.

use hover_learner::config::FieldError;
use hover_learner::{DaggerConfig, DeviceChoice, LearnerError, LearningRateSchedule, PpoConfig, ResolveDevice};

#[test]
fn ppo_defaults_are_the_hover_settings() {
    let config: PpoConfig = toml::from_str("").unwrap();
    assert_eq!(config, PpoConfig::default());
    assert_eq!(config.actor_hidden, vec![512, 256, 128]);
    assert_eq!(config.critic_hidden, vec![512, 256, 128]);
    assert_eq!(config.learning_rate, 1e-3);
    assert_eq!(config.schedule, LearningRateSchedule::Adaptive);
    assert_eq!(config.desired_kl, 0.01);
    assert_eq!((config.gamma, config.lambda, config.clip_param), (0.99, 0.95, 0.2));
    assert_eq!((config.num_learning_epochs, config.num_mini_batches), (5, 4));
    assert_eq!((config.entropy_coef, config.value_loss_coef), (0.005, 1.0));
    assert!(config.use_clipped_value_loss);
    assert_eq!(config.max_grad_norm, 0.2);
    assert_eq!(config.init_std, 1.0);
    assert_eq!(config.device, DeviceChoice::Auto);
    config.validate().unwrap();
    let dagger: DaggerConfig = toml::from_str("").unwrap();
    assert_eq!(
        (dagger.learning_rate, dagger.hidden.clone()),
        (5e-4, vec![512, 256, 128])
    );
    dagger.validate().unwrap();
}

#[test]
fn unknown_fields_are_rejected() {
    let err = toml::from_str::<PpoConfig>("learning_rat = 1e-3").unwrap_err();
    assert!(err.to_string().contains("learning_rat"), "{err}");
    let err = toml::from_str::<PpoConfig>("[adam]\nbeta = 0.9").unwrap_err();
    assert!(err.to_string().contains("beta"), "{err}");
    let err = toml::from_str::<PpoConfig>("device = \"tpu\"").unwrap_err();
    assert!(err.to_string().contains("tpu"), "{err}");
}

#[test]
fn out_of_range_values_name_their_field() {
    let cases: Vec<(PpoConfig, &str)> = vec![
        (
            PpoConfig {
                gamma: 1.5,
                ..PpoConfig::default()
            },
            "gamma",
        ),
        (
            PpoConfig {
                clip_param: 0.0,
                ..PpoConfig::default()
            },
            "clip_param",
        ),
        (
            PpoConfig {
                num_mini_batches: 0,
                ..PpoConfig::default()
            },
            "num_mini_batches",
        ),
        (
            PpoConfig {
                learning_rate: f64::NAN,
                ..PpoConfig::default()
            },
            "learning_rate",
        ),
        (
            PpoConfig {
                actor_hidden: vec![64, 0],
                ..PpoConfig::default()
            },
            "actor_hidden",
        ),
        (
            PpoConfig {
                min_learning_rate: 1.0,
                ..PpoConfig::default()
            },
            "min_learning_rate",
        ),
    ];
    for (config, field) in cases {
        match config.validate() {
            Err(FieldError { field: found, .. }) => assert_eq!(found, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let dagger = DaggerConfig {
        max_grad_norm: Some(-1.0),
        ..DaggerConfig::default()
    };
    assert!(matches!(
        dagger.validate(),
        Err(FieldError {
            field: "max_grad_norm",
            ..
        })
    ));
}

#[test]
fn explicit_cpu_device_resolves_to_cpu() {
    assert_eq!(DeviceChoice::Cpu.resolve().unwrap(), tch::Device::Cpu);
    if !tch::Cuda::is_available() {
        assert!(matches!(
            DeviceChoice::Cuda.resolve(),
            Err(LearnerError::CudaUnavailable)
        ));
        assert_eq!(DeviceChoice::Auto.resolve().unwrap(), tch::Device::Cpu);
    }
}
