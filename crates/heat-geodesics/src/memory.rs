//! Large zeroed buffers that the kernel may back with transparent huge pages.
//!
//! An all-pairs distance matrix is `8 n²` bytes (52 MB at n = 2 562), allocated fresh for every
//! call: the allocator maps new zero pages, and the first write of each 4 KiB page costs a page
//! fault. Advised to use huge pages, the first write of each 2 MiB costs one fault instead of
//! 512. That is only advice: where the kernel has no transparent huge pages (or another OS),
//! the buffer is an ordinary zeroed vector.

/// Size of a transparent huge page on x86-64 and aarch64 Linux.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// A zeroed buffer of `len` values for the incoming gradient `∂L/∂D` of
/// [`HeatState::vjp`](crate::HeatState::vjp): on Linux, a buffer of at least two huge pages is
/// advised to use transparent huge pages (`madvise(MADV_HUGEPAGE)`) before anything is written
/// to it. The all-pairs gradient of a 2 562-vertex mesh is 52 MB, filled once per call: with
/// the advice its first writes cost about 660 page faults instead of 12 800. Elsewhere, an
/// ordinary `vec![0.0; len]`.
pub fn gradient_buffer(len: usize) -> Vec<f64> {
    let values = vec![0.0; len];
    advise_huge_pages(values.as_ptr().cast(), std::mem::size_of_val(&values[..]));
    values
}

/// `len` zeros advised to use huge pages, or `None` where the allocation fails (instead of
/// aborting the process): the all-pairs matrix of a large mesh is the one allocation a caller
/// can size wrongly.
pub(crate) fn try_zeroed_values(len: usize) -> Option<Vec<f64>> {
    if len == 0 {
        return Some(Vec::new());
    }
    let layout = std::alloc::Layout::array::<f64>(len).ok()?;
    // SAFETY: the layout's size is not zero (`len > 0`).
    let start = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<f64>();
    if start.is_null() {
        return None;
    }
    advise_huge_pages(start.cast(), layout.size());
    // SAFETY: `start` comes from the global allocator with the layout of `len` f64 values,
    // all zero bits, which is the f64 0.0; the vector takes ownership of the allocation.
    Some(unsafe { Vec::from_raw_parts(start, len, len) })
}

/// Grows `buffer` to `len` elements equal to `value`, advising huge pages for a new
/// allocation before it is written; `false` (and `buffer` unchanged) where the allocation
/// fails.
pub(crate) fn try_resize_advised<T: Clone>(buffer: &mut Vec<T>, len: usize, value: T) -> bool {
    if len > buffer.capacity() {
        let mut grown: Vec<T> = Vec::new();
        if grown.try_reserve_exact(len).is_err() {
            return false;
        }
        advise_huge_pages(grown.as_ptr().cast(), len * std::mem::size_of::<T>());
        grown.append(buffer);
        *buffer = grown;
    }
    buffer.resize(len, value);
    true
}

/// Advises huge pages for the whole huge pages inside `[start, start + bytes)`, which must be
/// one live allocation, when it spans at least two of them. A no-op off Linux.
#[cfg_attr(not(target_os = "linux"), allow(unused_variables))]
fn advise_huge_pages(start: *const u8, bytes: usize) {
    #[cfg(target_os = "linux")]
    {
        if bytes < 2 * HUGE_PAGE {
            return;
        }
        let start = start as usize;
        let first = start.next_multiple_of(HUGE_PAGE);
        let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
        if end > first {
            // SAFETY: `[first, end)` lies inside the caller's live allocation. MADV_HUGEPAGE
            // changes how the kernel backs those pages, never their contents or validity; where it
            // fails (no transparent huge pages), nothing changes, so the result is ignored.
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resizing_keeps_the_values_and_fills_the_new_ones() {
        let mut buffer = vec![1.5f64; 10];
        assert!(try_resize_advised(&mut buffer, (8 << 20) / 8, 0.0));
        assert_eq!(buffer.len(), (8 << 20) / 8);
        assert!(buffer[..10].iter().all(|&v| v == 1.5) && buffer[10..].iter().all(|&v| v == 0.0));
        assert!(try_resize_advised(&mut buffer, 4, 2.0));
        assert_eq!(buffer, vec![1.5; 4]);
    }

    #[test]
    fn buffers_of_every_size_are_zeroed_and_writable() {
        for len in [0, 1, 1000, (8 << 20) / 8 + 3] {
            assert_eq!(try_zeroed_values(len), Some(vec![0.0; len]));
            let mut values = gradient_buffer(len);
            assert_eq!(values.len(), len);
            assert!(values.iter().all(|&v| v == 0.0));
            values.iter_mut().enumerate().for_each(|(i, v)| *v = i as f64);
            assert!(values.iter().enumerate().all(|(i, &v)| v == i as f64));
        }
    }

    #[test]
    fn allocations_that_cannot_succeed_are_refused_instead_of_aborting() {
        // 4 EiB, more than any address space: no allocator can give it.
        assert_eq!(try_zeroed_values(1 << 59), None);
        let mut buffer = vec![1.0f64; 3];
        assert!(!try_resize_advised(&mut buffer, 1 << 59, 0.0));
        assert_eq!(buffer, vec![1.0; 3]);
    }
}
