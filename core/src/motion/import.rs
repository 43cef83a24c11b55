//! One entry point from a motion file on disk to a robot clip: H1 CSV files are read as they are, BVH
//! and DeepMimic files are retargeted.

use std::path::{Path, PathBuf};

use super::bvh::read_bvh;
use super::csv::{read_csv, CSV_FPS};
use super::deepmimic::{read_deepmimic, DeepMimicCharacter};
use super::{retarget, MotionClip, MotionError, RetargetConfig, SkeletonMapping};
use crate::robot::RobotModel;

/// The kinds of motion file, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceFormat {
    /// `.csv`: the H1 motion CSV convention.
    H1Csv,
    /// `.bvh`
    Bvh,
    /// `.txt` or `.json`: a DeepMimic motion.
    DeepMimic,
}

impl SourceFormat {
    pub fn of(path: &Path) -> Option<SourceFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(SourceFormat::H1Csv),
            "bvh" => Some(SourceFormat::Bvh),
            "txt" | "json" => Some(SourceFormat::DeepMimic),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// The skeleton mapping; `None` picks the built-in mapping whose joints the skeleton has.
    pub mapping: Option<SkeletonMapping>,
    /// The DeepMimic character file; `None` looks for `character_humanoid3d.txt` or `humanoid3d.txt`
    /// beside the motion (and in `../characters/`, DeepMimic's own layout).
    pub character: Option<PathBuf>,
    pub retarget: RetargetConfig,
}

/// Reads `path` and returns the robot clip, named after the file stem.
pub fn import_file(model: &RobotModel, path: &Path, options: &ImportOptions) -> Result<MotionClip, MotionError> {
    let file = path.display().to_string();
    let name = path
        .file_stem()
        .map_or("clip".into(), |s| s.to_string_lossy().into_owned());
    let format = SourceFormat::of(path).ok_or_else(|| {
        MotionError::format(
            &file,
            "unknown motion format (expected .csv, .bvh, or a DeepMimic .txt/.json)",
        )
    })?;
    let motion = match format {
        SourceFormat::H1Csv => return read_csv(path, model, CSV_FPS),
        SourceFormat::Bvh => read_bvh(path)?,
        SourceFormat::DeepMimic => {
            let character_path = match &options.character {
                Some(p) => p.clone(),
                None => find_character(path).ok_or_else(|| {
                    MotionError::format(&file, "no DeepMimic character file beside it; pass one (--character)")
                })?,
            };
            read_deepmimic(path, &DeepMimicCharacter::read(&character_path)?)?
        }
    };
    let mapping = match &options.mapping {
        Some(m) => m.clone(),
        None => SkeletonMapping::detect(&motion.joint_names).ok_or_else(|| MotionError::Retarget {
            file: file.clone(),
            message: format!(
                "no built-in mapping ({}) fits this skeleton; pass a mapping file. Its joints: {}",
                SkeletonMapping::builtin_names().join(", "),
                motion.joint_names.join(", ")
            ),
        })?,
    };
    retarget(model, &motion, &mapping, &options.retarget, &name)
}

fn find_character(motion: &Path) -> Option<PathBuf> {
    let dir = motion.parent().unwrap_or(Path::new("."));
    [
        "character_humanoid3d.txt",
        "humanoid3d.txt",
        "../characters/humanoid3d.txt",
    ]
    .iter()
    .map(|n| dir.join(n))
    .find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_temp(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hover_import_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_skeleton_no_mapping_fits_is_an_error_naming_the_file_and_its_joints() {
        let text = "HIERARCHY\nROOT Pelvis\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition \
                    Zrotation Yrotation Xrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\n\
                    Frame Time: 0.1\n0 0 0 0 0 0\n";
        let path = write_temp("alien.bvh", text);
        let err = import_file(&RobotModel::h1(), &path, &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with(&path.display().to_string()), "{err}");
        assert!(
            err.contains("no built-in mapping") && err.contains("Pelvis, Pelvis_end"),
            "{err}"
        );
    }

    #[test]
    fn unknown_extensions_and_missing_files_are_errors() {
        let model = RobotModel::h1();
        let err = import_file(&model, Path::new("motion.fbx"), &ImportOptions::default()).unwrap_err();
        assert!(
            err.to_string().starts_with("motion.fbx: unknown motion format"),
            "{err}"
        );
        let err = import_file(&model, Path::new("missing.bvh"), &ImportOptions::default()).unwrap_err();
        assert!(err.to_string().contains("missing.bvh"), "{err}");
    }
}
