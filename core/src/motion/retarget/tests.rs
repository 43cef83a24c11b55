//! Retargeting contracts, on motions whose answer is known: a BVH written from the robot's own forward
//! kinematics must come back as the joint angles that made it.

use super::*;
use crate::math::{quat_from_rpy, rpy_from_quat};
use crate::motion::bvh::parse_bvh;
use crate::motion::mapping::{PointPair, RobotPoint};
use std::collections::BTreeMap;
use std::fmt::Write;

/// BVH centimetres per robot metre, and the robot-to-BVH axes (BVH: Y up, facing +Z, +X left).
const CM: f64 = 100.0;
const TOE: [f64; 3] = [0.12, 0.0, -0.03];

fn to_bvh_axes(v: DVec3) -> DVec3 {
    DVec3::new(v.y, v.z, v.x)
}

fn bvh_axes_quat() -> DQuat {
    DQuat::from_mat3(&DMat3::from_cols(
        to_bvh_axes(DVec3::X),
        to_bvh_axes(DVec3::Y),
        to_bvh_axes(DVec3::Z),
    ))
}

fn end_site(model: &RobotModel, body: usize) -> Option<DVec3> {
    let name = &model.bodies[body].name;
    if name == "pelvis" {
        Some(DVec3::new(0.0, 0.0, 0.75))
    } else if name.ends_with("elbow_link") {
        Some(DVec3::new(0.3, 0.0, 0.0))
    } else if name.ends_with("ankle_link") {
        Some(DVec3::from_array(TOE))
    } else {
        None
    }
}

/// A BVH whose skeleton is the robot's body tree (joint offsets = body origins, in cm, Y up), with end
/// sites at the hand, head and toe points, and frames from the given states.
fn robot_bvh(model: &RobotModel, states: &[IkState], fps: f64) -> String {
    let mut out = String::from("HIERARCHY\n");
    fn write_body(model: &RobotModel, body: usize, depth: usize, out: &mut String) {
        let pad = "  ".repeat(depth);
        let b = &model.bodies[body];
        let keyword = if b.parent.is_none() { "ROOT" } else { "JOINT" };
        let o = b.origin.translation * CM;
        let channels = if b.parent.is_none() {
            "6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
        } else {
            "3 Zrotation Yrotation Xrotation"
        };
        writeln!(
            out,
            "{pad}{keyword} {}\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}  CHANNELS {channels}",
            b.name, o.x, o.y, o.z
        )
        .unwrap();
        for child in (0..model.bodies.len()).filter(|&c| model.bodies[c].parent == Some(body)) {
            write_body(model, child, depth + 1, out);
        }
        if let Some(e) = end_site(model, body) {
            let e = e * CM;
            writeln!(
                out,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {} {} {}\n{pad}  }}",
                e.x, e.y, e.z
            )
            .unwrap();
        }
        writeln!(out, "{pad}}}").unwrap();
    }
    write_body(model, 0, 0, &mut out);
    writeln!(out, "MOTION\nFrames: {}\nFrame Time: {}", states.len(), 1.0 / fps).unwrap();
    // Depth-first order, as the hierarchy was written.
    let mut order = Vec::new();
    fn visit(model: &RobotModel, body: usize, order: &mut Vec<usize>) {
        order.push(body);
        for child in (0..model.bodies.len()).filter(|&c| model.bodies[c].parent == Some(body)) {
            visit(model, child, order);
        }
    }
    visit(model, 0, &mut order);
    let zyx_degrees = |q: DQuat| {
        let (x, y, z) = rpy_from_quat(q);
        format!("{} {} {}", z.to_degrees(), y.to_degrees(), x.to_degrees())
    };
    for s in states {
        let mut row = Vec::new();
        for &body in &order {
            let b = &model.bodies[body];
            if b.parent.is_none() {
                let p = to_bvh_axes(s.root.translation) * CM;
                row.push(format!(
                    "{} {} {} {}",
                    p.x,
                    p.y,
                    p.z,
                    zyx_degrees(bvh_axes_quat() * s.root.rotation)
                ));
            } else {
                let joint = b.joint.map_or(DQuat::IDENTITY, |j| {
                    DQuat::from_axis_angle(model.joints[j].axis, s.q[j])
                });
                row.push(zyx_degrees(b.origin.rotation * joint));
            }
        }
        writeln!(out, "{}", row.join(" ")).unwrap();
    }
    out
}

