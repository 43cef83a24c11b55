//! Rigid transforms and the rotation conventions shared by every process.
//!
//! The world is Z-up, X forward. Quaternions are `glam::DQuat` (x, y, z, w). The *heading frame* of a
//! body is the world frame rotated by the body's yaw alone: HOVER expresses commands and observations in
//! it so that they do not depend on where the robot faces.

pub use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A rigid transform: first rotate, then translate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub translation: DVec3,
    pub rotation: DQuat,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        translation: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    pub fn new(translation: DVec3, rotation: DQuat) -> Self {
        Self { translation, rotation }
    }

    pub fn from_translation(translation: DVec3) -> Self {
        Self {
            translation,
            rotation: DQuat::IDENTITY,
        }
    }

    /// `self * other`: the pose of a frame given in `self`'s coordinates, expressed where `self` is.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            translation: self.translation + self.rotation * other.translation,
            rotation: (self.rotation * other.rotation).normalize(),
        }
    }

    pub fn inverse(&self) -> Pose {
        let inv = self.rotation.conjugate();
        Pose {
            translation: -(inv * self.translation),
            rotation: inv,
        }
    }

    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.translation + self.rotation * p
    }
}

/// URDF roll-pitch-yaw: fixed-axis X, then Y, then Z (R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn quat_from_rpy(roll: f64, pitch: f64, yaw: f64) -> DQuat {
    DQuat::from_rotation_z(yaw) * DQuat::from_rotation_y(pitch) * DQuat::from_rotation_x(roll)
}

/// Inverse of [`quat_from_rpy`], with pitch in [-π/2, π/2].
pub fn rpy_from_quat(q: DQuat) -> (f64, f64, f64) {
    let m = DMat3::from_quat(q);
    let (roll, pitch) = roll_pitch_of(&m);
    let yaw = m.x_axis.y.atan2(m.x_axis.x);
    (roll, pitch, yaw)
}

/// The roll and pitch of [`rpy_from_quat`], without the yaw's arctangent.
pub fn roll_pitch(q: DQuat) -> (f64, f64) {
    roll_pitch_of(&DMat3::from_quat(q))
}

fn roll_pitch_of(m: &DMat3) -> (f64, f64) {
    // Column-major: m.col(c)[r] is element (r, c).
    let r20 = m.x_axis.z;
    let pitch = (-r20).clamp(-1.0, 1.0).asin();
    let roll = m.y_axis.z.atan2(m.z_axis.z);
    (roll, pitch)
}

/// Spherical interpolation from `a` to `b` (unit quaternions), by the normalised linear one where they
/// are less than 0.063 rad apart (there the two differ by under 1e-6 rad): neighbouring frames of a clip
/// nearly always are, and the exact form costs an arccosine and three sines per rotation.
pub fn slerp_near(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let dot = a.dot(b);
    let b = if dot < 0.0 { -b } else { b };
    if dot.abs() > 0.9995 {
        (a + (b - a) * t).normalize()
    } else {
        a.slerp(b, t)
    }
}

/// Yaw of a rotation: the heading of its forward (x) axis projected on the ground.
pub fn yaw(q: DQuat) -> f64 {
    let forward = q * DVec3::X;
    forward.y.atan2(forward.x)
}

/// The rotation by the yaw of `q` alone.
pub fn heading_rotation(q: DQuat) -> DQuat {
    DQuat::from_rotation_z(yaw(q))
}

/// The inverse heading rotation: multiply a world vector by it to express it in the heading frame.
pub fn heading_inverse(q: DQuat) -> DQuat {
    DQuat::from_rotation_z(-yaw(q))
}

/// The turn into the heading frame of a rotation (what [`heading_inverse`] does to a vector), from the
/// cosine and sine of its yaw, which the forward axis gives without trigonometry: the observations turn
/// some 190 vectors a step by it, and a turn about the vertical axis leaves each one's height alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingTurn {
    cos: f64,
    sin: f64,
}

impl HeadingTurn {
    pub fn of(q: DQuat) -> HeadingTurn {
        let forward = q * DVec3::X;
        let length = (forward.x * forward.x + forward.y * forward.y).sqrt();
        if length > 0.0 {
            HeadingTurn {
                cos: forward.x / length,
                sin: forward.y / length,
            }
        } else {
            // Facing straight up or down: the yaw is taken as zero, as `yaw` does.
            HeadingTurn { cos: 1.0, sin: 0.0 }
        }
    }

    /// `v` in the heading frame.
    pub fn apply(self, v: DVec3) -> DVec3 {
        DVec3::new(self.cos * v.x + self.sin * v.y, self.cos * v.y - self.sin * v.x, v.z)
    }

    /// The tan-norm of the rotation `heading_inverse · q`.
    pub fn tan_norm(self, q: DQuat) -> [f64; 6] {
        let [ax, ay, az, bx, by, bz] = tan_norm(q);
        let (a, b) = (self.apply(DVec3::new(ax, ay, az)), self.apply(DVec3::new(bx, by, bz)));
        [a.x, a.y, a.z, b.x, b.y, b.z]
    }

