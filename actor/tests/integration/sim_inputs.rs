//! Bad inputs are refused with an error naming them, and leave the simulator as it was.

use hover_actor::sim::{simulator, Engine, PhysicsParams, SimConfig, SimError, Simulator};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;

use crate::sim_support::{build, engines};

fn sim(engine: Engine, model: &RobotModel) -> Box<dyn Simulator> {
    build(engine, model, &SimConfig::default(), &PhysicsParams::nominal(model))
}

#[test]
fn wrong_lengths_and_non_finite_values_are_refused() {
    for engine in engines("wrong_lengths_and_non_finite_values_are_refused") {
        wrong_inputs_are_refused(engine);
    }
}

fn wrong_inputs_are_refused(engine: Engine) {
    let model = RobotModel::h1();
    let mut sim = sim(engine, &model);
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
    assert_eq!(sim.state(), before, "{engine}");
}

#[test]
fn bad_config_and_params_name_their_field() {
    for engine in engines("bad_config_and_params_name_their_field") {
        bad_config_and_params_name_their_field_on(engine);
    }
}

fn bad_config_and_params_name_their_field_on(engine: Engine) {
    let model = RobotModel::h1();
    let bad_dt = SimConfig {
        engine,
        dt: -1.0,
        ..SimConfig::default()
    };
    let err = simulator(&model, &bad_dt, &PhysicsParams::nominal(&model))
        .err()
        .unwrap();
    assert!(err.to_string().contains("dt"), "{engine}: {err}");
    let bad_torso = SimConfig {
        engine,
        torso_body: "head".into(),
        ..SimConfig::default()
    };
    let err = simulator(&model, &bad_torso, &PhysicsParams::nominal(&model))
        .err()
        .unwrap();
    assert!(err.to_string().contains("torso_body"), "{engine}: {err}");

    let mut sim = sim(engine, &model);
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
    assert_eq!(config.engine, Engine::Rapier, "rapier is the default engine");
    let mujoco: SimConfig = toml::from_str("engine = \"mujoco\"\n").unwrap();
    assert_eq!(mujoco.engine, Engine::Mujoco);
    assert!(toml::from_str::<SimConfig>("engine = \"bullet\"\n").is_err());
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
    for engine in engines("heavier_bodies_and_a_push_change_the_motion") {
        heavier_bodies_and_a_push_change_the_motion_on(engine);
    }
}

fn heavier_bodies_and_a_push_change_the_motion_on(engine: Engine) {
    let model = RobotModel::h1();
    let mut light = sim(engine, &model);
    let mut heavy = sim(engine, &model);
    let mut params = PhysicsParams::nominal(&model);
    params.mass_scales.iter_mut().for_each(|m| *m = 1.3);
    params.torso_com_offset = DVec3::new(0.1, 0.0, 0.0);
    heavy.set_physics_params(&params).unwrap();
    for _ in 0..10 {
        light.step_control(&model.default_q()).unwrap();
        heavy.step_control(&model.default_q()).unwrap();
    }
    let weight = |s: &dyn Simulator| s.foot_contact_forces().iter().map(|f| f.z).sum::<f64>();
    assert!(
        weight(heavy.as_ref()) > 1.15 * weight(light.as_ref()),
        "{engine}: {} vs {}",
        weight(heavy.as_ref()),
        weight(light.as_ref())
    );

    let before = light.state().root_twist.linear;
    light.apply_root_push(DVec3::new(1.0, 0.0, 0.0)).unwrap();
    let after = light.state().root_twist.linear;
    assert!((after - before - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-5, "{engine}");
}
