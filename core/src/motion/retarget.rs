//! Retargeting a human motion to the robot (HOVER's Steps 1–3, with a skeleton mapping in place of
//! SMPL): convert axes and units, fit one global scale, move points that differ anatomically by a
//! constant rest offset or limb length, solve each frame's root pose and joint angles by inverse kinematics (joint
//! limits, warm start and smoothness), then put the feet on the ground.

use super::ik::{BodyPoint, IkSolver, IkState, IkWeights};
use super::mapping::OffsetFrame;
use super::{ClipFrames, FitReport, HumanMotion, MotionClip, MotionError, SkeletonMapping};
use crate::kinematics;
use crate::math::{DMat3, DQuat, DVec3, Pose};
use crate::robot::{RobotModel, Shape};

#[derive(Clone, Copy, Debug)]
pub struct RetargetConfig {
    /// Frame rate of the produced clip; the source is resampled to it.
    pub fps: f64,
    /// Weight of the squared joint-angle change between frames, relative to squared point error in m².
    pub smoothness: f64,
    /// Weight pulling joints towards the default pose where the points leave them free.
    pub posture: f64,
    /// Solver iterations for the first frame (cold start) and for the others (warm start).
    pub first_frame_iterations: usize,
    pub iterations: usize,
    /// Height of the ground plane (world z).
    pub ground_height: f64,
}

impl Default for RetargetConfig {
    fn default() -> Self {
        RetargetConfig {
            fps: 30.0,
            smoothness: 2e-3,
            posture: 1e-5,
            first_frame_iterations: 100,
            iterations: 15,
            ground_height: 0.0,
        }
    }
}

/// A mapping resolved against one robot and one skeleton.
struct Resolved {
    robot_points: Vec<BodyPoint>,
    human_joints: Vec<usize>,
    weights: Vec<f64>,
    offsets: Vec<OffsetFrame>,
    /// The points that define the pelvis and torso frames (left hip, right hip, left shoulder, right
    /// shoulder), on the robot and as human joint indices.
    robot_frame: [BodyPoint; 4],
    human_frame: [usize; 4],
}

fn resolve(model: &RobotModel, motion: &HumanMotion, mapping: &SkeletonMapping) -> Result<Resolved, MotionError> {
    let err = |message: String| MotionError::Retarget {
        file: motion.source.clone(),
        message,
    };
    let human = |name: &str| {
        motion.joint_index(name).ok_or_else(|| {
            err(format!(
                "mapping '{}' needs joint '{name}', which the skeleton lacks (it has: {})",
                mapping.name,
                motion.joint_names.join(", ")
            ))
        })
    };
    let robot = |name: &str| -> Result<BodyPoint, MotionError> {
        if let Some(k) = model.keypoint_index(name) {
            let k = &model.keypoints[k];
            return Ok(BodyPoint {
                body: k.body,
                offset: k.offset,
            });
        }
        let point = mapping.robot_points.get(name).ok_or_else(|| {
            err(format!(
                "mapping '{}': '{name}' is neither a keypoint of {} nor in [robot_points]",
                mapping.name, model.name
            ))
        })?;
        let body = model.body_index(&point.body).ok_or_else(|| {
            err(format!(
                "mapping '{}': robot point '{name}': no body '{}'",
                mapping.name, point.body
            ))
        })?;
        Ok(BodyPoint {
            body,
            offset: DVec3::from_array(point.offset),
        })
    };
    let mut resolved = Resolved {
        robot_points: Vec::new(),
        human_joints: Vec::new(),
        weights: Vec::new(),
        offsets: Vec::new(),
        robot_frame: [
            robot(&mapping.robot_left_hip)?,
            robot(&mapping.robot_right_hip)?,
            robot(&mapping.robot_left_shoulder)?,
            robot(&mapping.robot_right_shoulder)?,
        ],
        human_frame: [
            human(&mapping.left_hip)?,
            human(&mapping.right_hip)?,
            human(&mapping.left_shoulder)?,
            human(&mapping.right_shoulder)?,
        ],
    };
    for pair in &mapping.points {
        resolved.robot_points.push(robot(&pair.robot)?);
        resolved.human_joints.push(human(&pair.human)?);
        resolved.weights.push(pair.weight);
        resolved.offsets.push(pair.offset);
    }
    if resolved.robot_points.is_empty() {
        return Err(err(format!("mapping '{}' has no points", mapping.name)));
    }
    Ok(resolved)
}

