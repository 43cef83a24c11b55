//! Where the learner's tensors live.

use serde::{Deserialize, Serialize};
use tch::Device;

use crate::error::LearnerError;

/// Device choice of a run config: `auto` uses CUDA when libtorch sees a device, else the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeviceChoice {
    /// CUDA device 0 when available, else CPU.
    #[default]
    Auto,
    /// Always the CPU.
    Cpu,
    /// CUDA device 0; an error when none is available.
    Cuda,
}

impl DeviceChoice {
    /// Resolves the choice against the machine.
    pub fn resolve(self) -> Result<Device, LearnerError> {
        match self {
            DeviceChoice::Cpu => Ok(Device::Cpu),
            DeviceChoice::Auto => Ok(Device::cuda_if_available()),
            DeviceChoice::Cuda if tch::Cuda::is_available() => Ok(Device::Cuda(0)),
            DeviceChoice::Cuda => Err(LearnerError::CudaUnavailable),
        }
    }
}
