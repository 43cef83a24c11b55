//! The motion library file: an `.npz` (a zip of `.npy` arrays, `numpy.load` reads it).
//!
//! Clips are concatenated along one frame axis; `clip_num_frames` splits it. With `C` clips,
//! `F` frames in all and `J` joints:
//!
//! | key | dtype | shape | meaning |
//! |---|---|---|---|
//! | `format_version` | int64 | (1,) | 1 |
//! | `joint_names` | str | (J,) | joint order of `dof_pos`; must equal the robot's |
//! | `clip_names` | str | (C,) | unique names |
//! | `clip_fps` | float64 | (C,) | frames per second |
//! | `clip_num_frames` | int64 | (C,) | frames of each clip, in file order |
//! | `clip_looping` | bool | (C,) | the clip continues from its last frame to its first |
//! | `clip_weights` | float64 | (C,) | relative draw probability |
//! | `fit_mean_error_mm` | float64 | (C,) | retarget fit, NaN for clips that were not retargeted |
//! | `fit_max_error_mm` | float64 | (C,) | as above |
//! | `fit_clamped_frames` | int64 | (C,) | frames with a joint at a limit, -1 when not retargeted |
//! | `root_pos` | float64 | (F, 3) | pelvis position, world, metres, Z up |
//! | `root_quat_xyzw` | float64 | (F, 4) | pelvis orientation, world, (x, y, z, w) |
//! | `dof_pos` | float64 | (F, J) | joint angles, radians |
//!
//! Velocities and keypoints are not stored: they are derived at load, exactly as for any clip.
//! Readers accept float32 and int32 where float64 and int64 are written.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::path::Path;

use super::npy::{NpyArray, NpyData};
use super::{ClipFrames, FitReport, MotionClip, MotionError, MotionLibrary};
use crate::math::{DQuat, DVec3};
use crate::robot::RobotModel;

pub const FORMAT_VERSION: i64 = 1;

/// Writes the library to `path` (uncompressed members: fastest to write and to load).
pub fn write_library(path: &Path, model: &RobotModel, library: &MotionLibrary) -> Result<(), MotionError> {
    let file = std::fs::File::create(path).map_err(|e| MotionError::io(path, e))?;
    write_library_to(std::io::BufWriter::new(file), model, library)
        .map_err(|e| MotionError::format(&path.display().to_string(), e))
}

/// Reads and validates a library written by [`write_library`] (or by Python with the same keys).
pub fn read_library(path: &Path, model: &RobotModel) -> Result<MotionLibrary, MotionError> {
    let bytes = std::fs::read(path).map_err(|e| MotionError::io(path, e))?;
    read_library_bytes(&bytes, model, &path.display().to_string())
}

