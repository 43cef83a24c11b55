//! Small writers that put f64 geometry into f32 observation buffers.

use crate::math::DVec3;

/// Writes `v` into `out[..3]`.
pub(crate) fn put_vec3(out: &mut [f32], v: DVec3) {
    out[0] = v.x as f32;
    out[1] = v.y as f32;
    out[2] = v.z as f32;
}

/// A cursor that fills a buffer slice by slice.
pub(crate) struct Cursor<'a> {
    out: &'a mut [f32],
    at: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(out: &'a mut [f32]) -> Cursor<'a> {
        Cursor { out, at: 0 }
    }

    /// The next `len` entries.
    pub(crate) fn take(&mut self, len: usize) -> &mut [f32] {
        let s = &mut self.out[self.at..self.at + len];
        self.at += len;
        s
    }

    pub(crate) fn vec3(&mut self, v: DVec3) {
        put_vec3(self.take(3), v);
    }

    /// The next `values.len()` entries.
    pub(crate) fn put(&mut self, values: &[f64]) {
        for (dst, v) in self.take(values.len()).iter_mut().zip(values) {
            *dst = *v as f32;
        }
    }

    pub(crate) fn position(&self) -> usize {
        self.at
    }
}
