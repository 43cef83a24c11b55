//! Deployment runs without libtorch: no crate of `hover-deploy`'s build graph is `tch` or `torch-sys`, and
//! the built binary needs no libtorch library at load time.

use std::process::Command;

#[test]
fn no_dependency_of_hover_deploy_is_tch_or_torch_sys() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .args([
            "tree",
            "--package",
            "hover-deploy",
            "--edges",
            "normal,build",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let tree = String::from_utf8(output.stdout).unwrap();
    assert!(
        tree.lines().any(|l| l.starts_with("hover-core ")),
        "the tree lists dependencies:\n{tree}"
    );
    let torch: Vec<&str> = tree
        .lines()
        .filter(|l| l.starts_with("tch ") || l.starts_with("torch-sys ") || l.starts_with("hover-learner "))
        .collect();
    assert!(torch.is_empty(), "hover-deploy depends on {torch:?}");
}

#[test]
fn the_binary_loads_no_libtorch_library() {
    let binary = env!("CARGO_BIN_EXE_hover-deploy");
    let Ok(output) = Command::new("ldd").arg(binary).output() else {
        hover_core::skipped_tests::report_skip(
            "the_binary_loads_no_libtorch_library",
            "ldd is not available to list the binary's dynamic dependencies",
        );
        return;
    };
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let needed = String::from_utf8_lossy(&output.stdout);
    assert!(
        needed.contains("libc.so"),
        "ldd lists the dynamic dependencies:\n{needed}"
    );
    for library in ["libtorch", "libc10", "libtorch_cpu"] {
        assert!(!needed.contains(library), "the binary needs {library}:\n{needed}");
    }
}
