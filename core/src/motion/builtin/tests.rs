//! Properties every built-in clip must have.

use super::*;

fn each_frame(mut check: impl FnMut(&MotionClip, usize, &[Pose])) {
    let model = RobotModel::h1();
    for clip in library().clips() {
        let f = clip.frames();
        for i in 0..clip.num_frames() {
            let root = Pose::new(f.root_positions[i], f.root_rotations[i]);
            let poses = kinematics::body_poses(&model, &root, &f.joint_positions[i]);
            check(clip, i, &poses);
        }
    }
}

#[test]
fn builtin_library_has_every_kind_in_several_clips() {
    let lib = library();
    assert!((30..=50).contains(&lib.len()), "{} clips", lib.len());
    for kind in [
        "stand",
        "wave",
        "reach",
        "squat",
        "crouch_",
        "torso_turn",
        "step_in_place",
        "walk_",
        "turn",
    ] {
        let n = lib.clips().iter().filter(|c| c.name.contains(kind)).count();
        assert!(n >= 3, "{kind}: {n} clips");
    }
    for clip in lib.clips() {
        assert!(
            (4.0..=10.0).contains(&clip.duration()),
            "{} lasts {}",
            clip.name,
            clip.duration()
        );
    }
}

#[test]
fn builtin_library_is_deterministic() {
    let model = RobotModel::h1();
    let a = build(&model);
    let b = library();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.clips().iter().zip(b.clips()) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.frames(), y.frames());
    }
}

#[test]
fn builtin_joints_stay_within_limits() {
    let model = RobotModel::h1();
    for clip in library().clips() {
        for q in &clip.frames().joint_positions {
            for (v, j) in q.iter().zip(&model.joints) {
                assert!(*v >= j.lower && *v <= j.upper, "{}: {} = {v}", clip.name, j.name);
            }
        }
    }
}

#[test]
fn builtin_feet_touch_but_never_go_under_the_ground() {
    let model = RobotModel::h1();
    for clip in library().clips() {
        let lowest = lowest_foot_heights(&model, clip.frames());
        for (i, h) in lowest.iter().enumerate() {
            assert!(h.abs() < 1e-6, "{} frame {i}: lowest foot point at {h} m", clip.name);
        }
    }
}

#[test]
fn builtin_hands_stay_outside_the_torso() {
    let model = RobotModel::h1();
    let hands = ["left_hand_keypoint", "right_hand_keypoint"].map(|n| model.keypoint_index(n).unwrap());
    let mut closest = f64::INFINITY;
    each_frame(|clip, i, poses| {
        let keypoints = kinematics::keypoint_positions(&model, poses);
        for &h in &hands {
            let clearance = hand_torso_clearance(&model, poses, keypoints[h]);
            closest = closest.min(clearance);
            assert!(
                clearance > 0.15,
                "{} frame {i}: hand {clearance:.3} m from the torso axis",
                clip.name
            );
        }
    });
    assert!(closest.is_finite());
}

#[test]
fn builtin_stance_feet_do_not_slide_and_walks_advance() {
    let model = RobotModel::h1();
    let feet = ["left_ankle_link", "right_ankle_link"].map(|n| model.keypoint_index(n).unwrap());
    for clip in library().clips() {
        // A foot whose ankle is within 5 mm of its standing height is in stance: it must not move more
        // than 1 cm per frame horizontally.
        for i in 1..clip.num_frames() {
            for &f in &feet {
                let (a, b) = (clip.keypoint_positions(i - 1)[f], clip.keypoint_positions(i)[f]);
                if a.z < ANKLE_HEIGHT + 0.005 && b.z < ANKLE_HEIGHT + 0.005 {
                    let slide = ((b - a) * DVec3::new(1.0, 1.0, 0.0)).length();
                    assert!(slide < 0.01, "{} frame {i}: stance foot slides {slide:.4} m", clip.name);
                }
            }
        }
        if clip.name.starts_with("walk_") && !clip.name.starts_with("walk_turn") {
            let travel = clip.frames().root_positions.last().unwrap().truncate().length();
            assert!(travel > 1.5, "{} travels only {travel:.2} m", clip.name);
        }
    }
}

#[test]
fn waves_raise_the_hand_above_the_shoulder() {
    let model = RobotModel::h1();
    let lib = library();
    let clip = lib.by_name("wave_left_0").unwrap();
    let hand = model.keypoint_index("left_hand_keypoint").unwrap();
    let shoulder = model.keypoint_index("left_shoulder_roll_link").unwrap();
    let mid = clip.num_frames() / 2;
    let k = clip.keypoint_positions(mid);
    assert!(
        k[hand].z > k[shoulder].z,
        "hand {} shoulder {}",
        k[hand].z,
        k[shoulder].z
    );
}
