//! The integration tests of `bevy_harmonic_cage`, one module per area, in one test binary (one link instead of one per file).

mod animation;
mod attachments;
mod broken_files;
mod clips;
mod common;
mod constrained;
mod files;
mod handles;
mod ik;
mod images;
mod layout;
mod loading;
mod parts;
mod paths;
mod reflection;
mod rigs;
mod runtime;
mod sockets;
mod springs;
mod sprites_and_baked;
mod stages;