fn write_library_to<W: Write + std::io::Seek>(
    writer: W,
    model: &RobotModel,
    library: &MotionLibrary,
) -> Result<(), String> {
    let clips = library.clips();
    let c = clips.len();
    let total: usize = clips.iter().map(MotionClip::num_frames).sum();
    let j = model.num_joints();
    let mut root_pos = Vec::with_capacity(total * 3);
    let mut root_quat = Vec::with_capacity(total * 4);
    let mut dof_pos = Vec::with_capacity(total * j);
    for clip in clips {
        let f = clip.frames();
        for i in 0..clip.num_frames() {
            root_pos.extend(f.root_positions[i].to_array());
            root_quat.extend(f.root_rotations[i].to_array());
            dof_pos.extend(&f.joint_positions[i]);
        }
    }
    let fit = |get: fn(&FitReport) -> f64| clips.iter().map(|c| c.fit.as_ref().map_or(f64::NAN, get)).collect();
    let arrays: Vec<(&str, NpyArray)> = vec![
        (
            "format_version",
            NpyArray::new(vec![1], NpyData::Int(vec![FORMAT_VERSION])),
        ),
        (
            "joint_names",
            NpyArray::new(
                vec![j],
                NpyData::Str(model.joints.iter().map(|j| j.name.clone()).collect()),
            ),
        ),
        (
            "clip_names",
            NpyArray::new(vec![c], NpyData::Str(clips.iter().map(|c| c.name.clone()).collect())),
        ),
        (
            "clip_fps",
            NpyArray::new(vec![c], NpyData::Float(clips.iter().map(|c| c.fps).collect())),
        ),
        (
            "clip_num_frames",
            NpyArray::new(
                vec![c],
                NpyData::Int(clips.iter().map(|c| c.num_frames() as i64).collect()),
            ),
        ),
        (
            "clip_looping",
            NpyArray::new(vec![c], NpyData::Bool(clips.iter().map(|c| c.looping).collect())),
        ),
        (
            "clip_weights",
            NpyArray::new(vec![c], NpyData::Float(clips.iter().map(|c| c.weight).collect())),
        ),
        (
            "fit_mean_error_mm",
            NpyArray::new(vec![c], NpyData::Float(fit(|f| f.mean_error_mm))),
        ),
        (
            "fit_max_error_mm",
            NpyArray::new(vec![c], NpyData::Float(fit(|f| f.max_error_mm))),
        ),
        (
            "fit_clamped_frames",
            NpyArray::new(
                vec![c],
                NpyData::Int(
                    clips
                        .iter()
                        .map(|c| c.fit.map_or(-1, |f| f.clamped_frames as i64))
                        .collect(),
                ),
            ),
        ),
        ("root_pos", NpyArray::new(vec![total, 3], NpyData::Float(root_pos))),
        (
            "root_quat_xyzw",
            NpyArray::new(vec![total, 4], NpyData::Float(root_quat)),
        ),
        ("dof_pos", NpyArray::new(vec![total, j], NpyData::Float(dof_pos))),
    ];
    let mut zip = zip::ZipWriter::new(writer);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(true);
    for (key, array) in arrays {
        zip.start_file(format!("{key}.npy"), options)
            .map_err(|e| e.to_string())?;
        zip.write_all(&array.to_bytes()).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// The arrays of an npz, by key (file name without `.npy`).
struct Members {
    file: String,
    arrays: HashMap<String, NpyArray>,
}

impl Members {
    fn take(&mut self, key: &str, shape: &[Option<usize>], kind: &str) -> Result<NpyArray, MotionError> {
        let array = self
            .arrays
            .remove(key)
            .ok_or_else(|| MotionError::format(&self.file, format!("missing array '{key}'")))?;
        let shape_ok = array.shape.len() == shape.len()
            && array
                .shape
                .iter()
                .zip(shape)
                .all(|(have, want)| want.is_none_or(|w| *have == w));
        if !shape_ok {
            let want: Vec<String> = shape.iter().map(|d| d.map_or("*".into(), |d| d.to_string())).collect();
            return Err(MotionError::format(
                &self.file,
                format!(
                    "array '{key}' has shape {:?}, expected ({})",
                    array.shape,
                    want.join(", ")
                ),
            ));
        }
        if array.data.kind() != kind {
            return Err(MotionError::format(
                &self.file,
                format!("array '{key}' holds {} values, expected {kind}", array.data.kind()),
            ));
        }
        Ok(array)
    }

    fn floats(&mut self, key: &str, shape: &[Option<usize>]) -> Result<Vec<f64>, MotionError> {
        match self.take(key, shape, "float")?.data {
            NpyData::Float(v) => Ok(v),
            _ => unreachable!("kind checked"),
        }
    }

    fn ints(&mut self, key: &str, shape: &[Option<usize>]) -> Result<Vec<i64>, MotionError> {
        match self.take(key, shape, "integer")?.data {
            NpyData::Int(v) => Ok(v),
            _ => unreachable!("kind checked"),
        }
    }

    fn strings(&mut self, key: &str, shape: &[Option<usize>]) -> Result<Vec<String>, MotionError> {
        match self.take(key, shape, "string")?.data {
            NpyData::Str(v) => Ok(v),
            _ => unreachable!("kind checked"),
        }
    }

    fn bools(&mut self, key: &str, shape: &[Option<usize>]) -> Result<Vec<bool>, MotionError> {
        match self.take(key, shape, "bool")?.data {
            NpyData::Bool(v) => Ok(v),
            _ => unreachable!("kind checked"),
        }
    }
}

fn read_members(bytes: &[u8], file: &str) -> Result<Members, MotionError> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| MotionError::format(file, format!("not an npz (zip) file: {e}")))?;
    let mut arrays = HashMap::new();
    for i in 0..archive.len() {
        let mut member = archive
            .by_index(i)
            .map_err(|e| MotionError::format(file, format!("zip member {i}: {e}")))?;
        let name = member.name().to_string();
        let Some(key) = name.strip_suffix(".npy") else { continue };
        // The declared size is untrusted; a stored member cannot exceed the archive.
        let mut data = Vec::with_capacity(member.size().min(bytes.len() as u64) as usize);
        member
            .read_to_end(&mut data)
            .map_err(|e| MotionError::format(file, format!("array '{key}': {e}")))?;
        let array =
            NpyArray::from_bytes(&data).map_err(|e| MotionError::format(file, format!("array '{key}': {e}")))?;
        arrays.insert(key.to_string(), array);
    }
    Ok(Members {
        file: file.to_string(),
        arrays,
    })
}

