//! Ground contacts of the robot: the force on each foot and the bodies that must not touch the ground.

use hover_core::math::DVec3;
use rapier3d::prelude::*;

use super::convert;

/// Adds the ground's contact force on each robot body (indexed by the colliders' `user_data`) to
/// `forces`: the normal and friction impulses of this step divided by `dt`.
pub fn accumulate_ground_forces(
    narrow_phase: &NarrowPhase,
    colliders: &ColliderSet,
    ground: ColliderHandle,
    dt: f64,
    forces: &mut [DVec3],
) {
    for pair in narrow_phase.contact_pairs_with(ground) {
        let Some(body) = robot_body(colliders, pair, ground) else {
            continue;
        };
        let mut impulse = Vector::ZERO;
        for manifold in pair.solver_manifolds() {
            for point in &manifold.points {
                impulse += manifold.data.normal * point.data.impulse - point.data.warmstart_tangent_world;
            }
        }
        // The normal points from the pair's first collider to its second, and the friction impulse is
        // stored with the opposite sign (checked against the momentum change by a test): the sum is the
        // impulse on the second collider.
        let on_robot = if pair.collider1 == ground { impulse } else { -impulse };
        if let Some(f) = forces.get_mut(body) {
            *f += convert::dvec3(on_robot) / dt;
        }
    }
}

/// Calls `touch` with every robot body in contact with the ground (pushed by it, or penetrating it).
pub fn for_each_ground_contact(
    narrow_phase: &NarrowPhase,
    colliders: &ColliderSet,
    ground: ColliderHandle,
    mut touch: impl FnMut(usize),
) {
    for pair in narrow_phase.contact_pairs_with(ground) {
        let Some(body) = robot_body(colliders, pair, ground) else {
            continue;
        };
        let touching = pair
            .solver_manifolds()
            .iter()
            .flat_map(|m| &m.points)
            .any(|p| p.data.impulse > 0.0 || p.dist <= 0.0);
        if touching {
            touch(body);
        }
    }
}

fn robot_body(colliders: &ColliderSet, pair: &ContactPair, ground: ColliderHandle) -> Option<usize> {
    let other = if pair.collider1 == ground {
        pair.collider2
    } else {
        pair.collider1
    };
    colliders.get(other).map(|c| c.user_data as usize)
}
