//! The file as written on disk: plain serde types, with defaults for everything but the cage and
//! the mesh. [`crate::Rig::from_file`] turns one into a validated rig.

use std::collections::BTreeMap;

use harmonic_cage::{HarmonicSolver, Method, Outside};
use serde::{Deserialize, Deserializer, Serialize};

/// A `.cage.ron` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CageFile {
    /// The format's version the file is written in: [`FORMAT_VERSION`] today, and a file without
    /// the field is version 1. A reader refuses a version newer than its own, by name, rather
    /// than misreading fields it does not know.
    #[serde(default = "first_version")]
    pub version: u32,
    /// Rest cage vertices, in order (either orientation). A file with [`parts`](Self::parts)
    /// gives its cages there instead.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cage: Vec<(f32, f32)>,
    /// An explicit triangle mesh. Exactly one of `mesh` and `sprite` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshSpec>,
    /// A mesh tessellated from the opaque part of a sprite image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sprite: Option<SpriteSpec>,
    /// The image an explicit mesh's uvs refer to, relative to the cage file (optional). A sprite
    /// mesh uses its sprite's image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
    /// How to compute the coordinates.
    #[serde(default)]
    pub solver: SolverSpec,
    /// What to do with mesh vertices outside the rest cage.
    #[serde(default)]
    pub outside: Outside,
    /// Named animation clips.
    #[serde(default, deserialize_with = "unique_names")]
    pub clips: BTreeMap<String, ClipSpec>,
    /// Named groups of cage vertices (`"hand_r": [8, 9, 10]`): what game code, the editor and
    /// handles move by name rather than by index.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_index_lists"
    )]
    pub groups: BTreeMap<String, Vec<u32>>,
    /// Named points in rest space (`"grip_r": (at: (40.0, 10.0), direction: (1.0, 0.0))`): where
    /// a held object or an effect attaches, followed through every pose.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub sockets: BTreeMap<String, SocketSpec>,
    /// Damped springs on groups, by the group's name (`"hair": (stiffness: 90.0, damping: 7.0)`):
    /// the group's vertices trail the animated pose as the rig moves (secondary motion).
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub springs: BTreeMap<String, SpringSpec>,
    /// Other pictures the sprite may show instead of its own, by name (`"fist": (image:
    /// "hand_fist.png")`): a hand open or closed, another hat. Each covers the same region as
    /// the sprite's picture (as many pixels), its opaque pixels are meshed with the sprite's
    /// own, and a clip's [`attachment`](ClipSpec::attachment) keys or a game's skin choose it.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub attachments: BTreeMap<String, AttachmentSpec>,
    /// A layered character's parts, back to front (the first is drawn first, behind the rest):
    /// each a cage with its own mesh, clips and rigging, carried by a parent part or not. A file
    /// with parts gives nothing else but `version`; a file without is one part
    /// ([`crate::Character`] reads both).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<PartSpec>,
}

/// One part of a layered character: what a one-part file holds (cage, mesh or sprite, solver,
/// clips, rigging), a name, and what carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// The part's name, unique in the file: what errors, the draw order and game code call it.
    pub name: String,
    /// The part that carries this one (by name); a part without a parent is posed on its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// How the parent carries it: through the parent's deformation (`Field`, the default) or by
    /// one of the parent's sockets.
    #[serde(default, skip_serializing_if = "Attach::is_field")]
    pub attach: Attach,
    /// Rest cage vertices, in the character's rest space (the setup pose every part shares).
    pub cage: Vec<(f32, f32)>,
    /// An explicit triangle mesh (exactly one of `mesh` and `sprite`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshSpec>,
    /// A mesh tessellated from a sprite image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sprite: Option<SpriteSpec>,
    /// The image an explicit mesh's uvs refer to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
    /// How to compute the part's coordinates.
    #[serde(default)]
    pub solver: SolverSpec,
    /// What to do with mesh vertices outside the part's rest cage.
    #[serde(default)]
    pub outside: Outside,
    /// The part's clips: a character's clip `walk` plays every part's clip `walk` (a part
    /// without one stays at its own rest pose, carried by its parent).
    #[serde(default, deserialize_with = "unique_names")]
    pub clips: BTreeMap<String, ClipSpec>,
    /// Named groups of the part's cage vertices (names unique across the whole file).
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_index_lists"
    )]
    pub groups: BTreeMap<String, Vec<u32>>,
    /// Sockets in the part's rest cage (names unique across the whole file).
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub sockets: BTreeMap<String, SocketSpec>,
    /// Springs on the part's groups.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub springs: BTreeMap<String, SpringSpec>,
    /// Other pictures the part's sprite may show (see [`CageFile::attachments`]).
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "unique_names"
    )]
    pub attachments: BTreeMap<String, AttachmentSpec>,
}

