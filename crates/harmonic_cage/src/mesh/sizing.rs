//! How large the graded mesh's triangles are at each point: the grid's cell size far from the
//! cage's corners, smaller toward every corner where the weights are not smooth.
//!
//! # Why this grading
//! Near a corner of interior angle `a` a harmonic function with the cage's boundary values
//! behaves like `r^l` with `l = pi / a` (`r` the distance to the corner), so its second
//! derivatives grow like `r^(l - 2)` wherever `l < 2` (every corner over 90 degrees, and most
//! of all the reflex ones: `l` is about 0.52 at a 343-degree crotch). Linear triangles of size
//! `h` at distance `r` make an error of about `h^2 r^(l - 2)`. On a uniform mesh that error is
//! largest next to the corner and it pollutes the whole solution (to first order at a reflex
//! corner, and dependent on how the mesh happens to fall on the corner). Sizes
//! `h(r) = H (r / R)^(1 - l / 2)` make `h^2 r^(l - 2)` the same, `H^2 R^(l - 2)`, at every
//! distance below the reach `R`: the uniform mesh's error at distance `R`, with no pollution
//! (the classic grading for corner singularities; Babuska, Kellogg and Pitkaranta 1979, Apel
//! 1999). Sizes never exceed half the distance to the corner, so triangles shrink toward it
//! geometrically, down to a floor where the grading formula and that half distance meet.

use glam::DVec2;

use crate::cage::Cage;

/// Sizes never exceed this fraction of the distance to a graded corner: triangles shrink toward
/// the corner by at most this ratio per ring.
const RING: f64 = 0.5;

/// The reach `R` of a convex corner's grading, as a fraction of the cage's diagonal, and of a
/// reflex corner's (whose singularity is the stronger: the error within the reach is about
/// `H^2 R^(l - 2)`, and `l < 1` there). Measured at 128 cells against a converged reference on
/// the seed human cage and the example character (`docs/design.md`, *The graded mesh*): 0.05
/// left the error near the corners at about 2e-3; 0.1 everywhere gave 8.0e-4 and 1.1e-3 (the
/// character's largest next to its 247-degree shoulders); 0.12 at the reflex corners 6.2e-4 and
/// 9.7e-4, for 17 % more points.
const REACH: f64 = 0.1;
const REFLEX_REACH: f64 = 0.12;

/// Every graded corner is graded at least this strongly (the exponent of a straight angle).
/// Theory asks for `1 - l / 2` only, which is small at convex corners (0.32 at 132 degrees),
/// but a vertex's own weight has a kink in its boundary values there, and on the example
/// character the largest errors at 128 cells were next to its convex corners until they were
/// graded like this (1.9e-3 there, 1.2e-3 after, for 9 % more points).
const LEAST_EXPONENT: f64 = 0.5;

/// No triangle is smaller than this fraction of the cage's diagonal, whatever the grading asks
/// for (it asks for less only at very fine settings).
const FLOOR: f64 = 1e-9;

/// The size of triangles at every point (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Sizing {
    far: f64,
    corners: Vec<Corner>,
}

/// One graded corner.
#[derive(Debug, Clone, Copy)]
struct Corner {
    at: DVec2,
    /// `1 - l / 2` (at least [`LEAST_EXPONENT`]), in `(0, 1)`.
    exponent: f64,
    reach: f64,
    /// The smallest size next to this corner.
    floor: f64,
}

impl Corner {
    fn size(&self, far: f64, r: f64) -> f64 {
        if r >= self.reach {
            // (The common case, and no power to take.)
            return far;
        }
        (far * (r / self.reach).powf(self.exponent))
            .min(RING * r)
            .max(self.floor)
            .min(far)
    }
}