    /// The tan-norm of the rotation from `robot` to `reference`, `reference · robot⁻¹`, re-expressed in the
    /// heading frame (`heading⁻¹ · reference · robot⁻¹ · heading`). Its columns are that rotation applied to
    /// the heading's forward axis (cos, sin, 0) and to the vertical, then turned into the heading frame,
    /// so the heading is never formed as a quaternion (which takes an arctangent, a sine and a cosine).
    pub fn relative_tan_norm(self, reference: DQuat, robot: DQuat) -> [f64; 6] {
        let relative = reference * robot.conjugate();
        // The rotation's x and z columns are its tan-norm; its y column written out the same way.
        let [xx, xy, xz, zx, zy, zz] = tan_norm(relative);
        let DQuat { x, y, z, w } = relative;
        let y_axis = DVec3::new(
            2.0 * (x * y - w * z),
            w * w - x * x + y * y - z * z,
            2.0 * (y * z + w * x),
        );
        let a = self.apply(self.cos * DVec3::new(xx, xy, xz) + self.sin * y_axis);
        let b = self.apply(DVec3::new(zx, zy, zz));
        [a.x, a.y, a.z, b.x, b.y, b.z]
    }

    /// The yaw of `q` in the heading frame, in (−π, π]: `q`'s yaw minus the heading's, wrapped, by one
    /// arctangent of `q`'s turned forward axis.
    pub fn relative_yaw(self, q: DQuat) -> f64 {
        let forward = self.apply(q * DVec3::X);
        let angle = forward.y.atan2(forward.x);
        // The arctangent gives −π for an axis straight behind with a negative zero across.
        if angle <= -std::f64::consts::PI {
            angle + std::f64::consts::TAU
        } else {
            angle
        }
    }
}

/// Wraps an angle into (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

/// The rotation's first two matrix columns (6 numbers), the continuous "tan-norm" representation used in
/// HOVER's observations.
pub fn tan_norm(q: DQuat) -> [f64; 6] {
    // `q * X` and `q * Z` written out: the observations take it for every keypoint three times a step.
    let DQuat { x, y, z, w } = q;
    [
        w * w + x * x - y * y - z * z,
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        w * w - x * x - y * y + z * z,
    ]
}