/// Pelvis frame (from the hips, kept upright) and torso frame (hips to shoulders) of a set of points.
fn body_frames(hips: [DVec3; 2], shoulders: [DVec3; 2]) -> (Pose, Pose) {
    let centre = (hips[0] + hips[1]) / 2.0;
    let mut left = hips[0] - hips[1];
    left.z = 0.0;
    let left = left.try_normalize().unwrap_or(DVec3::Y);
    let forward = left.cross(DVec3::Z);
    let pelvis = Pose::new(
        centre,
        DQuat::from_mat3(&DMat3::from_cols(forward, DVec3::Z.cross(forward), DVec3::Z)),
    );
    let up = ((shoulders[0] + shoulders[1]) / 2.0 - centre)
        .try_normalize()
        .unwrap_or(DVec3::Z);
    let side = shoulders[0] - shoulders[1];
    let side = (side - up * side.dot(up)).try_normalize().unwrap_or(left);
    let torso = Pose::new(centre, DQuat::from_mat3(&DMat3::from_cols(side.cross(up), side, up)));
    (pelvis, torso)
}

/// The global scale: the robot's and the human's leg segment lengths between consecutive mapped points
/// (a point and the nearest mapped point up its robot chain), fitted by least squares,
/// s = Σ h·r / Σ h². Only the legs count: they decide step length and foot contact, and the H1's arms
/// are proportionally longer than a person's.
fn fit_scale(model: &RobotModel, r: &Resolved, rest: &[DVec3], human: &[Vec<DVec3>]) -> Option<f64> {
    let mut hr = 0.0;
    let mut hh = 0.0;
    for b in 0..r.robot_points.len() {
        let body = r.robot_points[b].body;
        let on_leg = model.bodies[body].joint.is_some_and(|j| model.joints[j].lower_body);
        if !on_leg {
            continue;
        }
        let Some(a) = chain_parent(model, r, b) else { continue };
        let robot_length = (rest[b] - rest[a]).length();
        let human_length = human.iter().map(|f| (f[b] - f[a]).length()).sum::<f64>() / human.len() as f64;
        hr += human_length * robot_length;
        hh += human_length * human_length;
    }
    (hh > 0.0).then(|| hr / hh)
}

/// The mapped point before point `b` on its robot chain: the one on the nearest ancestor body (an
/// earlier point of the same body counts), never one on the root body, which would join limbs to the
/// trunk.
fn chain_parent(model: &RobotModel, r: &Resolved, b: usize) -> Option<usize> {
    let body = r.robot_points[b].body;
    (0..r.robot_points.len())
        .filter(|&a| a != b && r.robot_points[a].body != 0 && model.is_ancestor(r.robot_points[a].body, body))
        .filter(|&a| r.robot_points[a].body != body || a < b)
        .max_by_key(|&a| (chain_depth(model, r.robot_points[a].body), std::cmp::Reverse(a)))
}

fn chain_depth(model: &RobotModel, mut body: usize) -> usize {
    let mut depth = 0;
    while let Some(p) = model.bodies[body].parent {
        depth += 1;
        body = p;
    }
    depth
}

/// World points of the foot collision shapes (box corners, sphere bottoms) in robot body frames.
fn foot_points(model: &RobotModel) -> Vec<BodyPoint> {
    let mut points = Vec::new();
    for &foot in &model.feet {
        for c in &model.bodies[foot].collisions {
            match c.shape {
                Shape::Box { half_extents: h } => {
                    for corner in 0..8 {
                        let sign = |bit: usize| if corner & bit == 0 { -1.0 } else { 1.0 };
                        let local = DVec3::new(sign(1) * h.x, sign(2) * h.y, sign(4) * h.z);
                        points.push(BodyPoint {
                            body: foot,
                            offset: c.origin.transform_point(local),
                        });
                    }
                }
                Shape::Sphere { radius } => points.push(BodyPoint {
                    body: foot,
                    offset: c.origin.translation - DVec3::Z * radius,
                }),
                _ => points.push(BodyPoint {
                    body: foot,
                    offset: c.origin.translation,
                }),
            }
        }
        if model.bodies[foot].collisions.is_empty() {
            points.push(BodyPoint {
                body: foot,
                offset: DVec3::ZERO,
            });
        }
    }
    points
}

/// Retargets `motion` to the robot; the clip carries its [`FitReport`] in `fit`.
pub fn retarget(
    model: &RobotModel,
    motion: &HumanMotion,
    mapping: &SkeletonMapping,
    config: &RetargetConfig,
    name: &str,
) -> Result<MotionClip, MotionError> {
    retarget_detailed(model, motion, mapping, config, name).map(|r| r.clip)
}

