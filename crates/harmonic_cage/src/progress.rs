//! A progress handle a solve updates and another thread reads: how a game shows a progress bar
//! while it solves in the background, and how it stops a solve it no longer needs (a file saved
//! again before its last solve finished, a level unloaded).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use crate::error::SolveError;

/// Shared progress of one solve, from 0 to 1, and a flag asking it to stop. Cloning shares both;
/// the fraction only moves forward.
///
/// A solve checks the flag between its stages (labels, assembly, factorisation, look-up of each
/// chunk of mesh vertices) and, in the multigrid solver, before every V-cycle of every block:
/// after [`Progress::cancel`] it returns [`SolveError::Cancelled`] within one such step (a few
/// milliseconds of work on the grids a game uses; the direct solver's factorisation is one call
/// and is not interrupted, nor are the graded solver's triangulation and factorisation, so a
/// graded solve at 256 cells stops within about 10 ms, at 1024 cells within a second).
#[derive(Debug, Clone, Default)]
pub struct Progress(Arc<Shared>);

#[derive(Debug, Default)]
struct Shared {
    /// The fraction done, as the bits of an `f32`.
    done: AtomicU32,
    cancelled: AtomicBool,
}

impl Progress {
    /// A fresh handle at 0, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fraction done, in `[0, 1]`.
    pub fn get(&self) -> f32 {
        f32::from_bits(self.0.done.load(Ordering::Relaxed))
    }

    /// Moves the fraction to `done` (clamped to `[0, 1]`), never backwards.
    pub fn set(&self, done: f32) {
        let done = done.clamp(0.0, 1.0);
        // Non-negative floats order like their bit patterns, so `fetch_max` on the bits works.
        self.0.done.fetch_max(done.to_bits(), Ordering::Relaxed);
    }

    /// Asks the solve holding this handle (or a clone of it) to stop at its next check.
    pub fn cancel(&self) {
        self.0.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether [`Progress::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.cancelled.load(Ordering::Relaxed)
    }

    /// `Err(SolveError::Cancelled)` once cancelled: the check the solvers make between steps.
    pub(crate) fn check(&self) -> Result<(), SolveError> {
        if self.is_cancelled() {
            Err(SolveError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// The share of a whole bind the grid solve takes in [`Progress`] (it moves from 0 to this);
/// binding the mesh's vertices takes the rest.
pub(crate) const SOLVED: f32 = 0.9;