impl Sizing {
    /// Sizes for `cage` whose largest triangles, far from every corner, have sides `far`.
    pub fn new(cage: &Cage, far: f64) -> Self {
        let floor = FLOOR * cage.diagonal();
        let corners = interior_angles(cage)
            .into_iter()
            .zip(cage.vertices())
            .filter_map(|(angle, &at)| {
                let l = std::f64::consts::PI / angle;
                (l < 2.0).then(|| {
                    let exponent = (1.0 - l / 2.0).max(LEAST_EXPONENT);
                    let reach = if l < 1.0 { REFLEX_REACH } else { REACH } * cage.diagonal();
                    // Where `far (r / reach)^exponent = RING r`: inside it, sizes follow `RING r`.
                    let meet = (far / (RING * reach.powf(exponent))).powf(1.0 / (1.0 - exponent));
                    Corner {
                        at,
                        exponent,
                        reach,
                        floor: (RING * meet).max(floor),
                    }
                })
            })
            .collect();
        Self { far, corners }
    }

    /// The size far from every corner: the grid's cell size.
    pub fn far(&self) -> f64 {
        self.far
    }

    /// The size at `p`.
    pub fn at(&self, p: DVec2) -> f64 {
        self.corners
            .iter()
            .fold(self.far, |h, c| h.min(c.size(self.far, c.at.distance(p))))
    }

    /// The smallest size anywhere within `radius` of `p` (sizes grow with the distance to each
    /// corner, so it is each corner's size at its nearest point of the disc).
    pub fn least_within(&self, p: DVec2, radius: f64) -> f64 {
        self.corners.iter().fold(self.far, |h, c| {
            h.min(c.size(self.far, (c.at.distance(p) - radius).max(0.0)))
        })
    }

    /// The smallest size of all.
    #[cfg(test)]
    pub fn least(&self) -> f64 {
        self.corners.iter().fold(self.far, |h, c| h.min(c.floor))
    }
}

/// The interior angle at every vertex, in radians, in `(0, 2 pi)`.
pub(crate) fn interior_angles(cage: &Cage) -> Vec<f64> {
    let v = cage.vertices();
    let n = v.len();
    let ccw = cage.is_counter_clockwise();
    (0..n)
        .map(|i| {
            let (prev, here, next) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
            let back = (prev - here).to_angle();
            let ahead = (next - here).to_angle();
            let turn = if ccw { back - ahead } else { ahead - back };
            turn.rem_euclid(std::f64::consts::TAU)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cage(points: &[[f64; 2]]) -> Cage {
        Cage::new(points.iter().map(|p| DVec2::from(*p))).unwrap()
    }

    /// Angles of an L in both orientations: five right angles and one of 270 degrees.
    #[test]
    fn interior_angles_of_an_l_in_both_orientations() {
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let mut reversed = l;
        reversed.reverse();
        for points in [l, reversed] {
            let angles: Vec<f64> = interior_angles(&cage(&points))
                .iter()
                .map(|a| a.to_degrees())
                .collect();
            let reflex = angles.iter().filter(|a| (**a - 270.0).abs() < 1e-9).count();
            let right = angles.iter().filter(|a| (**a - 90.0).abs() < 1e-9).count();
            assert_eq!((reflex, right), (1, 5), "{angles:?}");
        }
    }

    /// Sizes: the far size away from the reflex corner, smaller toward it, never above half the
    /// distance to it, never below the floor, and `least_within` a lower bound of `at`.
    #[test]
    fn sizes_shrink_toward_the_reflex_corner_only() {
        let l = cage(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]);
        let sizing = Sizing::new(&l, 0.05);
        let corner = DVec2::new(1.0, 1.0);
        // Right angles are not graded: far from the reflex corner, the far size.
        assert_eq!(sizing.at(DVec2::new(0.0, 0.0)), 0.05);
        let mut last = 0.0;
        for k in 1..60 {
            let r = 0.9f64.powi(60 - k);
            let p = corner + DVec2::new(-r, -r) / 2f64.sqrt();
            let h = sizing.at(p);
            assert!(h >= last && h <= 0.05 && h >= sizing.least(), "r {r}: {h}");
            assert!(h <= RING * r || h == sizing.least(), "r {r}: {h}");
            for radius in [0.0, 0.01, 0.1] {
                assert!(sizing.least_within(p, radius) <= h);
            }
            last = h;
        }
    }
}