/// Angular velocity that takes `from` to `to` in `dt` seconds (world frame).
pub fn angular_velocity_between(from: DQuat, to: DQuat, dt: f64) -> DVec3 {
    let mut delta = to * from.conjugate();
    if delta.w < 0.0 {
        delta = -delta;
    }
    let (axis, angle) = delta.to_axis_angle();
    if angle.abs() < 1e-12 {
        DVec3::ZERO
    } else {
        axis * (angle / dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn rpy_round_trip() {
        for &(r, p, y) in &[(0.1, -0.4, 2.5), (0.0, 0.0, 0.0), (-1.2, 1.1, -3.0), (0.436, 0.0, 0.0)] {
            let (r2, p2, y2) = rpy_from_quat(quat_from_rpy(r, p, y));
            assert!((r - r2).abs() < 1e-9 && (p - p2).abs() < 1e-9 && (y - y2).abs() < 1e-9);
        }
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        // Roll π/2 takes +y to +z; then yaw π/2 takes +z to +z and +x to +y.
        let q = quat_from_rpy(FRAC_PI_2, 0.0, FRAC_PI_2);
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-12);
        assert!((q * DVec3::X - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn tan_norm_is_the_rotated_x_and_z_axes() {
        for &(r, p, y) in &[(0.1, -0.4, 2.5), (0.0, 0.0, 0.0), (-1.2, 1.1, -3.0), (3.0, 1.5, 0.7)] {
            let q = quat_from_rpy(r, p, y);
            let [tx, ty, tz, nx, ny, nz] = tan_norm(q);
            assert!((DVec3::new(tx, ty, tz) - q * DVec3::X).length() < 1e-14);
            assert!((DVec3::new(nx, ny, nz) - q * DVec3::Z).length() < 1e-14);
        }
    }

    #[test]
    fn slerp_near_follows_slerp() {
        let a = quat_from_rpy(0.3, -0.2, 1.0);
        for angle in [0.0, 1e-9, 0.01, 0.06, 0.07, 0.5, 2.0, 3.1] {
            let b = a * DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), angle);
            for t in [0.0, 0.25, 0.5, 0.9, 1.0] {
                let (near, exact) = (slerp_near(a, b, t), a.slerp(b, t));
                assert!(near.angle_between(exact) < 1e-6, "{angle} rad at {t}");
                assert!((near.length() - 1.0).abs() < 1e-12);
            }
            // The far side of the double cover takes the same (short) way.
            assert!(slerp_near(a, -b, 0.5).angle_between(a.slerp(b, 0.5)) < 1e-6);
        }
    }

    #[test]
    fn compose_then_inverse_is_identity() {
        let a = Pose::new(DVec3::new(1.0, -2.0, 0.5), quat_from_rpy(0.3, -0.2, 1.0));
        let b = a.compose(&a.inverse());
        assert!(b.translation.length() < 1e-12);
        assert!(b.rotation.angle_between(DQuat::IDENTITY) < 1e-9);
    }

    #[test]
    fn heading_frame_removes_yaw_only() {
        let q = quat_from_rpy(0.2, 0.1, 1.3);
        assert!((yaw(q) - 1.3).abs() < 1e-2);
        let local = heading_inverse(q) * q;
        assert!(yaw(local).abs() < 1e-12);
        // A world vector pointing along the heading maps to +x.
        let v = heading_rotation(q) * DVec3::X;
        assert!((heading_inverse(q) * v - DVec3::X).length() < 1e-12);
    }

    #[test]
    fn heading_turn_is_the_inverse_heading_rotation() {
        for (roll, pitch, yaw) in [
            (0.2, 0.1, 1.3),
            (-0.4, 0.7, -2.9),
            (0.0, 0.0, std::f64::consts::PI),
            (1.1, -0.3, 0.0),
        ] {
            let q = quat_from_rpy(roll, pitch, yaw);
            let (turn, inverse) = (HeadingTurn::of(q), heading_inverse(q));
            for v in [DVec3::X, DVec3::new(0.3, -1.2, 0.8), DVec3::new(-5.0, 2.0, -0.1)] {
                assert!(
                    (turn.apply(v) - inverse * v).length() < 1e-12,
                    "{roll} {pitch} {yaw}: {v}"
                );
            }
            let r = quat_from_rpy(0.5, -0.2, 0.9);
            let (turned, expected) = (turn.tan_norm(r), tan_norm(inverse * r));
            assert!(turned.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12));
        }
        // Facing straight up, as `yaw` reads it: no turn.
        let up = quat_from_rpy(0.0, -FRAC_PI_2, 0.0);
        assert!((HeadingTurn::of(up).apply(DVec3::new(1.0, 2.0, 3.0)) - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-9);
    }

    /// Robot roots turned every way, each against references turned every way, the yaws ±π included.
    fn root_and_reference_rotations() -> Vec<(DQuat, DQuat)> {
        let angles = [
            -std::f64::consts::PI,
            -2.9,
            -1.3,
            -0.4,
            0.0,
            0.2,
            1.1,
            2.6,
            std::f64::consts::PI,
        ];
        let mut pairs = Vec::new();
        for (i, &yaw) in angles.iter().enumerate() {
            let root = quat_from_rpy(0.3 * angles[(i + 3) % 9] / 3.2, -0.2 * angles[(i + 5) % 9], yaw);
            for (j, &reference_yaw) in angles.iter().enumerate() {
                pairs.push((
                    root,
                    quat_from_rpy(0.4 * angles[(j + 2) % 9], 0.1 * angles[(j + 7) % 9], reference_yaw),
                ));
            }
        }
        pairs
    }

    #[test]
    fn relative_tan_norm_is_the_relative_rotation_in_the_heading_frame() {
        for (root, reference) in root_and_reference_rotations() {
            let robot = root * quat_from_rpy(0.7, -0.5, 0.25);
            let expected = tan_norm(heading_inverse(root) * (reference * robot.conjugate()) * heading_rotation(root));
            let turned = HeadingTurn::of(root).relative_tan_norm(reference, robot);
            assert!(
                turned.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12),
                "{root} {reference}: {turned:?} against {expected:?}"
            );
        }
    }

    #[test]
    fn relative_yaw_is_the_wrapped_difference_of_the_yaws() {
        for (root, reference) in root_and_reference_rotations() {
            let relative = HeadingTurn::of(root).relative_yaw(reference);
            let expected = wrap_angle(yaw(reference) - yaw(root));
            assert!(
                relative > -std::f64::consts::PI && relative <= std::f64::consts::PI,
                "{relative}"
            );
            // Equal up to rounding, where a difference near ±π may land on either side of the wrap.
            assert!(
                wrap_angle(relative - expected).abs() < 1e-12,
                "{root} {reference}: {relative} against {expected}"
            );
        }
        // Straight behind, across the negative zero (where the arctangent alone gives −π): π.
        let facing_back = HeadingTurn { cos: -1.0, sin: 0.0 };
        let forward = facing_back.apply(DQuat::IDENTITY * DVec3::X);
        assert_eq!(forward.y.atan2(forward.x), -std::f64::consts::PI, "{forward}");
        assert_eq!(facing_back.relative_yaw(DQuat::IDENTITY), std::f64::consts::PI);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn angular_velocity_of_a_known_rotation() {
        let w = angular_velocity_between(DQuat::IDENTITY, DQuat::from_rotation_z(0.1), 0.5);
        assert!((w - DVec3::new(0.0, 0.0, 0.2)).length() < 1e-12);
    }
}
