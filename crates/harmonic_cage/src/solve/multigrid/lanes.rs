//! The lane types: four cage vertices solved side by side, each level's vectors holding one
//! value per vertex per unknown.

use crate::coordinates::table::LANES;

/// `f64` lanes: the finest level's solution, residual and right-hand side.
pub(super) type Lanes = [f64; LANES];
/// `f32` lanes: the coarse levels' vectors.
pub(super) type Lanes32 = [f32; LANES];

/// An array of lanes from a function of the lane: one value per cage vertex solved side by side.
#[inline(always)]
pub(super) fn lanes<T>(f: impl FnMut(usize) -> T) -> [T; LANES] {
    std::array::from_fn(f)
}
