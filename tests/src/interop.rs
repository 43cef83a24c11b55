//! The Python tools the interop tests open this project's files with, installed by
//! `scripts/setup-interop.sh` (which `scripts/test.sh` runs). Where they are missing a test says so and
//! skips, except under CI (`CI` set), where a missing tool fails the test: CI must run every check.

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A `python3` that imports the pinned interop packages.
pub struct Python {
    interpreter: OsString,
    packages: OsString,
}

impl Python {
    /// The installed tools, or `None` (with the reason printed) where they are not installed outside CI.
    pub fn find(test: &str) -> Option<Python> {
        let missing = |why: String| {
            let message = format!("{test}: {why}; run `eval \"$(scripts/setup-interop.sh)\"` or use scripts/test.sh");
            assert!(
                std::env::var_os("CI").is_none(),
                "{message} (CI runs every interop test)"
            );
            hover_core::skipped_tests::report_skip(test, &message);
            None
        };
        let Some(packages) = std::env::var_os("HOVER_INTEROP_PYTHONPATH") else {
            return missing("HOVER_INTEROP_PYTHONPATH is not set".into());
        };
        if !Path::new(&packages).join(".complete").exists() {
            return missing(format!("{} holds no complete install", Path::new(&packages).display()));
        }
        let interpreter = std::env::var_os("HOVER_INTEROP_PYTHON").unwrap_or_else(|| "python3".into());
        Some(Python { interpreter, packages })
    }

    /// Foxglove's published JSON schemas, one `<Name>.json` per `foxglove.<Name>` schema.
    pub fn foxglove_schemas(&self) -> PathBuf {
        Path::new(&self.packages).join("foxglove-schemas")
    }

    /// Runs `script` with `args`; returns its standard output, or panics with its output where it fails.
    pub fn run(&self, script: &str, args: &[&OsStr]) -> Vec<u8> {
        let output = Command::new(&self.interpreter)
            .env("PYTHONPATH", &self.packages)
            .arg("-c")
            .arg(script)
            .args(args)
            .output()
            .expect("python3 starts");
        assert!(
            output.status.success(),
            "python failed ({}):\n{}\n{}",
            output.status,
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        output.stdout
    }
}
