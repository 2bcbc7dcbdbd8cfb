//! A progress handle a solve updates and another thread reads: how a game shows a progress bar
//! while it solves in the background.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// Shared progress of one solve, from 0 to 1. Cloning shares it; it only moves forward.
#[derive(Debug, Clone, Default)]
pub struct Progress(Arc<AtomicU32>);

impl Progress {
    /// A fresh handle at 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fraction done, in `[0, 1]`.
    pub fn get(&self) -> f32 {
        f32::from_bits(self.0.load(Ordering::Relaxed))
    }

    /// Moves the fraction to `done` (clamped to `[0, 1]`), never backwards.
    pub fn set(&self, done: f32) {
        let done = done.clamp(0.0, 1.0);
        // Non-negative floats order like their bit patterns, so `fetch_max` on the bits works.
        self.0.fetch_max(done.to_bits(), Ordering::Relaxed);
    }
}

/// The share of a whole bind the grid solve takes in [`Progress`] (it moves from 0 to this);
/// binding the mesh's vertices takes the rest.
pub(crate) const SOLVED: f32 = 0.9;
