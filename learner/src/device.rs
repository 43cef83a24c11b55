//! Where the learner's tensors live.

use tch::Device;

pub use crate::config::DeviceChoice;

use crate::error::LearnerError;

/// Where a run config's device choice puts the tensors on this machine.
pub trait ResolveDevice {
    /// Resolves the choice against the machine.
    fn resolve(self) -> Result<Device, LearnerError>;
}

impl ResolveDevice for DeviceChoice {
    fn resolve(self) -> Result<Device, LearnerError> {
        match self {
            DeviceChoice::Cpu => Ok(Device::Cpu),
            DeviceChoice::Auto => Ok(Device::cuda_if_available()),
            DeviceChoice::Cuda if tch::Cuda::is_available() => Ok(Device::Cuda(0)),
            DeviceChoice::Cuda => Err(LearnerError::CudaUnavailable),
        }
    }
}