/// The mapping for [`robot_bvh`]: every keypoint to its own body (or end site), toes included.
fn robot_mapping(model: &RobotModel) -> SkeletonMapping {
    let mut points: Vec<PointPair> = model
        .keypoints
        .iter()
        .map(|k| {
            let body = &model.bodies[k.body].name;
            let human = if k.offset == DVec3::ZERO {
                body.clone()
            } else {
                format!("{body}_end")
            };
            PointPair {
                robot: k.name.clone(),
                human,
                weight: 1.0,
                offset: OffsetFrame::None,
            }
        })
        .collect();
    let mut robot_points = BTreeMap::new();
    for side in ["left", "right"] {
        robot_points.insert(
            format!("{side}_toe"),
            RobotPoint {
                body: format!("{side}_ankle_link"),
                offset: TOE,
            },
        );
        points.push(PointPair {
            robot: format!("{side}_toe"),
            human: format!("{side}_ankle_link_end"),
            weight: 1.0,
            offset: OffsetFrame::None,
        });
    }
    SkeletonMapping {
        name: "robot".into(),
        unit_scale: 1.0 / CM,
        up: "+y".into(),
        forward: "+z".into(),
        left_hip: "left_hip_pitch_link".into(),
        right_hip: "right_hip_pitch_link".into(),
        left_shoulder: "left_shoulder_roll_link".into(),
        right_shoulder: "right_shoulder_roll_link".into(),
        robot_left_hip: "left_hip_pitch_link".into(),
        robot_right_hip: "right_hip_pitch_link".into(),
        robot_left_shoulder: "left_shoulder_roll_link".into(),
        robot_right_shoulder: "right_shoulder_roll_link".into(),
        robot_points,
        points,
    }
}

/// Smooth motion of every joint, walking forward and turning, feet on the ground.
fn known_motion(model: &RobotModel, frames: usize, fps: f64) -> Vec<IkState> {
    let mut states: Vec<IkState> = (0..frames)
        .map(|i| {
            let t = i as f64 / fps;
            // Around the default pose, a quarter of each joint's half range: poses a person makes.
            let q = model
                .joints
                .iter()
                .enumerate()
                .map(|(j, joint)| {
                    let half = (joint.upper - joint.lower) / 2.0;
                    let v = joint.default_position + 0.25 * half * (1.3 * t + j as f64).sin();
                    v.clamp(joint.lower + 0.01, joint.upper - 0.01)
                })
                .collect();
            IkState {
                root: Pose::new(
                    DVec3::new(0.4 * t, 0.1 * t, 1.0),
                    quat_from_rpy(0.05 * t.sin(), 0.1, 0.3 * t),
                ),
                q,
            }
        })
        .collect();
    let mut frames_of = ClipFrames {
        root_positions: states.iter().map(|s| s.root.translation).collect(),
        root_rotations: states.iter().map(|s| s.root.rotation).collect(),
        joint_positions: states.iter().map(|s| s.q.clone()).collect(),
    };
    let lowest = lowest_foot_heights(model, &frames_of);
    for (s, low) in states.iter_mut().zip(&lowest) {
        s.root.translation.z -= low;
    }
    frames_of.root_positions = states.iter().map(|s| s.root.translation).collect();
    assert!(lowest_foot_heights(model, &frames_of).iter().all(|h| h.abs() < 1e-9));
    states
}

