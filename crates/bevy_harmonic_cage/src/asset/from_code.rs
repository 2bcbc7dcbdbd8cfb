//! Rigs made in code, with no file: a cage polygon around a Bevy [`Mesh`] (a `Rectangle`, a
//! glTF primitive, a mesh a game built), or around the opaque part of an [`Image`]. They are
//! validated like a file (the cage, the mesh inside it, the solve's estimated memory), so the
//! same errors name what is wrong; add the asset to `Assets<CageAsset>` and give its handle to a
//! [`CageRig`](crate::CageRig).

use std::collections::BTreeMap;

use bevy::image::Image;
use bevy::mesh::{Mesh, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use harmonic_cage_rig::{
    CageFile, CageFileError, Limits, MeshSpec, Rig, SolverSpec, SpriteError, SpriteSpec,
};

use super::CageAsset;

impl CageAsset {
    /// A rig of `mesh` (a triangle list with positions; its UVs are kept) inside the cage
    /// polygon `cage` (either orientation), bound as `solver` says. `name` names the rig in
    /// errors and messages.
    ///
    /// ```
    /// # use bevy::prelude::*;
    /// # use bevy_harmonic_cage::{CageAsset, SolverSpec};
    /// let cage = [Vec2::new(-60.0, -60.0), Vec2::new(60.0, -60.0), Vec2::new(0.0, 80.0)];
    /// let mesh = Mesh::from(Circle::new(30.0));
    /// let asset = CageAsset::from_mesh("blob", &cage, &mesh, SolverSpec::default()).unwrap();
    /// assert_eq!(asset.cage.len(), 3);
    /// ```
    pub fn from_mesh(
        name: &str,
        cage: &[Vec2],
        mesh: &Mesh,
        solver: SolverSpec,
    ) -> Result<Self, CageFileError> {
        let shape = |problem: &str| CageFileError::MeshShape {
            file: name.to_string(),
            problem: problem.to_string(),
        };
        if mesh.primitive_topology() != PrimitiveTopology::TriangleList {
            return Err(shape("the mesh is not a triangle list"));
        }
        let Some(VertexAttributeValues::Float32x3(positions)) =
            mesh.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            return Err(shape("the mesh has no Float32x3 positions"));
        };
        let indices: Vec<u32> = match mesh.indices() {
            Some(indices) => indices.iter().map(|i| i as u32).collect(),
            None => (0..positions.len() as u32).collect(),
        };
        if !indices.len().is_multiple_of(3) {
            return Err(shape("the mesh's index count is not a multiple of 3"));
        }
        let uvs = match mesh.attribute(Mesh::ATTRIBUTE_UV_0) {
            Some(VertexAttributeValues::Float32x2(uvs)) => {
                Some(uvs.iter().map(|&[u, v]| (u, v)).collect())
            }
            _ => None,
        };
        let file = CageFile {
            mesh: Some(MeshSpec {
                positions: positions.iter().map(|p| (p[0], p[1])).collect(),
                triangles: indices.chunks(3).map(|t| (t[0], t[1], t[2])).collect(),
                uvs,
            }),
            ..file(cage, solver)
        };
        Ok(Self::from_rig(Rig::from_file(
            name,
            file,
            None,
            &Limits::default(),
        )?))
    }

    /// A rig of the opaque part of `image`, tessellated as `sprite` places and spaces it (its
    /// `image` field is only a name here), inside `cage`, bound as `solver` says, and drawn with
    /// `texture` (the image's handle, for a material).
    pub fn from_image(
        name: &str,
        cage: &[Vec2],
        image: &Image,
        texture: Option<Handle<Image>>,
        sprite: SpriteSpec,
        solver: SolverSpec,
    ) -> Result<Self, CageFileError> {
        let mask = super::image::alpha_of(image).map_err(|source| CageFileError::Sprite {
            file: name.to_string(),
            image: sprite.image.clone(),
            source: SpriteError::Image(source),
        })?;
        let file = CageFile {
            sprite: Some(sprite),
            ..file(cage, solver)
        };
        let rig = Rig::from_file_with_mask(name, file, Some(&mask), &Limits::default())?;
        let mut asset = Self::from_rig(rig);
        asset.texture = texture;
        Ok(asset)
    }
}

/// A file of `cage` and `solver`, with neither mesh nor sprite yet.
fn file(cage: &[Vec2], solver: SolverSpec) -> CageFile {
    CageFile {
        version: harmonic_cage_rig::FORMAT_VERSION,
        cage: cage.iter().map(|p| (p.x, p.y)).collect(),
        mesh: None,
        sprite: None,
        texture: None,
        solver,
        outside: Default::default(),
        clips: BTreeMap::new(),
        groups: BTreeMap::new(),
        sockets: BTreeMap::new(),
        springs: BTreeMap::new(),
        attachments: BTreeMap::new(),
        parts: Vec::new(),
    }
}
