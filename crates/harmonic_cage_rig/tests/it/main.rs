//! The integration tests of `harmonic_cage_rig`, one module per area, in one test binary (one link instead of one per file).

mod attachments;
mod clips;
mod common;
mod edit;
mod files;
mod hostile;
mod layered_example;
mod parts;
mod rigging;
mod sprite;
mod sprite_cover;
mod trace;