/// Another picture a sprite may show in place of its own, of the same size in pixels: a whole
/// image, or a `rect` of one (a sheet, the sprite's own image when `image` is left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttachmentSpec {
    /// A PNG file, relative to the cage file; the sprite's own image when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// The picture's pixels in its image, `(x, y, width, height)` from the top-left; the whole
    /// image when absent. Its width and height are the sprite's picture's.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_rect"
    )]
    pub rect: Option<(u32, u32, u32, u32)>,
}

/// How a part is carried by its parent.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Attach {
    /// Through the parent's deformation: the part's cage vertices lie inside the parent's rest
    /// cage and move as the parent's deformation moves those points (a warp deformer inside a
    /// warp deformer), the part's own pose acting through the deformation's local frame.
    #[default]
    Field,
    /// Rigidly by the parent's socket of this name: the socket's position and rotation.
    Socket(String),
    /// By the parent's socket of this name, stretched as the socket's frame stretches too.
    ScaledSocket(String),
}

impl Attach {
    fn is_field(&self) -> bool {
        *self == Attach::Field
    }
}

impl PartSpec {
    /// The part as a one-part file of `version`: what [`crate::Rig::from_file`] validates.
    pub fn to_file(&self, version: u32) -> CageFile {
        CageFile {
            version,
            cage: self.cage.clone(),
            mesh: self.mesh.clone(),
            sprite: self.sprite.clone(),
            texture: self.texture.clone(),
            solver: self.solver,
            outside: self.outside,
            clips: self.clips.clone(),
            groups: self.groups.clone(),
            sockets: self.sockets.clone(),
            springs: self.springs.clone(),
            attachments: self.attachments.clone(),
            parts: Vec::new(),
        }
    }
}

/// The version of the format this crate reads and writes.
pub const FORMAT_VERSION: u32 = 1;

fn first_version() -> u32 {
    1
}

/// A damped spring pulling each vertex of a group toward where the pose puts it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Pull per unit of distance, per unit of mass (1/s^2): higher follows more tightly. The
    /// spring's own frequency is `sqrt(stiffness) / (2 pi)` Hz.
    pub stiffness: f32,
    /// Damping per unit of velocity (1/s): `2 sqrt(stiffness)` is critical (no overshoot).
    pub damping: f32,
}

/// A named point in rest space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SocketSpec {
    /// Where it is in the rest pose (inside the rest cage).
    pub at: (f32, f32),
    /// Which way it points in the rest pose (`+x` when absent): a held object's axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<(f32, f32)>,
}

/// An explicit triangle mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Vertex positions in the rest pose.
    pub positions: Vec<(f32, f32)>,
    /// Triangles, as vertex indices.
    pub triangles: Vec<(u32, u32, u32)>,
    /// Texture coordinates, one per vertex (optional).
    #[serde(default)]
    pub uvs: Option<Vec<(f32, f32)>>,
}

/// A mesh made from a sprite: a regular grid of `spacing` over the image, keeping the cells that
/// hold opaque pixels and lie inside the cage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpriteSpec {
    /// A PNG file, relative to the cage file.
    pub image: String,
    /// The image's size in world units (the cage's units).
    pub size: (f32, f32),
    /// Where the image's centre sits, in world units.
    #[serde(default)]
    pub center: (f32, f32),
    /// Grid spacing of the tessellation, in world units.
    pub spacing: f32,
    /// Alpha (0 to 1) from which a pixel counts as opaque.
    #[serde(default = "default_threshold")]
    pub threshold: f32,
    /// The part of the image this sprite is, in pixels: `(x, y, width, height)` from the image's
    /// top-left corner, so that one sheet holds many parts. The whole image when absent. `size`
    /// is the size of this part in world units, and the mesh's UVs point into the sheet.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_rect"
    )]
    pub rect: Option<(u32, u32, u32, u32)>,
}

fn default_threshold() -> f32 {
    0.5
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSpec {
    /// Harmonic (default), MeanValue or Green.
    pub method: Method,
    /// Grid cells along the cage's longer side (harmonic only).
    #[serde(deserialize_with = "whole_number")]
    pub cells: u32,
    /// Relative residual of the solve (harmonic only).
    pub tolerance: f64,
    /// Which discretisation and solver (harmonic only): `Graded` (the default: a mesh graded
    /// toward the cage's corners), or on the uniform grid `Auto` (Cholesky for small grids,
    /// multigrid for large), `Cholesky` or `Multigrid`.
    /// (Files written before this field was renamed say `grid_solver`, read the same.)
    #[serde(default, alias = "grid_solver")]
    pub harmonic_solver: HarmonicSolver,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            method: Method::Harmonic,
            cells: 128,
            tolerance: 1e-10,
            harmonic_solver: HarmonicSolver::Graded,
        }
    }
}

