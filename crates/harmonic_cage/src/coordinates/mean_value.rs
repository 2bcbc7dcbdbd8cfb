//! Mean value coordinates (Floater 2003; for any simple polygon, Hormann & Floater 2006).
//!
//! Closed form, defined everywhere in the plane (outside the cage too), smooth inside, linear on
//! the edges. The classic alternative to harmonic coordinates: no solve, but they go negative in
//! strongly concave cages and are not interior-local (they see through the cage's exterior), which
//! the tests show side by side with harmonic coordinates.

use glam::DVec2;

use crate::cage::Cage;
use crate::coordinates::Coordinates;
use crate::error::LookupError;

/// Mean value coordinates of a cage.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanValueCoordinates {
    cage: Cage,
}

impl MeanValueCoordinates {
    /// Mean value coordinates of `cage`. Nothing to precompute.
    pub fn new(cage: Cage) -> Self {
        Self { cage }
    }

    /// Coordinates at any finite point, inside or outside the cage (Hormann & Floater 2006, with
    /// each `tan(alpha / 2)` computed by whichever of its two forms is stable at that angle).
    pub fn evaluate(&self, p: DVec2, out: &mut [f64]) {
        mean_value(&self.cage, p, out);
    }
}

/// Mean value coordinates of `cage` at `p` (see [`MeanValueCoordinates::evaluate`]); also the
/// extrapolation of every kind of coordinates outside the cage ([`crate::Outside::Extrapolate`]).
pub(crate) fn mean_value(cage: &Cage, p: DVec2, out: &mut [f64]) {
    let v = cage.vertices();
    let n = v.len();
    let s: Vec<DVec2> = v.iter().map(|c| *c - p).collect();
    let r: Vec<f64> = s.iter().map(|d| d.length()).collect();
    out.fill(0.0);
    if let Some(i) = r.iter().position(|r| *r == 0.0) {
        out[i] = 1.0;
        return;
    }
    let mut tan_half = vec![0.0; n];
    for i in 0..n {
        let j = (i + 1) % n;
        let area = s[i].perp_dot(s[j]);
        let dot = s[i].dot(s[j]);
        if area == 0.0 && dot < 0.0 {
            // On edge i: the linear interpolation along it.
            out[i] = r[j] / (r[i] + r[j]);
            out[j] = r[i] / (r[i] + r[j]);
            return;
        }
        let rr = r[i] * r[j];
        tan_half[i] = if dot >= 0.0 {
            area / (rr + dot)
        } else {
            (rr - dot) / area
        };
    }
    let mut total = 0.0;
    for i in 0..n {
        let prev = (i + n - 1) % n;
        out[i] = (tan_half[prev] + tan_half[i]) / r[i];
        total += out[i];
    }
    for w in out.iter_mut() {
        *w /= total;
    }
}

impl Coordinates for MeanValueCoordinates {
    fn cage(&self) -> &Cage {
        &self.cage
    }

    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError> {
        self.evaluate(p, out);
        Ok(())
    }
}
