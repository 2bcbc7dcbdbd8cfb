//! The integration tests of `harmonic_cage_examples`, one module per area, in one test binary (one link instead of one per file).

mod arm;
mod document;
mod editor_input;
mod keyframes;
mod live_rest;
mod screenshots;
