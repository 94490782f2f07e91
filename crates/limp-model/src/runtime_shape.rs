//! The one dfdx-version-specific workaround: `TensorOptions` for a runtime (non-const) shape.
//!
//! dfdx 0.13.0's `TensorOptions` is `#[non_exhaustive]` and all its constructors require
//! `S: ConstShape`, so a `TensorCollection` whose tensors have `usize` dimensions cannot name its
//! options with public constructors. All three fields (`do_gradient_update`, `reset`, `shape`)
//! are `pub`, so this module writes them one by one into uninitialized memory and then assumes
//! it initialized. That is sound exactly when those three are all the fields, which holds for
//! dfdx `=0.13.0` (pinned in the workspace) and is checked by the size test below.
//!
//! The `shape` field is only read by dfdx's `BuildModule`, which this crate never uses: modules
//! are built by their constructors with real sizes (BuildModule would build 0-sized tensors).

use std::mem::MaybeUninit;
use std::ptr::addr_of_mut;

use dfdx::nn::tensor_collection::TensorOptions;
use dfdx::prelude::{Device, Dtype, Shape, Tensor};

/// Resets a tensor in place; the function type dfdx stores in `TensorOptions`.
pub(crate) type ResetFn<S, E, D> =
    fn(&mut Tensor<S, E, D>) -> Result<(), <D as dfdx::tensor::HasErr>::Err>;

/// Builds `TensorOptions` for a tensor of any shape.
pub(crate) fn tensor_options<S: Shape, E: Dtype, D: Device<E>>(
    shape: S,
    do_gradient_update: bool,
    reset: ResetFn<S, E, D>,
) -> TensorOptions<S, E, D> {
    let mut options = MaybeUninit::<TensorOptions<S, E, D>>::uninit();
    let pointer = options.as_mut_ptr();
    // SAFETY: in dfdx 0.13.0 `TensorOptions` has exactly the three public fields written here
    // (see the size test), so after the three writes every byte that is part of a field is
    // initialized; `addr_of_mut!` never creates a reference to uninitialized memory.
    unsafe {
        addr_of_mut!((*pointer).do_gradient_update).write(do_gradient_update);
        addr_of_mut!((*pointer).reset).write(reset);
        addr_of_mut!((*pointer).shape).write(shape);
        options.assume_init()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dfdx::prelude::*;

    #[test]
    fn options_hold_what_was_written() {
        let options = tensor_options::<(usize, usize), f32, Cpu>((3, 4), false, |tensor| {
            tensor.try_fill_with_ones()
        });
        assert!(!options.do_gradient_update);
        assert_eq!(options.shape, (3, 4));
        let device = Cpu::default();
        let mut tensor = device.zeros_like(&(2usize, 2usize));
        (options.reset)(&mut tensor).unwrap();
        assert_eq!(tensor.as_vec(), vec![1.0; 4]);
    }

    #[test]
    fn options_have_no_hidden_fields() {
        // If a dfdx release added a field, the struct would grow past the three known fields.
        type Known = (bool, ResetFn<(usize, usize), f32, Cpu>, (usize, usize));
        assert_eq!(
            std::mem::size_of::<TensorOptions<(usize, usize), f32, Cpu>>(),
            std::mem::size_of::<Known>()
        );
        type KnownVector = (bool, ResetFn<(usize,), f32, Cpu>, (usize,));
        assert_eq!(
            std::mem::size_of::<TensorOptions<(usize,), f32, Cpu>>(),
            std::mem::size_of::<KnownVector>()
        );
    }
}
