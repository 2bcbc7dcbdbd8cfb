//! The rest mesh a file describes: its explicit `mesh`, or its `sprite` tessellated inside the
//! cage; then checked against the rest cage (a vertex outside refused or kept as the file's
//! `outside` policy says, edges leaving a concave cage kept as warnings).

use glam::{DVec2, Vec2};
use harmonic_cage::{Cage, Outside, Problem, check_rest};

use crate::error::CageFileError;
use crate::file::CageFile;
use crate::image::ImageError;
use crate::limits::Limits;
use crate::sprite::{AlphaMask, tessellate};

/// A file's rest mesh, checked against its rest cage.
pub(crate) struct RestMesh {
    /// Vertex positions.
    pub positions: Vec<Vec2>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, if any.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// What the rest check found that does not refuse the file.
    pub warnings: Vec<Problem>,
    /// A sprite's opaque pixels its cage leaves out.
    pub cut_off: Option<crate::sprite::CutOff>,
}

/// The rest mesh of `parsed` (named `file` in errors) inside `cage`; a sprite's from
/// `sprite_mask`, its image's alpha.
pub(crate) fn rest_mesh(
    file: &str,
    parsed: &CageFile,
    cage: &Cage,
    sprite_mask: Option<&AlphaMask>,
    limits: &Limits,
) -> Result<RestMesh, CageFileError> {
    let name = || file.to_string();
    let shape = |problem: String| CageFileError::MeshShape {
        file: name(),
        problem,
    };
    let (positions, triangles, uvs, cut_off) = match (&parsed.mesh, &parsed.sprite) {
        (Some(mesh), None) => {
            let positions: Vec<Vec2> = mesh
                .positions
                .iter()
                .map(|&(x, y)| Vec2::new(x, y))
                .collect();
            if let Some(uvs) = &mesh.uvs
                && uvs.len() != positions.len()
            {
                return Err(shape(format!(
                    "{} uvs for {} vertices",
                    uvs.len(),
                    positions.len()
                )));
            }
            (
                positions,
                mesh.triangles.iter().map(|&(a, b, c)| [a, b, c]).collect(),
                mesh.uvs
                    .as_ref()
                    .map(|uvs| uvs.iter().map(|&(u, v)| [u, v]).collect()),
                None,
            )
        }
        (None, Some(sprite)) => {
            let sprite_error = |source| CageFileError::Sprite {
                file: name(),
                image: sprite.image.clone(),
                source,
            };
            let mask = sprite_mask.ok_or_else(|| {
                sprite_error(ImageError::Decode("the image was not read".into()).into())
            })?;
            let mesh = tessellate(cage, mask, sprite, limits).map_err(sprite_error)?;
            (mesh.positions, mesh.triangles, Some(mesh.uvs), mesh.cut_off)
        }
        (None, None) => return Err(shape("the file has neither `mesh` nor `sprite`".into())),
        (Some(_), Some(_)) => {
            return Err(shape(
                "the file has both `mesh` and `sprite`; keep one".into(),
            ));
        }
    };
    let rest: Vec<DVec2> = positions.iter().map(|p| p.as_dvec2()).collect();
    let mut warnings = Vec::new();
    for problem in check_rest(cage, &rest, &triangles) {
        let fatal = match problem {
            Problem::BadTriangle { .. } => true,
            Problem::VertexOutside { .. } => parsed.outside == Outside::Error,
            _ => false,
        };
        if fatal {
            return Err(CageFileError::Mesh {
                file: name(),
                problem,
            });
        }
        warnings.push(problem);
    }
    Ok(RestMesh {
        positions,
        triangles,
        uvs,
        warnings,
        cut_off,
    })
}
