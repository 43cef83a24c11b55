//! Conversions between Rust vectors and tensors.

use tch::{Device, Kind, Tensor};

use crate::error::LearnerError;

/// A `[rows, cols]` f32 tensor on `device` from a row-major slice.
pub fn matrix(values: &[f32], rows: usize, cols: usize, device: Device) -> Result<Tensor, LearnerError> {
    Ok(Tensor::from_slice(values)
        .f_reshape([rows as i64, cols as i64])?
        .f_to_device(device)?)
}

/// A `[len]` f32 tensor on `device`.
pub fn vector(values: &[f32], device: Device) -> Result<Tensor, LearnerError> {
    Ok(Tensor::from_slice(values).f_to_device(device)?)
}

/// The elements of any tensor as a flat f32 vector (copied to the CPU).
pub fn to_f32_vec(tensor: &Tensor) -> Result<Vec<f32>, LearnerError> {
    let flat = tensor
        .f_to_device(Device::Cpu)?
        .f_to_kind(Kind::Float)?
        .f_contiguous()?
        .f_reshape([-1])?;
    Ok(Vec::<f32>::try_from(&flat)?)
}

/// The value of a one-element tensor.
pub fn scalar(tensor: &Tensor) -> Result<f64, LearnerError> {
    Ok(tensor.f_double_value(&[])?)
}
