//! Retargets every clip of the reference mocap folder (`../shared/reference/motions` beside the
//! workspace, or the folder given as the first argument) and prints its fit, timing and gait figures.
//!
//! `cargo run --release -p hover-core --example retarget_reference [folder]`

use std::path::{Path, PathBuf};
use std::time::Instant;

use hover_core::motion::{gait_summary, import_file, ImportOptions, SourceFormat};
use hover_core::robot::RobotModel;

fn clips_in(folder: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let Ok(dirs) = std::fs::read_dir(folder) else {
        return files;
    };
    for dir in dirs.flatten() {
        let Ok(entries) = std::fs::read_dir(dir.path()) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if SourceFormat::of(&path).is_some() && !name.starts_with("character_") && name != "SOURCE.md" {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

fn main() {
    let folder = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/motions"));
    let files = clips_in(&folder);
    if files.is_empty() {
        eprintln!("no reference motions under {}; nothing to do", folder.display());
        return;
    }
    let model = RobotModel::h1();
    let options = ImportOptions::default();
    println!(
        "{:<36} {:>7} {:>7} {:>9} {:>9} {:>8} {:>8} {:>7} {:>5}",
        "clip", "src s", "frames", "mean mm", "max mm", "clamped", "time ms", "travel", "leads"
    );
    let mut failures = 0;
    let started = Instant::now();
    for file in &files {
        let label = format!(
            "{}/{}",
            file.parent()
                .and_then(|p| p.file_name())
                .map_or("".into(), |n| n.to_string_lossy()),
            file.file_name().map_or("".into(), |n| n.to_string_lossy())
        );
        let t = Instant::now();
        match import_file(&model, file, &options) {
            Ok(clip) => {
                let ms = t.elapsed().as_secs_f64() * 1e3;
                let fit = clip.fit.expect("retargeted clips carry a fit");
                let gait = gait_summary(&model, &clip);
                println!(
                    "{label:<36} {:>7.2} {:>7} {:>9.1} {:>9.1} {:>8} {:>8.1} {:>7.2} {:>5}",
                    clip.duration(),
                    clip.num_frames(),
                    fit.mean_error_mm,
                    fit.max_error_mm,
                    fit.clamped_frames,
                    ms,
                    gait.travel,
                    gait.lead_changes
                );
            }
            Err(e) => {
                failures += 1;
                println!("{label:<36} ERROR {e}");
            }
        }
    }
    println!(
        "{} clips, {failures} failed, {:.2} s in all",
        files.len(),
        started.elapsed().as_secs_f64()
    );
    if failures > 0 {
        std::process::exit(1);
    }
}