#[test]
fn bvh_written_from_robot_kinematics_retargets_to_its_joint_angles() {
    let model = RobotModel::h1();
    let fps = 30.0;
    let truth = known_motion(&model, 60, fps);
    let text = robot_bvh(&model, &truth, fps);
    let motion = parse_bvh(&text, "robot.bvh").unwrap();
    let clip = retarget(
        &model,
        &motion,
        &robot_mapping(&model),
        &RetargetConfig::default(),
        "robot",
    )
    .unwrap();
    let fit = clip.fit.unwrap();
    assert!(fit.max_error_mm <= 10.0, "{fit:?}");
    assert_eq!(clip.num_frames(), truth.len());
    let mut worst_joint = 0.0f64;
    let mut worst_point = 0.0f64;
    for (i, s) in truth.iter().enumerate() {
        for (a, b) in clip.frames().joint_positions[i].iter().zip(&s.q) {
            worst_joint = worst_joint.max((a - b).abs());
        }
        let poses = kinematics::body_poses(&model, &s.root, &s.q);
        for (a, b) in clip
            .keypoint_positions(i)
            .iter()
            .zip(kinematics::keypoint_positions(&model, &poses))
        {
            worst_point = worst_point.max((*a - b).length());
        }
    }
    eprintln!(
        "round trip: {fit:?}, worst keypoint {:.2} mm, worst joint {worst_joint:.4} rad",
        worst_point * 1e3
    );
    assert!(worst_point <= 0.010, "worst keypoint error {worst_point} m");
    assert!(worst_joint <= 0.03, "worst joint error {worst_joint} rad");
}

#[test]
fn retargeted_feet_never_go_under_the_ground() {
    let model = RobotModel::h1();
    let mut truth = known_motion(&model, 30, 30.0);
    // Sink the source into the floor: retargeting must lift it back out.
    for s in &mut truth {
        s.root.translation.z -= 0.2;
    }
    let motion = parse_bvh(&robot_bvh(&model, &truth, 30.0), "sunk.bvh").unwrap();
    let clip = retarget(
        &model,
        &motion,
        &robot_mapping(&model),
        &RetargetConfig::default(),
        "sunk",
    )
    .unwrap();
    let lowest = lowest_foot_heights(&model, clip.frames());
    assert!(lowest.iter().all(|&h| h >= -1e-9), "{lowest:?}");
    assert!(lowest.iter().any(|&h| h.abs() < 1e-6), "stance feet touch the ground");
}

#[test]
fn a_mapping_naming_a_missing_joint_is_an_error_naming_the_file() {
    let model = RobotModel::h1();
    let truth = known_motion(&model, 3, 30.0);
    let motion = parse_bvh(&robot_bvh(&model, &truth, 30.0), "robot.bvh").unwrap();
    let mut mapping = robot_mapping(&model);
    mapping.points[3].human = "Tail".into();
    let err = retarget(&model, &motion, &mapping, &RetargetConfig::default(), "x")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("robot.bvh: mapping 'robot' needs joint 'Tail'"),
        "{err}"
    );
    let mut mapping = robot_mapping(&model);
    mapping.points[3].robot = "wing".into();
    let err = retarget(&model, &motion, &mapping, &RetargetConfig::default(), "x")
        .unwrap_err()
        .to_string();
    assert!(err.contains("'wing' is neither a keypoint"), "{err}");
}

#[test]
fn a_cyclic_source_loops_only_when_its_root_comes_back() {
    let model = RobotModel::h1();
    let walking = known_motion(&model, 30, 30.0);
    let mut motion = parse_bvh(&robot_bvh(&model, &walking, 30.0), "walk.bvh").unwrap();
    motion.looping = true;
    let clip = retarget(
        &model,
        &motion,
        &robot_mapping(&model),
        &RetargetConfig::default(),
        "walk",
    )
    .unwrap();
    assert!(!clip.looping, "an advancing cycle must not wrap");
    let mut still = walking.clone();
    for s in &mut still {
        s.root = walking[0].root;
    }
    let mut motion = parse_bvh(&robot_bvh(&model, &still, 30.0), "still.bvh").unwrap();
    motion.looping = true;
    let clip = retarget(
        &model,
        &motion,
        &robot_mapping(&model),
        &RetargetConfig::default(),
        "still",
    )
    .unwrap();
    assert!(clip.looping);
}
