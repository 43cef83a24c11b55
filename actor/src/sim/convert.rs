//! Conversions between the domain's f64 glam types and rapier's f32 types, at the simulator's boundary.

use hover_core::math::{DQuat, DVec3, Pose};
use rapier3d::math::{Pose as RPose, Rotation, Vector};

pub fn vector(v: DVec3) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

pub fn rotation(q: DQuat) -> Rotation {
    Rotation::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

pub fn pose(p: &Pose) -> RPose {
    RPose::from_parts(vector(p.translation), rotation(p.rotation))
}

pub fn dvec3(v: Vector) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

pub fn dquat(q: Rotation) -> DQuat {
    DQuat::from_xyzw(q.x as f64, q.y as f64, q.z as f64, q.w as f64)
}

pub fn dpose(p: &RPose) -> Pose {
    Pose::new(dvec3(p.translation), dquat(p.rotation))
}
