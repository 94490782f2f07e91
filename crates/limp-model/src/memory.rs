//! Memory reuse across training steps.
//!
//! A faust-sized step touches gigabytes of fresh memory; without reuse about a third of it went
//! to the kernel clearing new pages (measured with `perf`). dfdx's allocation cache reuses its
//! own buffers, but it has no size limit and adopts every buffer handed to it with
//! `tensor_from_vec`, so host-built tensors would pile up in it forever. Hence:
//! - [`tensor_from_host`] builds a tensor in a dfdx-allocated buffer (reused from the cache when
//!   it is on) and copies host data in, so the cache gives back as much as it takes;
//! - [`HostBuffer`] is a host scratch buffer from a small pool of this crate, for the fused
//!   kernels' copies of their inputs and outputs.

use std::collections::BTreeMap;
use std::sync::Mutex;

use dfdx::prelude::{Device, Shape, Tensor};

/// A tensor of `shape` holding `values` (row-major), allocated by the device.
pub fn tensor_from_host<S: Shape, D: Device<f32>>(
    device: &D,
    values: &[f32],
    shape: S,
) -> Tensor<S, f32, D> {
    let mut tensor = device.zeros_like(&shape);
    tensor.copy_from(values);
    tensor
}

/// Buffers shorter than this are not pooled (the allocator handles them without page faults).
const SMALLEST_POOLED: usize = 1 << 14;
/// At most this many idle buffers of one length are kept (a step needs a handful of each).
const MOST_POOLED_PER_LENGTH: usize = 16;

static POOL: Mutex<BTreeMap<usize, Vec<Vec<f32>>>> = Mutex::new(BTreeMap::new());

fn pool() -> std::sync::MutexGuard<'static, BTreeMap<usize, Vec<Vec<f32>>>> {
    // A panic while holding the lock cannot leave the map inconsistent (push/pop only).
    POOL.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A host f32 buffer of fixed length, reused through a pool when dropped. Its initial contents
/// are unspecified (zeros or old values): callers overwrite every element.
#[derive(Debug)]
pub struct HostBuffer {
    values: Vec<f32>,
}

impl HostBuffer {
    /// A buffer of `length` values.
    pub fn new(length: usize) -> Self {
        let reused = if length >= SMALLEST_POOLED {
            pool().get_mut(&length).and_then(Vec::pop)
        } else {
            None
        };
        Self { values: reused.unwrap_or_else(|| vec![0.0; length]) }
    }

    /// Drops every idle pooled buffer (the pool otherwise keeps one step's worth).
    pub fn release_pool() {
        pool().clear();
    }
}

impl std::ops::Deref for HostBuffer {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.values
    }
}

impl std::ops::DerefMut for HostBuffer {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.values
    }
}

impl Drop for HostBuffer {
    fn drop(&mut self) {
        let length = self.values.len();
        if length >= SMALLEST_POOLED {
            let mut pool = pool();
            let idle = pool.entry(length).or_default();
            if idle.len() < MOST_POOLED_PER_LENGTH {
                idle.push(std::mem::take(&mut self.values));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dfdx::prelude::*;

    #[test]
    fn pooled_buffers_have_the_requested_length() {
        for length in [3, SMALLEST_POOLED, SMALLEST_POOLED + 7] {
            let mut buffer = HostBuffer::new(length);
            buffer.fill(2.0);
            drop(buffer);
            let again = HostBuffer::new(length);
            assert_eq!(again.len(), length);
        }
    }

    #[test]
    fn reused_cache_buffers_hold_the_new_values() {
        // With the cache on, each tensor reuses the previous one's allocation; it must hold its
        // own values, not the previous ones.
        let device = Cpu::default();
        device.enable_cache();
        for round in 0..5 {
            let values: Vec<f32> = (0..1000).map(|i| (i * (round + 1)) as f32).collect();
            let tensor = tensor_from_host(&device, &values, (1000usize,));
            assert_eq!(tensor.as_vec(), values);
        }
    }
}
