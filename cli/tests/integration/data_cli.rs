//! `hover data`: the built-in library written by one command reads back in another.

use std::process::Command;

#[test]
fn builtin_then_inspect_lists_the_clips() {
    let dir = std::env::temp_dir().join(format!("hover_data_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("builtin.npz");
    let hover = env!("CARGO_BIN_EXE_hover");
    let status = Command::new(hover)
        .args(["data", "builtin", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let inspect = Command::new(hover)
        .args(["data", "inspect"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(inspect.status.success());
    let table = String::from_utf8(inspect.stdout).unwrap();
    assert!(table.contains("walk_0.5mps") && table.contains("squat_"), "{table}");
    let missing = Command::new(hover)
        .args(["data", "retarget", "no_such_file.bvh", "--out"])
        .arg(dir.join("x.npz"))
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no_such_file.bvh"));
    std::fs::remove_dir_all(&dir).ok();
}
