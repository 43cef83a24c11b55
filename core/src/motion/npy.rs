//! NumPy `.npy` arrays (format versions 1–3), the members of an `.npz` file.
//!
//! Only what motion files need: little-endian `f8`/`f4`/`i8`/`i4`, booleans, `u1` and fixed-width
//! unicode strings (`<U n`), C order. Written arrays are version 1.0 with 64-byte aligned headers, so
//! `numpy.load` reads them without `allow_pickle`.

/// The element data of an array, widened to one Rust type per kind.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    Float(Vec<f64>),
    Int(Vec<i64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
}

impl NpyData {
    pub fn kind(&self) -> &'static str {
        match self {
            NpyData::Float(_) => "float",
            NpyData::Int(_) => "integer",
            NpyData::Bool(_) => "bool",
            NpyData::Str(_) => "string",
        }
    }

    fn len(&self) -> usize {
        match self {
            NpyData::Float(v) => v.len(),
            NpyData::Int(v) => v.len(),
            NpyData::Bool(v) => v.len(),
            NpyData::Str(v) => v.len(),
        }
    }
}

/// An n-dimensional array in C order.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    pub shape: Vec<usize>,
    pub data: NpyData,
}

const MAGIC: &[u8] = b"\x93NUMPY";

impl NpyArray {
    pub fn new(shape: Vec<usize>, data: NpyData) -> NpyArray {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len(), "shape and data disagree");
        NpyArray { shape, data }
    }

    /// Serialises the array as a version 1.0 `.npy` file.
    pub fn to_bytes(&self) -> Vec<u8> {
        let (descr, width) = match &self.data {
            NpyData::Float(_) => ("<f8".to_string(), 8),
            NpyData::Int(_) => ("<i8".to_string(), 8),
            NpyData::Bool(_) => ("|b1".to_string(), 1),
            NpyData::Str(v) => {
                let n = v.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(1);
                (format!("<U{n}"), 4 * n)
            }
        };
        let shape = match self.shape.len() {
            1 => format!("({},)", self.shape[0]),
            _ => format!(
                "({})",
                self.shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")
            ),
        };
        let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        let unpadded = MAGIC.len() + 2 + 2 + header.len() + 1;
        header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + width * self.data.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        match &self.data {
            NpyData::Float(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            NpyData::Int(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            NpyData::Bool(v) => out.extend(v.iter().map(|&b| b as u8)),
            NpyData::Str(v) => {
                let n = width / 4;
                for s in v {
                    let mut count = 0;
                    for c in s.chars() {
                        out.extend_from_slice(&(c as u32).to_le_bytes());
                        count += 1;
                    }
                    out.extend(std::iter::repeat_n(0u8, 4 * (n - count)));
                }
            }
        }
        out
    }

    /// Parses a `.npy` file; the error message says what is wrong (the caller adds the file and key).
    pub fn from_bytes(bytes: &[u8]) -> Result<NpyArray, String> {
        if bytes.len() < 10 || &bytes[..6] != MAGIC {
            return Err("not an .npy array (bad magic)".into());
        }
        let (header_len, header_start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 => {
                if bytes.len() < 12 {
                    return Err("truncated .npy header".into());
                }
                (
                    u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                    12,
                )
            }
            v => return Err(format!("unsupported .npy format version {v}")),
        };
        let body_start = header_start + header_len;
        let header = bytes.get(header_start..body_start).ok_or("truncated .npy header")?;
        let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
        let descr = header_value(header, "descr").ok_or("the .npy header has no 'descr'")?;
        let descr = descr.trim_matches(|c| c == '\'' || c == '"');
        let fortran = header_value(header, "fortran_order").ok_or("the .npy header has no 'fortran_order'")?;
        let shape = parse_shape(header_value(header, "shape").ok_or("the .npy header has no 'shape'")?)?;
        let count = shape
            .iter()
            .try_fold(1usize, |n, &d| n.checked_mul(d))
            .ok_or_else(|| format!("shape {shape:?} is too large"))?;
        if fortran.trim() == "True" && shape.len() > 1 {
            return Err("Fortran-order arrays are not supported; save with C order".into());
        }
        let body = &bytes[body_start..];
        let need = |width: usize| -> Result<&[u8], String> {
            count
                .checked_mul(width)
                .and_then(|n| body.get(..n))
                .ok_or_else(|| format!("data is truncated: {} bytes for shape {shape:?} of {descr}", body.len()))
        };
        let data = match descr {
            "<f8" => NpyData::Float(
                need(8)?
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect(),
            ),
            "<f4" => NpyData::Float(
                need(4)?
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
                    .collect(),
            ),
            "<i8" => NpyData::Int(
                need(8)?
                    .chunks_exact(8)
                    .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect(),
            ),
            "<i4" => NpyData::Int(
                need(4)?
                    .chunks_exact(4)
                    .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")) as i64)
                    .collect(),
            ),
            "|b1" | "|u1" => NpyData::Bool(need(1)?.iter().map(|&b| b != 0).collect()),
            d if d.starts_with("<U") => {
                let n: usize = d[2..].parse().map_err(|_| format!("bad string dtype '{d}'"))?;
                let strings = need(4 * n)?
                    .chunks_exact(4 * n.max(1))
                    .map(|c| {
                        c.chunks_exact(4)
                            .map(|u| u32::from_le_bytes(u.try_into().expect("4 bytes")))
                            .take_while(|&u| u != 0)
                            .map(|u| char::from_u32(u).ok_or_else(|| format!("invalid character {u:#x}")))
                            .collect::<Result<String, String>>()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                NpyData::Str(if n == 0 { vec![String::new(); count] } else { strings })
            }
            d => {
                return Err(format!(
                    "unsupported dtype '{d}' (use float64, float32, int64, int32, bool or str)"
                ))
            }
        };
        Ok(NpyArray { shape, data })
    }
}

/// The text after `'key':` up to the next top-level comma of the header dict.
fn header_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let start = header.find(&format!("'{key}'"))? + key.len() + 2;
    let rest = header[start..].trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0;
    for (i, c) in rest.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return Some(&rest[..=i]);
                }
            }
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

fn parse_shape(text: &str) -> Result<Vec<usize>, String> {
    let inner = text
        .trim()
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(|| format!("bad shape '{text}'"))?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| format!("bad shape '{text}'")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_survives_a_round_trip() {
        let arrays = [
            NpyArray::new(vec![2, 3], NpyData::Float(vec![1.0, -2.5, 3.0, f64::MAX, 0.0, 1e-300])),
            NpyArray::new(vec![3], NpyData::Int(vec![-1, 0, i64::MAX])),
            NpyArray::new(vec![2], NpyData::Bool(vec![true, false])),
            NpyArray::new(vec![2], NpyData::Str(vec!["walk".into(), "ünïcode".into()])),
            NpyArray::new(vec![0, 19], NpyData::Float(vec![])),
        ];
        for a in arrays {
            let bytes = a.to_bytes();
            // numpy requires the data to start on a 64-byte boundary for version 1.0 files.
            let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
            assert_eq!((10 + header_len) % 64, 0);
            assert_eq!(NpyArray::from_bytes(&bytes).unwrap(), a);
        }
    }

    #[test]
    fn reads_float32_and_int32() {
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }\n";
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        bytes.extend_from_slice(&1.5f32.to_le_bytes());
        bytes.extend_from_slice(&(-2.0f32).to_le_bytes());
        let a = NpyArray::from_bytes(&bytes).unwrap();
        assert_eq!(a.data, NpyData::Float(vec![1.5, -2.0]));
    }

    #[test]
    fn truncated_and_foreign_arrays_are_errors() {
        let a = NpyArray::new(vec![4], NpyData::Float(vec![1.0; 4])).to_bytes();
        let err = NpyArray::from_bytes(&a[..a.len() - 3]).unwrap_err();
        assert!(err.contains("truncated"), "{err}");
        assert!(NpyArray::from_bytes(b"PK\x03\x04").unwrap_err().contains("magic"));
        let mut c = b"\x93NUMPY\x01\x00".to_vec();
        let header = "{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }\n";
        c.extend_from_slice(&(header.len() as u16).to_le_bytes());
        c.extend_from_slice(header.as_bytes());
        assert!(NpyArray::from_bytes(&c).unwrap_err().contains("unsupported dtype"));
        let mut huge = b"\x93NUMPY\x01\x00".to_vec();
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 16), }\n";
        huge.extend_from_slice(&(header.len() as u16).to_le_bytes());
        huge.extend_from_slice(header.as_bytes());
        assert!(NpyArray::from_bytes(&huge).unwrap_err().contains("too large"));
    }
}
