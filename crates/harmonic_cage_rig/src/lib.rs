//! # harmonic_cage_rig
//!
//! The `.cage.ron` rig file, with no Bevy dependency, so the game plugin and the command-line tool
//! read files the same way and report the same errors.
//!
//! A file holds a rest cage, the mesh it deforms (explicit triangles, or a sprite image tessellated
//! inside the cage), solver settings, the policy for mesh vertices outside the cage, named clips
//! of keyframed cage poses, and its rigging (named groups of cage vertices, sockets in rest space,
//! springs):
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
//!     solver: (method: Harmonic, cells: 128, tolerance: 1e-10), // harmonic_solver: Graded by default
//!     outside: Error,
//!     clips: {
//!         "wave": (looping: true, keys: [
//!             (time: 0.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]),
//!             (time: 1.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.3, 1.2), (-1.0, 1.0)]),
//!         ]),
//!     },
//!     groups: { "top": [2, 3] },
//!     sockets: { "tip": (at: (0.9, 0.9), direction: (1.0, 1.0)) },
//! )
//! ```
//!
//! [`parse`] reads the text into a [`CageFile`]; [`Rig::from_file`] validates it into a [`Rig`]
//! (or [`Rig::load`] does both from disk); its [`Rigging`] hold the groups and sockets by name,
//! checked against the rest cage (indices in range and none twice, sockets inside it and off its
//! boundary, no name twice: a name given twice in any map of the file is an error, not the last
//! one kept). A rig binds its mesh and its sockets together ([`Rig::bound_points`]: the mesh's
//! vertices, then three [`Socket::frame_points`] per socket, whose deformation gives the socket's
//! [`SocketFrame`]); [`Rig::bind`] gives the mesh's rows, [`Rig::bind_all`] all of them. Every
//! failure is a [`CageFileError`] naming the file,
//! the line and column where RON reports one, and the vertex, edge, triangle, clip or key at fault.
//! Baked weights (a row per bound point) live next to the file ([`baked_path`]) and are used only
//! when their key matches ([`Rig::read_baked`]; [`Rig::split_binding`] parts mesh and sockets). [`Rig::clip_problems`] checks every clip key and, exactly rather than at
//! samples, every stretch between keys (the first time the interpolated cage stops being simple);
//! [`Rig::clip_problems_with_binding`] checks the deformed mesh's triangles too.
//!
//! ## Layered characters
//! A file may hold `parts` instead ([`PartSpec`]): each a cage with its own mesh or sprite,
//! clips and rigging, drawn back to front in the list's order (a part's clip may key its
//! place, [`OrderKey`]), and carried by a parent part through the parent's field or by one of
//! its sockets ([`Attach`]). [`Character`] reads both kinds of file (a one-part file is a
//! character of one part); [`Character::compose`] turns each part's own pose into its cage in
//! the character's space, a pure function of the poses, and [`Character::draw_order`] gives the
//! order at a time:
//!
//! ```
//! use harmonic_cage_rig::{Character, Limits, Masks, parse};
//! let text = r#"(parts: [
//!     (name: "body", cage: [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)],
//!      mesh: (positions: [(-1.0, -1.0), (1.0, -1.0), (0.0, 1.0)], triangles: [(0, 1, 2)]),
//!      solver: (method: MeanValue), sockets: { "hand": (at: (1.5, 0.0)) }),
//!     (name: "sword", parent: "body", attach: Socket("hand"),
//!      cage: [(1.4, -0.1), (3.0, -0.1), (3.0, 0.1), (1.4, 0.1)],
//!      mesh: (positions: [(1.5, 0.0), (2.9, -0.05), (2.9, 0.05)], triangles: [(0, 1, 2)]),
//!      solver: (method: MeanValue)),
//! ])"#;
//! let file = parse("knight.cage.ron", text)?;
//! let character = Character::from_file_with_masks("knight.cage.ron", file,
//!     &[Masks::default(), Masks::default()], &Limits::default())?;
//! let rows = character.bind()?;
//! // Turn the body a quarter turn: the sword turns with the hand's socket.
//! let mut own = character.own_poses(None, 0.0);
//! own[0] = own[0].iter().map(|p| p.perp()).collect();
//! let cages = character.compose(&own, &rows)?;
//! assert!(cages[1][1].distance(glam::Vec2::new(0.1, 3.0)) < 1e-3);
//! assert_eq!(character.draw_order(None, 0.0), [0, 1]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Careless and hostile files
//! Reading is strict and bounded, so one bad file costs a game an error message, not its memory:
//! - unknown fields are errors naming the nearest known one (`did you mean `cells`?`), and text
//!   that is not UTF-8 (a byte-order mark, UTF-16) is named as such ([`parse_bytes`]);
//! - every number is range-checked at load, naming the field (`solver.tolerance`,
//!   `mesh.positions[3]`), with infinities explained as numbers beyond `f32`'s range;
//! - [`Limits`] bound what a file can make the reader spend, checked against what the file
//!   claims before anything is allocated: an image's pixels (from its header, [`check_png`]),
//!   a sprite tessellation's nodes, and the harmonic solve's estimated memory
//!   ([`harmonic_cage::BindSettings::estimate`], against a 1 GiB budget by default);
//! - baked weights are checked (finite, rows summing to one) even when their checksum matches.
//!
//! What a file that loads is still wrong about (a mesh edge leaving the cage, a triangle wound
//! against the others, a clip that tangles the cage) is [`Rig::findings`]: `harmonic-cage
//! validate` prints them, and the Bevy plugin reports them, in the same words.
//!
//! ```
//! let text = r#"(
//!     cage: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)],
//!     mesh: (positions: [(0.5, 0.5), (1.5, 0.5), (1.0, 1.5)], triangles: [(0, 1, 2)]),
//!     solver: (method: MeanValue),
//! )"#;
//! let file = harmonic_cage_rig::parse("doc.cage.ron", text)?;
//! let rig = harmonic_cage_rig::Rig::from_file("doc.cage.ron", file, None, &Default::default())?;
//! let binding = rig.bind()?;
//! let moved = binding.deform(&rig.rest_pose())?;
//! assert!(moved[2].distance(rig.positions[2]) < 1e-5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod attachment;
mod carry;
mod character;
mod check;
mod clip;
mod clip_faults;
mod edit;
mod error;
mod file;
mod findings;
mod image;
mod limits;
mod mesh;
mod names;
mod parse;
mod paths;
mod rig;
mod rigging;
mod sprite;
mod trace;

