//! The integration tests of `harmonic_cage_cli`, one module per area, in one test binary (one link instead of one per file).

mod attachments;
mod bench;
mod commands;
mod estimates;
mod guide;
mod hostile;
mod new;
mod parts;
mod render;
