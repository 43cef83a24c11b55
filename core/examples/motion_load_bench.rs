//! Writes and loads a motion library of 1,000 clips and prints the times.
//!
//! `cargo run --release -p hover-core --example motion_load_bench`
//!
//! The clips are the built-in ones, repeated with small joint offsets to make each unique. Loading
//! parses the npz and derives every clip (forward kinematics, velocities), so the reference printed
//! beside it is the derivation alone (`MotionClip::new` over the same frames) plus reading the bytes.

use std::time::Instant;

use hover_core::motion::{builtin, read_library, write_library, MotionClip, MotionLibrary};
use hover_core::robot::RobotModel;

const CLIPS: usize = 1000;

fn main() {
    let model = RobotModel::h1();
    let base = builtin::library();
    let mut library = MotionLibrary::new();
    for i in 0..CLIPS {
        let source = &base.clips()[i % base.len()];
        let mut frames = source.frames().clone();
        let offset = 0.001 * (i / base.len()) as f64;
        for q in &mut frames.joint_positions {
            for (v, joint) in q.iter_mut().zip(&model.joints) {
                *v = (*v + offset).clamp(joint.lower, joint.upper);
            }
        }
        let clip = MotionClip::new(
            &model,
            format!("{}_{i}", source.name),
            source.fps,
            source.looping,
            frames,
        )
        .expect("valid frames");
        library.push(clip).expect("unique names");
    }
    let frames: usize = library.clips().iter().map(MotionClip::num_frames).sum();
    let path = std::env::temp_dir().join(format!("motion_load_bench_{}.npz", std::process::id()));

    let t = Instant::now();
    write_library(&path, &model, &library).expect("write");
    let write_s = t.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);

    let t = Instant::now();
    let loaded = read_library(&path, &model).expect("load");
    let load_s = t.elapsed().as_secs_f64();
    assert_eq!(loaded.len(), CLIPS);

    // Reference: the bytes alone, and deriving the same clips from frames already in memory.
    let t = Instant::now();
    let raw = std::fs::read(&path).expect("read");
    let read_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for clip in library.clips() {
        let derived = MotionClip::new(&model, clip.name.clone(), clip.fps, clip.looping, clip.frames().clone());
        std::hint::black_box(derived.expect("valid"));
    }
    let derive_s = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&path);

    println!(
        "{CLIPS} clips, {frames} frames ({:.1} h of motion), {:.1} MB",
        library.total_duration() / 3600.0,
        bytes as f64 / 1e6
    );
    println!("write: {write_s:.3} s");
    println!(
        "load:  {load_s:.3} s = {:.2} x (read bytes {read_s:.3} s + derive clips {derive_s:.3} s)",
        load_s / (read_s + derive_s)
    );
    std::hint::black_box(raw);
}
