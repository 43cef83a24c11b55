//! Hints to the processor's caches.

/// Asks the processor to start loading `values` into its caches and returns at once. Where the values
/// are read after a long computation that uses other memory (an environment's physics steps), their
/// loads then overlap it instead of stalling the reader. Only a hint: nothing is read, nothing can fail,
/// and on processors without the instruction it does nothing.
pub fn prefetch<T>(values: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        const LINE: usize = 64;
        let start = values.as_ptr().cast::<i8>();
        for offset in (0..std::mem::size_of_val(values)).step_by(LINE) {
            // SAFETY: a prefetch reads nothing and never faults; the address lies inside `values`.
            unsafe { _mm_prefetch(start.add(offset), _MM_HINT_T0) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = values;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefetching_changes_nothing_and_takes_any_slice() {
        let values: Vec<f64> = (0..1000).map(f64::from).collect();
        prefetch(&values);
        prefetch(&values[999..]);
        prefetch::<f64>(&[]);
        prefetch(&[(); 3]);
        assert_eq!(values, (0..1000).map(f64::from).collect::<Vec<_>>());
    }
}