/// A retargeted clip with what it was fitted to.
#[derive(Clone, Debug)]
pub struct Retargeted {
    pub clip: MotionClip,
    /// The global scale applied to the human (after the mapping's unit scale).
    pub scale: f64,
    /// Per output frame, the target of every mapped point (world, metres), in mapping order, before
    /// the clip was moved onto the ground.
    pub targets: Vec<Vec<DVec3>>,
    /// Per output frame, the solved robot points, in the same order and frame as `targets`.
    pub fitted: Vec<Vec<DVec3>>,
}

/// [`retarget`], keeping the targets and fitted points (for inspection and tests).
pub fn retarget_detailed(
    model: &RobotModel,
    motion: &HumanMotion,
    mapping: &SkeletonMapping,
    config: &RetargetConfig,
    name: &str,
) -> Result<Retargeted, MotionError> {
    let err = |message: String| MotionError::Retarget {
        file: motion.source.clone(),
        message,
    };
    if motion.positions.is_empty() {
        return Err(err("the motion has no frames".into()));
    }
    if !(config.fps.is_finite() && config.fps > 0.0) {
        return Err(err(format!("retarget fps {} must be positive", config.fps)));
    }
    let r = resolve(model, motion, mapping)?;
    let axes = mapping.axes().map_err(err)? * mapping.unit_scale;

    // Resample to the output rate and convert to robot axes and metres (only the joints used).
    let duration = motion.duration();
    let frames = if motion.looping {
        ((duration * config.fps).round() as usize).max(1)
    } else {
        (duration * config.fps + 1e-9).floor() as usize + 1
    };
    let convert = |positions: &[DVec3]| -> (Vec<DVec3>, [DVec3; 4]) {
        (
            r.human_joints.iter().map(|&j| axes * positions[j]).collect(),
            r.human_frame.map(|j| axes * positions[j]),
        )
    };
    let mut human: Vec<Vec<DVec3>> = Vec::with_capacity(frames);
    let mut human_frames: Vec<[DVec3; 4]> = Vec::with_capacity(frames);
    for i in 0..frames {
        let (points, frame) = convert(&motion.positions_at(i as f64 / config.fps));
        if points.iter().chain(&frame).any(|p| !p.is_finite()) {
            return Err(err(format!("frame {i}: non-finite joint position")));
        }
        human.push(points);
        human_frames.push(frame);
    }

    // Robot rest pose: root at the origin, all joints at zero.
    let rest_poses = kinematics::body_poses(model, &Pose::IDENTITY, &vec![0.0; model.num_joints()]);
    let at = |p: &BodyPoint, poses: &[Pose]| poses[p.body].transform_point(p.offset);
    let rest: Vec<DVec3> = r.robot_points.iter().map(|p| at(p, &rest_poses)).collect();
    let rest_frame = r.robot_frame.map(|p| at(&p, &rest_poses));

    let scale =
        fit_scale(model, &r, &rest, &human).ok_or_else(|| err("no mapped segment to fit the scale on".into()))?;
    for (points, frame) in human.iter_mut().zip(&mut human_frames) {
        points.iter_mut().for_each(|p| *p *= scale);
        frame.iter_mut().for_each(|p| *p *= scale);
    }

    // Rest offsets: the robot's position of a point in its pelvis or torso frame, minus the scaled
    // human's mean position in the same frame.
    let (robot_pelvis, robot_torso) = body_frames([rest_frame[0], rest_frame[1]], [rest_frame[2], rest_frame[3]]);
    let frames_of: Vec<(Pose, Pose)> = human_frames
        .iter()
        .map(|f| body_frames([f[0], f[1]], [f[2], f[3]]))
        .collect();
    for k in 0..r.robot_points.len() {
        let pick = |frames: &(Pose, Pose)| match r.offsets[k] {
            OffsetFrame::Torso => frames.1,
            _ => frames.0,
        };
        let robot_local = pick(&(robot_pelvis, robot_torso)).inverse().transform_point(rest[k]);
        let human_local = frames_of
            .iter()
            .zip(&human)
            .map(|(f, points)| pick(f).inverse().transform_point(points[k]))
            .sum::<DVec3>()
            / frames as f64;
        let offset = match r.offsets[k] {
            OffsetFrame::None | OffsetFrame::Limb => continue,
            OffsetFrame::Lateral => DVec3::new(0.0, robot_local.y - human_local.y, 0.0),
            OffsetFrame::Torso => robot_local - human_local,
        };
        for (f, points) in frames_of.iter().zip(&mut human) {
            points[k] += pick(f).rotation * offset;
        }
    }

    // Limb points: the human's direction from the chain parent, the robot's length. Parents come first
    // in chain order, so a hand follows its already moved elbow.
    let mut limbs: Vec<(usize, usize)> = (0..r.robot_points.len())
        .filter(|&k| r.offsets[k] == OffsetFrame::Limb)
        .filter_map(|k| chain_parent(model, &r, k).map(|a| (k, a)))
        .collect();
    limbs.sort_by_key(|&(k, _)| chain_depth(model, r.robot_points[k].body));
    let original = human.clone();
    for (k, a) in limbs {
        let length = (rest[k] - rest[a]).length();
        for (points, source) in human.iter_mut().zip(&original) {
            let direction = (source[k] - source[a]).try_normalize().unwrap_or(DVec3::NEG_Z);
            points[k] = points[a] + direction * length;
        }
    }

    // Inverse kinematics frame by frame, warm-started from the previous solution.
    let solver = IkSolver::new(
        model,
        r.robot_points.clone(),
        r.weights.clone(),
        IkWeights {
            smoothness: config.smoothness,
            posture: config.posture,
        },
    );
    let (pelvis0, _) = frames_of[0];
    let mut state = IkState {
        root: pelvis0.compose(&robot_pelvis.inverse()),
        q: model.default_q(),
    };
    let mut solution = ClipFrames {
        root_positions: Vec::with_capacity(frames),
        root_rotations: Vec::with_capacity(frames),
        joint_positions: Vec::with_capacity(frames),
    };
    let mut fitted = Vec::with_capacity(frames);
    let (mut error_sum, mut error_count, mut error_max, mut clamped) = (0.0, 0usize, 0.0f64, 0usize);
    for (i, targets) in human.iter().enumerate() {
        let previous = (i > 0).then(|| state.q.clone());
        let iterations = if i == 0 {
            config.first_frame_iterations
        } else {
            config.iterations
        };
        let outcome = solver.solve(&mut state, targets, previous.as_deref(), iterations);
        clamped += outcome.at_limit as usize;
        let points = solver.point_positions(&state);
        for (k, (p, t)) in points.iter().zip(targets).enumerate() {
            if r.weights[k] > 0.0 {
                let e = (*p - *t).length() * 1000.0;
                error_sum += e;
                error_count += 1;
                error_max = error_max.max(e);
            }
        }
        fitted.push(points);
        solution.root_positions.push(state.root.translation);
        solution.root_rotations.push(state.root.rotation);
        solution.joint_positions.push(state.q.clone());
    }

    put_feet_on_ground(model, &mut solution, config.ground_height);
    // A cyclic source whose root does not come back (a walk cycle that advances) would jump back on
    // wrapping, so it loops only when the robot's end pose meets its start.
    let looping = motion.looping && closes_cycle(&solution);
    let mut clip = MotionClip::new(model, name, config.fps, looping, solution)
        .map_err(|e| err(format!("the retargeted clip is invalid: {e}")))?;
    clip.fit = Some(FitReport {
        mean_error_mm: error_sum / error_count.max(1) as f64,
        max_error_mm: error_max,
        clamped_frames: clamped,
    });
    Ok(Retargeted {
        clip,
        scale,
        targets: human,
        fitted,
    })
}

