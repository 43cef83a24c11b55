use hover_actor::sim::{PhysicsParams, RobotSim, SimConfig};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
fn main() {
    let model = RobotModel::h1();
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (leg, ankle, z) = (args[0], args[1], args[2]);
    let mut p = PhysicsParams::nominal(&model);
    for (j, jt) in model.joints.iter().enumerate() {
        if jt.lower_body {
            p.stiffness_scales[j] = if jt.name.contains("ankle") { ankle } else { leg };
            p.damping_scales[j] = args.get(5).copied().unwrap_or(1.0);
        }
    }
    let mut cfg = SimConfig::default();
    if let Some(v) = args.get(3) {
        cfg.pgs_iterations = *v as usize;
    }
    if let Some(v) = args.get(4) {
        cfg.contact_natural_frequency = *v;
    }
    let mut sim = RobotSim::new(&model, &cfg, &p).unwrap();
    let mut s = sim.state();
    s.root.translation.z = z;
    s.root_twist.linear.x = args.get(6).copied().unwrap_or(0.0);
    sim.set_state(&s).unwrap();
    let t = model.default_q();
    for i in 0..500 {
        sim.step_control(&t).unwrap();
        if i % 100 == 0 || i == 499 {
            let st = sim.state();
            let f = sim.foot_contact_forces();
            println!("t {:.1} z {:.4} tilt {:.2} x {:.3} feet {:.1} {:.1} {:.1} | {:.1} nonfoot {:?} footx {:.4} ankle {:.3} knee {:.3} hip {:.3}", i as f64*0.02, st.root.translation.z, (st.root.rotation*DVec3::Z).z.acos().to_degrees(), st.root.translation.x, f[0].x, f[0].y, f[0].z, f[1].z, sim.non_foot_ground_contacts(), sim.body_poses()[model.feet[0]].translation.x, st.q[4], st.q[3], st.q[2]);
        }
    }
    println!("mass {}", model.total_mass());
    let st = hover_core::state::RobotState::default_standing(&model);
    let poses = hover_core::kinematics::body_poses(&model, &st.root, &st.q);
    let c: DVec3 = model
        .bodies
        .iter()
        .zip(&poses)
        .map(|(b, p)| p.transform_point(b.inertial.center_of_mass) * b.inertial.mass)
        .sum::<DVec3>()
        / model.total_mass();
    println!("com {c} ankle {}", poses[model.feet[0]].translation);
}
#[allow(dead_code)]
fn com() {}
