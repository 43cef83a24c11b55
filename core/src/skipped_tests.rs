//! Tests that cannot run where they are (no root for network namespaces, no reference mocap beside
//! the clone, no `ldd`) say so instead of passing in silence: each skip is printed on stderr and
//! appended to the file `HOVER_SKIPPED_TESTS` names, which `scripts/test.sh` counts and lists at the end.

use std::io::Write;

/// The environment variable naming the file skips are appended to.
pub const SKIPPED_TESTS_ENV: &str = "HOVER_SKIPPED_TESTS";

/// Reports that `test` is skipped because of `reason`.
pub fn report_skip(test: &str, reason: &str) {
    eprintln!("skipped: {test}: {reason}");
    let Some(path) = std::env::var_os(SKIPPED_TESTS_ENV) else {
        return;
    };
    // One write of the whole line: tests skip from parallel threads and processes, and appends of one
    // write each do not interleave.
    let line = format!("{test}: {reason}\n");
    let appended = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut file| file.write_all(line.as_bytes()));
    if let Err(error) = appended {
        eprintln!(
            "could not record the skip in {}: {error}",
            std::path::Path::new(&path).display()
        );
    }
}