/// The root's last frame is within 5 cm and 0.1 rad of its first (so wrapping around is smooth).
fn closes_cycle(frames: &ClipFrames) -> bool {
    let (first, last) = (0, frames.root_positions.len() - 1);
    let distance = (frames.root_positions[last] - frames.root_positions[first]).length();
    let angle = frames.root_rotations[last].angle_between(frames.root_rotations[first]);
    distance < 0.05 && angle < 0.1
}

/// The lowest point of the feet in each frame.
pub fn lowest_foot_heights(model: &RobotModel, frames: &ClipFrames) -> Vec<f64> {
    let feet = foot_points(model);
    (0..frames.root_positions.len())
        .map(|i| {
            let root = Pose::new(frames.root_positions[i], frames.root_rotations[i]);
            let poses = kinematics::body_poses(model, &root, &frames.joint_positions[i]);
            feet.iter()
                .map(|p| poses[p.body].transform_point(p.offset).z)
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Shifts the whole clip vertically so that the feet in stance (the 10th percentile of the lowest foot
/// point) stand on the ground, then lifts any frame whose feet would still be under it.
pub fn put_feet_on_ground(model: &RobotModel, frames: &mut ClipFrames, ground: f64) {
    let lowest = lowest_foot_heights(model, frames);
    let mut sorted = lowest.clone();
    sorted.sort_by(f64::total_cmp);
    let stance = sorted[(sorted.len() - 1) / 10];
    let shift = ground - stance;
    for (root, low) in frames.root_positions.iter_mut().zip(&lowest) {
        root.z += shift + (ground - (low + shift)).max(0.0);
    }
}

#[cfg(test)]
mod tests;
