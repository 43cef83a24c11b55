//! Motion libraries and numpy: `numpy.load` reads a library `hover data builtin` wrote with the keys,
//! dtypes and shapes of docs/motion-format.md, and a library numpy wrote (`savez_compressed`, float32
//! and int32 arrays) is listed by `hover data inspect` and trained on by `hover-train`.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use hover_core::robot::RobotModel;
use hover_tests::interop::Python;
use hover_tests::{binary, hover_train};
use serde::Deserialize;

/// Prints each array's dtype and shape, the values of the few the test compares, and the largest
/// quaternion norm error, as JSON.
const DESCRIBE: &str = r#"
import json, sys
import numpy as np

lib = np.load(sys.argv[1])
arrays = {}
for key in lib.files:
    a = lib[key]
    shown = key in ("format_version", "joint_names", "clip_num_frames")
    arrays[key] = {"dtype": a.dtype.str, "shape": list(a.shape), "values": a.tolist() if shown else None}
norms = np.linalg.norm(lib["root_quat_xyzw"], axis=1)
print(json.dumps({"arrays": arrays, "quat_norm_error": float(np.abs(norms - 1.0).max())}))
"#;

/// Writes two clips of the library in argv[1] to argv[2] under new names, as numpy users would:
/// compressed, float32 joint angles, int32 frame counts.
const REWRITE: &str = r#"
import sys
import numpy as np

lib = np.load(sys.argv[1])
starts = np.concatenate([[0], np.cumsum(lib["clip_num_frames"])])
names = list(lib["clip_names"])
keep = [names.index("stand_0"), names.index("wave_left_0")]
frames = np.concatenate([np.arange(starts[i], starts[i + 1]) for i in keep])
per_clip = lambda key: lib[key][keep]
np.savez_compressed(
    sys.argv[2],
    format_version=np.array([1], dtype=np.int64),
    joint_names=lib["joint_names"],
    clip_names=np.array(["numpy_stand", "numpy_wave"]),
    clip_fps=per_clip("clip_fps"),
    clip_num_frames=per_clip("clip_num_frames").astype(np.int32),
    clip_looping=per_clip("clip_looping"),
    clip_weights=per_clip("clip_weights"),
    fit_mean_error_mm=per_clip("fit_mean_error_mm"),
    fit_max_error_mm=per_clip("fit_max_error_mm"),
    fit_clamped_frames=per_clip("fit_clamped_frames"),
    root_pos=lib["root_pos"][frames],
    root_quat_xyzw=lib["root_quat_xyzw"][frames],
    dof_pos=lib["dof_pos"][frames].astype(np.float32),
)
"#;

#[derive(Deserialize)]
struct Array {
    dtype: String,
    shape: Vec<usize>,
    values: Option<Vec<serde_json::Value>>,
}

#[derive(Deserialize)]
struct Description {
    arrays: BTreeMap<String, Array>,
    quat_norm_error: f64,
}

fn hover(args: &[&str], paths: &[&Path]) -> String {
    let output = Command::new(binary("hover")).args(args).args(paths).output().unwrap();
    assert!(
        output.status.success(),
        "hover {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

#[test]
fn numpy_reads_a_library_written_by_hover() {
    let Some(python) = Python::find("numpy_reads_a_library_written_by_hover") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let library = dir.path().join("builtin.npz");
    hover(&["data", "builtin", "--out"], &[&library]);
    let description: Description = serde_json::from_slice(&python.run(DESCRIBE, &[library.as_os_str()])).unwrap();
    let arrays = &description.arrays;

    let clips = arrays["clip_names"].shape[0];
    let frame_counts = arrays["clip_num_frames"].values.as_ref().unwrap();
    let frames: u64 = frame_counts.iter().map(|v| v.as_u64().unwrap()).sum();
    let frames = frames as usize;
    let joints = RobotModel::h1().num_joints();
    let expected: [(&str, &str, Vec<usize>); 13] = [
        ("format_version", "<i8", vec![1]),
        ("joint_names", "<U", vec![joints]),
        ("clip_names", "<U", vec![clips]),
        ("clip_fps", "<f8", vec![clips]),
        ("clip_num_frames", "<i8", vec![clips]),
        ("clip_looping", "|b1", vec![clips]),
        ("clip_weights", "<f8", vec![clips]),
        ("fit_mean_error_mm", "<f8", vec![clips]),
        ("fit_max_error_mm", "<f8", vec![clips]),
        ("fit_clamped_frames", "<i8", vec![clips]),
        ("root_pos", "<f8", vec![frames, 3]),
        ("root_quat_xyzw", "<f8", vec![frames, 4]),
        ("dof_pos", "<f8", vec![frames, joints]),
    ];
    assert_eq!(
        arrays.len(),
        expected.len(),
        "keys: {:?}",
        arrays.keys().collect::<Vec<_>>()
    );
    for (key, dtype, shape) in expected {
        let array = arrays.get(key).unwrap_or_else(|| panic!("{key} is missing"));
        assert!(
            array.dtype.starts_with(dtype),
            "{key}: dtype {} is not {dtype}",
            array.dtype
        );
        assert_eq!(array.shape, shape, "{key}");
    }
    assert_eq!(arrays["format_version"].values.as_ref().unwrap()[0], 1);
    let names: Vec<String> = RobotModel::h1().joints.iter().map(|j| j.name.clone()).collect();
    let written: Vec<&str> = arrays["joint_names"]
        .values
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(written, names);
    assert!(description.quat_norm_error < 1e-9, "{}", description.quat_norm_error);
}

#[test]
fn a_library_written_by_numpy_is_inspected_and_trained_on() {
    let Some(python) = Python::find("a_library_written_by_numpy_is_inspected_and_trained_on") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (builtin, library) = (dir.path().join("builtin.npz"), dir.path().join("numpy.npz"));
    hover(&["data", "builtin", "--out"], &[&builtin]);
    python.run(REWRITE, &[builtin.as_os_str(), library.as_os_str()]);

    let table = hover(&["data", "inspect"], &[&library]);
    assert!(table.contains("numpy_stand") && table.contains("numpy_wave"), "{table}");

    let out = dir.path().join("run");
    let motions = format!("motions={{source=\"file\", path={:?}}}", library.display().to_string());
    let tiny = [
        motions.as_str(),
        "env.num_envs=2",
        "schedule.steps_per_env=4",
        "schedule.oracle_iterations=2",
        "ppo.actor_hidden=[32]",
        "ppo.critic_hidden=[32]",
    ];
    hover_train(&out, &tiny, &["--phases", "oracle"]);
    let csv = std::fs::read_to_string(out.join("oracle_progress.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "a header and two iterations:\n{csv}");
    let resolved = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(resolved.contains("numpy.npz"), "{resolved}");
}
