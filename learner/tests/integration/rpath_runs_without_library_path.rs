//! Test and example binaries find libtorch through the rpath that build.rs embeds, with no
//! LD_LIBRARY_PATH: this test re-runs itself with an empty environment.

use std::process::Command;

/// The child's test, by its full name in this binary.
const CHILD_TEST: &str = "rpath_runs_without_library_path::libtorch_tensor_arithmetic_runs";

#[test]
fn libtorch_tensor_arithmetic_runs() {
    let sum = tch::Tensor::from_slice(&[1.0f32, 2.0, 3.0]).sum(tch::Kind::Float);
    assert_eq!(sum.double_value(&[]), 6.0);
}

#[test]
fn test_binary_starts_with_an_empty_environment() {
    if std::env::var_os("HOVER_RPATH_CHILD").is_some() {
        return;
    }
    let output = Command::new(std::env::current_exe().unwrap())
        .env_clear()
        .env("HOVER_RPATH_CHILD", "1")
        .args([CHILD_TEST, "--exact", "--test-threads", "1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "child failed: {stdout}\n{stderr}");
    assert!(stdout.contains("1 passed"), "{stdout}");
}
