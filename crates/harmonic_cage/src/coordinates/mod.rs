//! The one small interface every kind of cage coordinates sits behind, in the spirit of CGAL's
//! `Barycentric_coordinates_2`: give a point, get one weight per cage vertex.

pub(crate) mod graded;
pub(crate) mod green;
pub(crate) mod harmonic;
pub(crate) mod mean_value;
pub(crate) mod table;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::cage::{Cage, Location};
use crate::error::LookupError;
use mean_value::mean_value;

/// What to do with a query point outside the cage. The caller always chooses: there is no silent
/// fallback (the prototype sent such points to the origin).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Outside {
    /// Refuse with [`LookupError::OutsideCage`], which says how far outside the point is.
    #[default]
    Error,
    /// Use the coordinates of the closest boundary point.
    Clamp,
    /// Extrapolate with mean value coordinates, which are defined in the whole plane and agree with
    /// every kind of coordinates on the boundary, so the extension is continuous there.
    Extrapolate,
}

/// Distance, as a fraction of the cage's diagonal, within which a point counts as on the boundary
/// and gets the exact linear edge interpolation.
pub const BOUNDARY_TOLERANCE: f64 = 1e-12;

/// Generalised barycentric coordinates of a cage: for a point `p`, weights `w_i(p)` with
/// `p = sum_i w_i(p) C_i`.
pub trait Coordinates {
    /// The cage the coordinates belong to.
    fn cage(&self) -> &Cage;

    /// Coordinates at a point strictly inside the cage. Callers normally use
    /// [`Coordinates::coordinates_at`], which handles the boundary and the outside first.
    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError>;

    /// Number of cage vertices: the length of every coordinate vector.
    fn vertex_count(&self) -> usize {
        self.cage().len()
    }

    /// Coordinates at any point, written into `out` (one per cage vertex, in the cage's order).
    ///
    /// On the boundary (within [`BOUNDARY_TOLERANCE`] of the diagonal) this is the linear edge
    /// interpolation, so vertex `i` gets exactly the unit vector `e_i`. Outside, `outside` decides.
    fn coordinates_at(
        &self,
        p: DVec2,
        outside: Outside,
        out: &mut [f64],
    ) -> Result<(), LookupError> {
        let cage = self.cage();
        if out.len() != cage.len() {
            return Err(LookupError::WrongOutputLength {
                expected: cage.len(),
                got: out.len(),
            });
        }
        if !p.is_finite() {
            return Err(LookupError::NonFinitePoint { point: p });
        }
        match cage.locate(p, BOUNDARY_TOLERANCE * cage.diagonal()) {
            Location::Inside => self.evaluate_inside(p, out),
            Location::OnBoundary(at) => {
                cage.boundary_coordinates(&at, out);
                Ok(())
            }
            Location::Outside(at) => match outside {
                Outside::Error => Err(LookupError::OutsideCage {
                    point: p,
                    distance: at.distance,
                }),
                Outside::Clamp => {
                    cage.boundary_coordinates(&at, out);
                    Ok(())
                }
                Outside::Extrapolate => {
                    mean_value(cage, p, out);
                    Ok(())
                }
            },
        }
    }

    /// Convenience: coordinates at a point as a new vector.
    fn coordinates(&self, p: DVec2, outside: Outside) -> Result<Vec<f64>, LookupError> {
        let mut out = vec![0.0; self.vertex_count()];
        self.coordinates_at(p, outside, &mut out)?;
        Ok(out)
    }
}

/// Harmonic coordinates from either discretisation: what a [`HarmonicSolver`](crate::HarmonicSolver)
/// choice gives back.
#[derive(Debug, Clone)]
pub enum HarmonicField {
    /// Solved on the uniform grid ([`CholeskySolver`](crate::CholeskySolver) or
    /// [`MultigridSolver`](crate::MultigridSolver)).
    Grid(harmonic::HarmonicCoordinates),
    /// Solved on a graded mesh ([`GradedSolver`](crate::GradedSolver)).
    Graded(graded::GradedCoordinates),
}

impl Coordinates for HarmonicField {
    fn cage(&self) -> &Cage {
        match self {
            HarmonicField::Grid(c) => c.cage(),
            HarmonicField::Graded(c) => c.cage(),
        }
    }

    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError> {
        match self {
            HarmonicField::Grid(c) => c.evaluate_inside(p, out),
            HarmonicField::Graded(c) => c.evaluate_inside(p, out),
        }
    }
}

/// `sum_i w_i C_i`: the point a coordinate vector reproduces on a cage pose.
pub fn reproduce(weights: &[f64], pose: &[DVec2]) -> DVec2 {
    weights.iter().zip(pose).map(|(w, c)| *w * *c).sum()
}
