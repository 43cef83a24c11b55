//! Retargeting the real mocap of the reference folder (`shared/reference/motions` beside the
//! workspace). Skipped with a message where that folder is absent. The release-mode figures for every
//! clip come from `cargo run --release -p hover-core --example retarget_reference`.

use std::path::{Path, PathBuf};

use hover_core::motion::{gait_summary, import_file, ImportOptions, MotionClip};
use hover_core::robot::RobotModel;

fn reference() -> Option<PathBuf> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/reference/motions"));
    if dir.is_dir() {
        Some(dir.to_path_buf())
    } else {
        hover_core::skipped_tests::report_skip(
            "reference_motions",
            &format!("no reference motions at {}", dir.display()),
        );
        None
    }
}

fn retarget(model: &RobotModel, file: &Path) -> MotionClip {
    let clip = import_file(model, file, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let fit = clip.fit.expect("retargeted clips carry their fit");
    eprintln!(
        "{}: {} frames, mean {:.1} mm, max {:.1} mm, {} frames clamped",
        file.display(),
        clip.num_frames(),
        fit.mean_error_mm,
        fit.max_error_mm,
        fit.clamped_frames
    );
    clip
}

fn assert_walks(model: &RobotModel, clip: &MotionClip, min_travel: f64) {
    let gait = gait_summary(model, clip);
    assert!(
        gait.travel > min_travel,
        "{}: pelvis travels {:.2} m",
        clip.name,
        gait.travel
    );
    assert!(
        gait.lead_changes >= 2,
        "{}: feet swap the lead {} times",
        clip.name,
        gait.lead_changes
    );
    assert!(
        gait.lift_changes >= 2,
        "{}: feet swap the higher foot {} times",
        clip.name,
        gait.lift_changes
    );
    let fit = clip.fit.unwrap();
    assert!(fit.mean_error_mm < 20.0, "{}: {fit:?}", clip.name);
}

#[test]
fn deepmimic_walk_becomes_a_robot_walk() {
    let Some(dir) = reference() else { return };
    let model = RobotModel::h1();
    // One gait cycle of 1.27 s covering about 1.24 m.
    let clip = retarget(&model, &dir.join("deepmimic_humanoid3d/humanoid3d_walk.txt"));
    assert_walks(&model, &clip, 0.9);
}

#[test]
fn cmu_walks_become_robot_walks() {
    let Some(dir) = reference() else { return };
    let model = RobotModel::h1();
    for file in ["cmu_bvh_cgspeed/02_01.bvh", "cmu_bvh_daz/07_03.bvh"] {
        let clip = retarget(&model, &dir.join(file));
        assert_walks(&model, &clip, 2.0);
    }
}

#[test]
fn every_reference_clip_retargets() {
    let Some(dir) = reference() else { return };
    let model = RobotModel::h1();
    let mut count = 0;
    for sub in ["cmu_bvh_cgspeed", "cmu_bvh_daz", "deepmimic_humanoid3d"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for file in files {
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".md") || name.starts_with("character_") {
                continue;
            }
            let clip = retarget(&model, &file);
            let lowest = hover_core::motion::retarget::lowest_foot_heights(&model, clip.frames());
            assert!(lowest.iter().all(|&h| h >= -1e-9), "{name}: a foot under the ground");
            count += 1;
        }
    }
    assert!(count > 0);
}
