//! Dense f32 arrays on the wire: packed little-endian bytes with an explicit shape.

use bytes::Bytes;

use crate::v1::Tensor;

/// A tensor that cannot be built from the given values.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TensorError {
    #[error("tensor {name:?}: shape {shape:?} holds {expected} values, {actual} given")]
    ValueCount {
        name: String,
        shape: Vec<u32>,
        expected: u64,
        actual: usize,
    },
    #[error("tensor {name:?}: shape {shape:?} overflows the element count")]
    ShapeOverflow { name: String, shape: Vec<u32> },
}

/// Packs f32 values as little-endian bytes.
pub fn encode_f32_le(values: &[f32]) -> Bytes {
    let mut bytes = Vec::with_capacity(values.len() * 4);
    for value in values {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    Bytes::from(bytes)
}

/// Number of elements of `shape`, `None` on overflow.
pub fn element_count(shape: &[u32]) -> Option<u64> {
    shape.iter().try_fold(1u64, |count, &dim| count.checked_mul(dim as u64))
}

impl Tensor {
    /// A tensor of `shape` holding `values` (row-major).
    pub fn from_f32(name: impl Into<String>, shape: &[u32], values: &[f32]) -> Result<Self, TensorError> {
        let name = name.into();
        let expected = element_count(shape).ok_or_else(|| TensorError::ShapeOverflow {
            name: name.clone(),
            shape: shape.to_vec(),
        })?;
        if expected != values.len() as u64 {
            return Err(TensorError::ValueCount {
                name,
                shape: shape.to_vec(),
                expected,
                actual: values.len(),
            });
        }
        Ok(Self {
            name,
            shape: shape.to_vec(),
            data: encode_f32_le(values),
        })
    }

    /// The values, decoded from the packed bytes (a trailing partial value is ignored; validation refuses
    /// such tensors before they are read).
    pub fn values(&self) -> impl Iterator<Item = f32> + '_ {
        self.data
            .chunks_exact(4)
            .map(|bytes| f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    }

    /// The values as a vector.
    pub fn to_f32_vec(&self) -> Vec<f32> {
        self.values().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_round_trip_is_exact_and_little_endian() {
        let values = [1.0f32, -0.5, f32::MIN_POSITIVE, 3.25e7, 0.0, -0.0];
        let tensor = Tensor::from_f32("x", &[2, 3], &values).unwrap();
        assert_eq!(&tensor.data[..4], &1.0f32.to_le_bytes());
        let decoded = tensor.to_f32_vec();
        assert_eq!(
            decoded.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            values.map(f32::to_bits).to_vec()
        );
    }

    #[test]
    fn wrong_value_count_is_refused() {
        let error = Tensor::from_f32("x", &[2, 3], &[0.0; 5]).unwrap_err();
        assert_eq!(
            error,
            TensorError::ValueCount {
                name: "x".into(),
                shape: vec![2, 3],
                expected: 6,
                actual: 5
            }
        );
    }
}