/// Reads and validates a library from the bytes of an `.npz` file; `file` names it in errors.
pub fn read_library_bytes(bytes: &[u8], model: &RobotModel, file: &str) -> Result<MotionLibrary, MotionError> {
    let mut m = read_members(bytes, file)?;
    let err = |message: String| MotionError::format(file, message);
    let version = m.ints("format_version", &[Some(1)])?[0];
    if version != FORMAT_VERSION {
        return Err(err(format!(
            "format_version {version} is not supported (this build reads {FORMAT_VERSION})"
        )));
    }
    let j = model.num_joints();
    let joint_names = m.strings("joint_names", &[Some(j)])?;
    for (index, (have, joint)) in joint_names.iter().zip(&model.joints).enumerate() {
        if *have != joint.name {
            return Err(err(format!(
                "joint_names[{index}] is '{have}', the robot's joint {index} is '{}'",
                joint.name
            )));
        }
    }
    let names = m.strings("clip_names", &[None])?;
    let c = Some(names.len());
    let fps = m.floats("clip_fps", &[c])?;
    let counts = m.ints("clip_num_frames", &[c])?;
    let looping = m.bools("clip_looping", &[c])?;
    let weights = m.floats("clip_weights", &[c])?;
    let fit_mean = m.floats("fit_mean_error_mm", &[c])?;
    let fit_max = m.floats("fit_max_error_mm", &[c])?;
    let fit_clamped = m.ints("fit_clamped_frames", &[c])?;
    if let Some(bad) = counts.iter().position(|&n| n <= 0) {
        return Err(err(format!(
            "clip_num_frames[{bad}] = {} must be positive",
            counts[bad]
        )));
    }
    let total: usize = counts.iter().map(|&n| n as usize).sum();
    let root_pos = m.floats("root_pos", &[Some(total), Some(3)])?;
    let root_quat = m.floats("root_quat_xyzw", &[Some(total), Some(4)])?;
    let dof_pos = m.floats("dof_pos", &[Some(total), Some(j)])?;

    let mut library = MotionLibrary::new();
    let mut start = 0;
    for (index, name) in names.iter().enumerate() {
        let n = counts[index] as usize;
        let frames = ClipFrames {
            root_positions: (start..start + n)
                .map(|i| DVec3::from_slice(&root_pos[3 * i..3 * i + 3]))
                .collect(),
            root_rotations: (start..start + n)
                .map(|i| DQuat::from_slice(&root_quat[4 * i..4 * i + 4]))
                .collect(),
            joint_positions: (start..start + n)
                .map(|i| dof_pos[j * i..j * (i + 1)].to_vec())
                .collect(),
        };
        start += n;
        let in_file = |e: MotionError| err(format!("clip {index}: {e}"));
        let mut clip = MotionClip::new(model, name.clone(), fps[index], looping[index], frames).map_err(in_file)?;
        clip.weight = weights[index];
        clip.fit = (!fit_mean[index].is_nan()).then(|| FitReport {
            mean_error_mm: fit_mean[index],
            max_error_mm: fit_max[index],
            clamped_frames: fit_clamped[index].max(0) as usize,
        });
        library.push(clip).map_err(in_file)?;
    }
    Ok(library)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::builtin;

    fn to_bytes(model: &RobotModel, library: &MotionLibrary) -> Vec<u8> {
        let mut cursor = std::io::Cursor::new(Vec::new());
        write_library_to(&mut cursor, model, library).unwrap();
        cursor.into_inner()
    }

    #[test]
    fn write_then_read_returns_the_same_library() {
        let model = RobotModel::h1();
        let mut library = builtin::library();
        let mut clip = library.clips()[1].clone();
        clip.name = "fitted".into();
        clip.weight = 2.5;
        clip.fit = Some(FitReport {
            mean_error_mm: 12.0,
            max_error_mm: 40.0,
            clamped_frames: 3,
        });
        library.push(clip).unwrap();
        let back = read_library_bytes(&to_bytes(&model, &library), &model, "lib.npz").unwrap();
        assert_eq!(back.len(), library.len());
        for (a, b) in library.clips().iter().zip(back.clips()) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.fps, b.fps);
            assert_eq!(a.looping, b.looping);
            assert_eq!(a.weight, b.weight);
            assert_eq!(a.fit, b.fit);
            assert_eq!(a.frames(), b.frames());
            assert_eq!(a.sample(0.37), b.sample(0.37));
        }
    }

    fn rewrite(bytes: &[u8], key: &str, replacement: Option<NpyArray>) -> Vec<u8> {
        let mut members = read_members(bytes, "x").unwrap().arrays;
        match replacement {
            Some(a) => members.insert(key.to_string(), a),
            None => members.remove(key),
        };
        let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        for (k, a) in members {
            zip.start_file(format!("{k}.npy"), zip::write::SimpleFileOptions::default())
                .unwrap();
            zip.write_all(&a.to_bytes()).unwrap();
        }
        zip.finish().unwrap().into_inner()
    }

    #[test]
    fn malformed_files_name_the_file_and_the_array() {
        let model = RobotModel::h1();
        let mut library = MotionLibrary::new();
        library.push(builtin::library().clips()[0].clone()).unwrap();
        let good = to_bytes(&model, &library);
        let frames = library.clips()[0].num_frames();
        let cases = [
            (rewrite(&good, "dof_pos", None), "missing array 'dof_pos'"),
            (
                rewrite(
                    &good,
                    "root_pos",
                    Some(NpyArray::new(vec![frames, 2], NpyData::Float(vec![0.0; frames * 2]))),
                ),
                "array 'root_pos' has shape",
            ),
            (
                rewrite(
                    &good,
                    "clip_fps",
                    Some(NpyArray::new(vec![1], NpyData::Str(vec!["30".into()]))),
                ),
                "array 'clip_fps' holds string values",
            ),
            (
                rewrite(
                    &good,
                    "root_pos",
                    Some(NpyArray::new(
                        vec![frames, 3],
                        NpyData::Float(vec![f64::NAN; frames * 3]),
                    )),
                ),
                "root position is not finite",
            ),
            (good[..good.len() / 2].to_vec(), "not an npz"),
            (b"".to_vec(), "not an npz"),
        ];
        for (bytes, expected) in cases {
            let err = read_library_bytes(&bytes, &model, "lib.npz").unwrap_err().to_string();
            assert!(err.starts_with("lib.npz: "), "{err}");
            assert!(err.contains(expected), "{err} (expected '{expected}')");
        }
    }

    #[test]
    fn deflated_members_are_read() {
        let model = RobotModel::h1();
        let mut library = MotionLibrary::new();
        library.push(builtin::library().clips()[0].clone()).unwrap();
        let members = read_members(&to_bytes(&model, &library), "x").unwrap().arrays;
        let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        let deflate = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        for (k, a) in members {
            zip.start_file(format!("{k}.npy"), deflate).unwrap();
            zip.write_all(&a.to_bytes()).unwrap();
        }
        let bytes = zip.finish().unwrap().into_inner();
        let back = read_library_bytes(&bytes, &model, "c.npz").unwrap();
        assert_eq!(back.clips()[0].frames(), library.clips()[0].frames());
    }
}
