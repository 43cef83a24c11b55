//! Safety settings from TOML: defaults valid for the H1, unknown keys and bad values rejected with the
//! field named.

use hover_core::robot::RobotModel;
use hover_deploy::safety::{InvalidOutputResponse, SafetyConfig, SafetyConfigError, SafetyFilter};

#[test]
fn the_defaults_are_valid_for_the_h1() {
    SafetyConfig::default().validate(&RobotModel::h1()).unwrap();
}

#[test]
fn a_partial_table_keeps_the_other_defaults() {
    let config =
        SafetyConfig::from_toml_str("max_state_age = 0.03\ninvalid_output = \"damp\"\n", "safety.toml").unwrap();
    assert_eq!(config.max_state_age, 0.03);
    assert_eq!(config.invalid_output, InvalidOutputResponse::Damp);
    assert_eq!(config.period, SafetyConfig::default().period);
}

#[test]
fn an_unknown_key_is_named_with_its_line() {
    let err = SafetyConfig::from_toml_str("period = 0.02\nmax_stale_age = 0.1\n", "safety.toml").unwrap_err();
    let text = err.to_string();
    assert!(text.contains("safety.toml"), "{text}");
    assert!(text.contains("max_stale_age"), "{text}");
    assert!(text.contains("line 2"), "{text}");
}

#[test]
fn bad_values_name_their_field() {
    let model = RobotModel::h1();
    let cases = [
        ("period = -0.02", "period"),
        ("max_command_age = 0.0", "max_command_age"),
        ("rate_limit_factor = 1.5", "rate_limit_factor"),
        ("recovery_ticks = 0", "recovery_ticks"),
        ("damping_scale = -1.0", "damping_scale"),
        // The hip yaw joints span 0.86 rad: a 0.45 rad margin on each side leaves nothing.
        ("joint_limit_margin = 0.45", "joint_limit_margin"),
    ];
    for (text, field) in cases {
        let config = SafetyConfig::from_toml_str(text, "safety.toml").unwrap();
        match SafetyFilter::new(&model, config) {
            Err(SafetyConfigError::Invalid { field: got, message }) => {
                assert_eq!(got, field, "{text}: {message}")
            }
            other => panic!("{text}: expected an invalid {field}, got {other:?}"),
        }
    }
}

#[test]
fn an_unknown_response_name_is_rejected() {
    let err = SafetyConfig::from_toml_str("invalid_output = \"explode\"", "safety.toml").unwrap_err();
    assert!(err.to_string().contains("explode"), "{err}");
}

#[test]
fn a_model_without_usable_limits_velocities_or_gains_is_rejected_with_the_joint_named() {
    let breakages: [fn(&mut hover_core::robot::Joint); 4] = [
        |j| j.velocity = 0.0,
        |j| j.lower = f64::NAN,
        |j| j.upper = j.lower - 1.0,
        |j| j.stiffness = f64::INFINITY,
    ];
    for (i, breakage) in breakages.iter().enumerate() {
        let mut model = RobotModel::h1();
        breakage(&mut model.joints[4]);
        match SafetyFilter::new(&model, SafetyConfig::default()) {
            Err(SafetyConfigError::Model { joint, .. }) => assert_eq!(joint, "left_ankle", "breakage {i}"),
            other => panic!("breakage {i}: expected a model error, got {other:?}"),
        }
    }
}
