use hover_actor::sim::{PhysicsParams, RobotSim, SimConfig};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
fn momentum(sim: &RobotSim, model: &RobotModel) -> DVec3 {
    let poses = sim.body_poses();
    let tw = sim.body_twists();
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let arm = poses[b].rotation * body.inertial.center_of_mass;
            (tw[b].linear + tw[b].angular.cross(arm)) * body.inertial.mass
        })
        .sum()
}
fn main() {
    let model = RobotModel::h1();
    let cfg = SimConfig::default();
    let mut sim = RobotSim::new(&model, &cfg, &PhysicsParams::nominal(&model)).unwrap();
    let mut s = sim.state();
    s.root.translation.z = 0.978;
    s.root_twist.linear = DVec3::new(0.7, -0.4, 0.0);
    sim.set_state(&s).unwrap();
    sim.set_joint_targets(&model.default_q()).unwrap();
    for i in 0..60 {
        let p0 = momentum(&sim, &model);
        sim.step();
        let p1 = momentum(&sim, &model);
        let ext = (p1 - p0) / cfg.dt + DVec3::new(0.0, 0.0, model.total_mass() * cfg.gravity);
        let f = sim.foot_contact_forces();
        if i % 6 == 0 {
            println!(
                "ext {:.1} {:.1} {:.1}  feet {:.1} {:.1} {:.1}",
                ext.x,
                ext.y,
                ext.z,
                (f[0] + f[1]).x,
                (f[0] + f[1]).y,
                (f[0] + f[1]).z
            );
        }
    }
}