/// A keyframed cage animation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipSpec {
    /// Whether the clip repeats.
    #[serde(default)]
    pub looping: bool,
    /// Keyframes, in increasing time.
    pub keys: Vec<KeySpec>,
    /// Draw-order keys of a part (parted files only), in increasing time: from each key's time
    /// to the next, the part sorts at `order` in the stack instead of at its place in the file.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub order: Vec<OrderKey>,
    /// Attachment keys, in increasing time: from each key's time to the next, the sprite shows
    /// the attachment named (`None`: its own picture). Before the first key, and in a clip
    /// without any, the rig shows what the game chose (a skin) or its own picture.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attachment: Vec<AttachmentKey>,
}

/// Which picture a sprite shows from a time on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttachmentKey {
    /// Seconds from the clip's start.
    pub time: f32,
    /// An attachment's name, or `None` for the sprite's own picture.
    pub name: Option<String>,
}

/// A part's place in the draw order from a time on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrderKey {
    /// Seconds from the clip's start.
    pub time: f32,
    /// Where the part sorts: parts draw back to front by this (each part's own place in the
    /// file's list, 0 for the first, when no key sets it), ties in file order, so `1.5` puts a
    /// part between the second and the third.
    pub order: f32,
}

/// One keyframe: a full cage pose at a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeySpec {
    /// Seconds from the clip's start.
    pub time: f32,
    /// The cage's vertices at that time.
    pub pose: Vec<(f32, f32)>,
}

impl CageFile {
    /// A layered file of `parts` (back to front), at the current format version: what a file
    /// with parts holds, nothing else.
    pub fn parted(parts: Vec<PartSpec>) -> Self {
        Self {
            version: crate::FORMAT_VERSION,
            cage: Vec::new(),
            mesh: None,
            sprite: None,
            texture: None,
            solver: Default::default(),
            outside: Default::default(),
            clips: Default::default(),
            groups: Default::default(),
            sockets: Default::default(),
            springs: Default::default(),
            attachments: Default::default(),
            parts,
        }
    }

    /// The image the file refers to (sprite image or texture), relative to the file.
    pub fn image(&self) -> Option<&str> {
        self.sprite
            .as_ref()
            .map(|s| s.image.as_str())
            .or(self.texture.as_deref())
    }

    /// The file as RON text, in the layout the examples use (one field per line).
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(3)
            .separate_tuple_members(false)
            .compact_arrays(true)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        ron::ser::to_string_pretty(self, config).expect("a cage file always serialises")
    }
}

/// A map by name that refuses a name given twice (serde's own keeps the last silently).
fn unique_names<'de, D, V>(deserializer: D) -> Result<BTreeMap<String, V>, D::Error>
where
    D: Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Names<V>(std::marker::PhantomData<V>);
    impl<'de, V: Deserialize<'de>> serde::de::Visitor<'de> for Names<V> {
        type Value = BTreeMap<String, V>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a map from names to entries")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut names = BTreeMap::new();
            while let Some((name, value)) = map.next_entry::<String, V>()? {
                if names.contains_key(&name) {
                    return Err(serde::de::Error::custom(format!(
                        "{} is named twice",
                        crate::names::quoted(&name)
                    )));
                }
                names.insert(name, value);
            }
            Ok(names)
        }
    }
    deserializer.deserialize_map(Names(std::marker::PhantomData))
}

/// A whole number in a list or tuple (a group's vertex index, a `rect`'s pixel), read as
/// [`whole_number`] reads a count.
struct Whole(u32);

impl<'de> Deserialize<'de> for Whole {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        whole_number(deserializer).map(Whole)
    }
}

/// [`unique_names`] of lists of whole numbers (the groups' vertex indices: `1.5` is named as
/// what it is).
fn unique_index_lists<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<BTreeMap<String, Vec<u32>>, D::Error> {
    let lists: BTreeMap<String, Vec<Whole>> = unique_names(deserializer)?;
    Ok(lists
        .into_iter()
        .map(|(name, list)| (name, list.into_iter().map(|w| w.0).collect()))
        .collect())
}

/// A `rect` of whole pixels (`(0.5, 0, 8, 8)` is named as what it is).
fn whole_rect<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<(u32, u32, u32, u32)>, D::Error> {
    let rect: Option<(Whole, Whole, Whole, Whole)> = Deserialize::deserialize(deserializer)?;
    Ok(rect.map(|(x, y, w, h)| (x.0, y.0, w.0, h.0)))
}

/// A count read as any number and then checked: RON reads `1.5` where an integer is expected as
/// `1` followed by stray text ("Expected comma"), which hides the real mistake.
fn whole_number<'de, D: Deserializer<'de>>(deserializer: D) -> Result<u32, D::Error> {
    struct Whole;
    impl serde::de::Visitor<'_> for Whole {
        type Value = u32;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a whole number")
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u32, E> {
            u32::try_from(v).map_err(|_| E::custom(format!("{v} is too large for a count")))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u32, E> {
            u64::try_from(v)
                .map_err(|_| E::custom(format!("a count cannot be negative, got {v}")))
                .and_then(|v| self.visit_u64(v))
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<u32, E> {
            Err(E::custom(format!("expected a whole number, got {v}")))
        }
    }
    deserializer.deserialize_any(Whole)
}
