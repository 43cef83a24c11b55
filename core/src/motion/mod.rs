//! Reference motions for the robot: clips and libraries, the npz library file, the H1 CSV convention,
//! human mocap (BVH, DeepMimic) and its retargeting to the robot, and the built-in generated library.

pub mod builtin;
pub mod bvh;
mod clip;
pub mod csv;
pub mod deepmimic;
mod error;
mod gait;
mod human;
pub mod ik;
pub mod import;
mod library;
pub mod mapping;
pub mod npy;
pub mod npz;
mod records;
pub mod retarget;
mod source;

pub use clip::{ClipFrames, FitReport, MotionClip};
pub use error::MotionError;
pub use gait::{gait_summary, GaitSummary};
pub use human::HumanMotion;
pub use import::{import_file, ImportOptions, SourceFormat};
pub use library::MotionLibrary;
pub use mapping::SkeletonMapping;
pub use npz::{read_library, read_library_bytes, write_library};
pub use retarget::{retarget, retarget_detailed, RetargetConfig, Retargeted};
pub use source::MotionSource;