pub use attachment::{Attachment, Masks, UvMap};
pub use carry::back_to_front;
pub use character::{Character, MAIN_PART, Mount, Part, PartRows};
pub use check::{MAX_CELLS, MIN_TOLERANCE};
pub use clip::Clip;
pub use clip_faults::{ClipFault, ClipProblem};
pub use edit::{CageFields, Deleted, EditError};
pub use error::CageFileError;
pub use file::{
    Attach, AttachmentKey, AttachmentSpec, CageFile, ClipSpec, FORMAT_VERSION, KeySpec, MeshSpec,
    OrderKey, PartSpec, SocketSpec, SolverSpec, SpringSpec, SpriteSpec,
};
pub use findings::Finding;
pub use image::{ImageError, check_png};
pub use limits::{DEFAULT_MAX_IMAGE_PIXELS, DEFAULT_MAX_PARTS, DEFAULT_MAX_SPRITE_NODES, Limits};
pub use names::{SHOWN_NAME_CHARS, escaped, quoted};
pub use parse::{parse, parse_bytes};
pub use paths::{baked_path, sibling};
pub use rig::Rig;
pub use rigging::{MAX_DAMPING, MAX_STIFFNESS, Rigging, SOCKET_REACH, Socket, SocketFrame, Spring};
pub use sprite::{AlphaMask, CutOff, SPRITE_INSET, SpriteError, SpriteMesh, tessellate};
pub use trace::{TraceError, TraceSettings, TracedCage, WORKING_SIZE, trace};
