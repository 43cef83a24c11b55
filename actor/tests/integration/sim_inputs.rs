//! Bad inputs are refused with an error naming them, and leave the simulator as it was.

use hover_actor::sim::{PhysicsParams, RobotSim, SimConfig, SimError};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;

fn sim(model: &RobotModel) -> RobotSim {
    RobotSim::new(model, &SimConfig::default(), &PhysicsParams::nominal(model)).unwrap()
}

#[test]
fn wrong_lengths_and_non_finite_values_are_refused() {
    let model = RobotModel::h1();
    let mut sim = sim(&model);
    let before = sim.state();
    assert!(matches!(
        sim.set_joint_targets(&[0.0; 3]),
        Err(SimError::Length { what: "targets", .. })
    ));
    let mut targets = model.default_q();
    targets[4] = f64::NAN;
    assert!(matches!(
        sim.set_joint_targets(&targets),
        Err(SimError::NotFinite {
            what: "targets",
            index: 4
        })
    ));
    assert_eq!(sim.joint_targets(), &model.default_q()[..]);

    let mut state = before.clone();
    state.q.pop();
    assert!(matches!(
        sim.set_state(&state),
        Err(SimError::Length { what: "state.q", .. })
    ));
    let mut state = before.clone();
    state.qd[2] = f64::INFINITY;
    assert!(matches!(
        sim.set_state(&state),
        Err(SimError::NotFinite { what: "state", .. })
    ));
    let mut state = before.clone();
    state.root.rotation = hover_core::math::DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    assert!(matches!(sim.set_state(&state), Err(SimError::ZeroRotation)));
    assert!(sim.apply_root_push(DVec3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert_eq!(sim.state(), before);
}

#[test]
fn bad_config_and_params_name_their_field() {
    let model = RobotModel::h1();
    let bad_dt = SimConfig {
        dt: -1.0,
        ..SimConfig::default()
    };
    let err = RobotSim::new(&model, &bad_dt, &PhysicsParams::nominal(&model))
        .err()
        .unwrap();
    assert!(err.to_string().contains("dt"), "{err}");
    let bad_torso = SimConfig {
        torso_body: "head".into(),
        ..SimConfig::default()
    };
    let err = RobotSim::new(&model, &bad_torso, &PhysicsParams::nominal(&model))
        .err()
        .unwrap();
    assert!(err.to_string().contains("torso_body"), "{err}");

    let mut sim = sim(&model);
    let mut params = PhysicsParams::nominal(&model);
    params.mass_scales.pop();
    let err = sim.set_physics_params(&params).unwrap_err();
    assert!(err.to_string().contains("mass_scales"), "{err}");
    let mut params = PhysicsParams::nominal(&model);
    params.friction = f64::NAN;
    assert!(sim
        .set_physics_params(&params)
        .unwrap_err()
        .to_string()
        .contains("friction"));
}

#[test]
fn config_reads_from_toml_with_defaults() {
    let config: SimConfig = toml::from_str("pgs_iterations = 8\nself_collision = true\n").unwrap();
    assert_eq!(config.pgs_iterations, 8);
    assert!(config.self_collision);
    assert_eq!(config.dt, SimConfig::default().dt);
    assert!(
        toml::from_str::<SimConfig>("pgs_iteration = 8\n").is_err(),
        "unknown fields are refused"
    );
}

#[test]
fn heavier_bodies_and_a_push_change_the_motion() {
    let model = RobotModel::h1();
    let mut light = sim(&model);
    let mut heavy = sim(&model);
    let mut params = PhysicsParams::nominal(&model);
    params.mass_scales.iter_mut().for_each(|m| *m = 1.3);
    params.torso_com_offset = DVec3::new(0.1, 0.0, 0.0);
    heavy.set_physics_params(&params).unwrap();
    for _ in 0..10 {
        light.step_control(&model.default_q()).unwrap();
        heavy.step_control(&model.default_q()).unwrap();
    }
    let weight = |s: &RobotSim| s.foot_contact_forces().iter().map(|f| f.z).sum::<f64>();
    assert!(
        weight(&heavy) > 1.15 * weight(&light),
        "{} vs {}",
        weight(&heavy),
        weight(&light)
    );

    let before = light.state().root_twist.linear;
    light.apply_root_push(DVec3::new(1.0, 0.0, 0.0)).unwrap();
    let after = light.state().root_twist.linear;
    assert!((after - before - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-5);
}
