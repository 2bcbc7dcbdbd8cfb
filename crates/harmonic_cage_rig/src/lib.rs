//! # harmonic_cage_rig
//!
//! The `.cage.ron` rig file, with no Bevy dependency, so the game plugin and the command-line tool
//! read files the same way and report the same errors.
//!
//! A file holds a rest cage, the mesh it deforms (explicit triangles, or a sprite image tessellated
//! inside the cage), solver settings, the policy for mesh vertices outside the cage, and named clips
//! of keyframed cage poses:
//!
//! ```ron
//! (
//!     cage: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)],
//!     mesh: (
//!         positions: [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)],
//!         triangles: [(0, 1, 2), (0, 2, 3)],
//!         uvs: [(0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)],
//!     ),
//!     // or, instead of `mesh`, a sprite tessellated inside the cage:
//!     // sprite: (image: "hero.png", size: (2.0, 3.0), spacing: 0.05),
//!     solver: (method: Harmonic, cells: 128, tolerance: 1e-10), // grid_solver: Auto by default
//!     outside: Error,
//!     clips: {
//!         "wave": (looping: true, keys: [
//!             (time: 0.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]),
//!             (time: 1.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.3, 1.2), (-1.0, 1.0)]),
//!         ]),
//!     },
//! )
//! ```
//!
//! [`parse`] reads the text into a [`CageFile`]; [`Rig::from_file`] validates it into a [`Rig`]
//! (or [`Rig::load`] does both from disk). Every failure is a [`CageFileError`] naming the file,
//! the line and column where RON reports one, and the vertex, edge, triangle, clip or key at fault.
//! Baked weights live next to the file ([`baked_path`]) and are used only when their key matches
//! ([`Rig::read_baked`]).
//!
//! ```
//! let text = r#"(
//!     cage: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)],
//!     mesh: (positions: [(0.5, 0.5), (1.5, 0.5), (1.0, 1.5)], triangles: [(0, 1, 2)]),
//!     solver: (method: MeanValue),
//! )"#;
//! let file = harmonic_cage_rig::parse("doc.cage.ron", text)?;
//! let rig = harmonic_cage_rig::Rig::from_file("doc.cage.ron", file, None)?;
//! let binding = rig.bind()?;
//! let moved = binding.deform(&rig.rest_pose())?;
//! assert!(moved[2].distance(rig.positions[2]) < 1e-5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod clip;
mod file;
mod rig;
mod sprite;

pub use clip::Clip;
pub use file::{CageFile, ClipSpec, KeySpec, MeshSpec, SolverSpec, SpriteSpec};
pub use rig::{CageFileError, ClipProblem, Rig, baked_path, parse, sibling};
pub use sprite::{AlphaMask, MAX_SPRITE_NODES, SpriteError, SpriteMesh, tessellate};
