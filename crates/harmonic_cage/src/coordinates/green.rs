//! Green coordinates (Lipman, Levin, Cohen-Or 2008), in 2D.
//!
//! From Green's third identity for a harmonic function: a point inside is
//! `eta = sum_i phi_i(eta) v_i + sum_j psi_j(eta) n_j`, with `phi_i` the integral of vertex `i`'s hat
//! function against the normal derivative of the fundamental solution `G = log(r) / 2 pi`, and
//! `psi_j = -integral of G` over edge `j` (`n_j` its outward unit normal). Deforming with the posed
//! cage's vertices and its normals scaled by each edge's stretch, `eta' = sum phi_i v'_i +
//! sum psi_j (|e'_j| / |e_j|) n'_j`, gives shape-preserving (conformal) deformations: a rotated and
//! uniformly scaled cage moves every interior point by exactly that similarity.
//!
//! Green coordinates are not barycentric (the `psi` terms), so they have their own evaluate and
//! deform functions rather than the [`crate::Coordinates`] trait. The integrals are in closed form.

use glam::DVec2;

use crate::cage::Cage;

/// Green coordinates of a cage.
#[derive(Debug, Clone, PartialEq)]
pub struct GreenCoordinates {
    cage: Cage,
}

/// Green coordinates at one point: `phi` per vertex, `psi` per edge.
#[derive(Debug, Clone, PartialEq)]
pub struct GreenWeights {
    /// Vertex weights.
    pub phi: Vec<f64>,
    /// Edge-normal weights.
    pub psi: Vec<f64>,
}

impl GreenCoordinates {
    /// Green coordinates of `cage`.
    pub fn new(cage: Cage) -> Self {
        Self { cage }
    }

    /// The cage.
    pub fn cage(&self) -> &Cage {
        &self.cage
    }

    /// Weights at a point strictly inside the cage.
    pub fn evaluate(&self, eta: DVec2) -> GreenWeights {
        let n = self.cage.len();
        let mut phi = vec![0.0; n];
        let mut psi = vec![0.0; n];
        let tau = std::f64::consts::TAU;
        for (j, a, b) in self.cage.edges() {
            let d = b - a;
            let length = d.length();
            let normal = self.outward_normal(d);
            let (q_coef, r, s) = (d.dot(d), 2.0 * d.dot(a - eta), (a - eta).length_squared());
            let q1 = q_coef + r + s;
            let disc = 4.0 * q_coef * s - r * r;
            let srt = disc.max(0.0).sqrt();
            // atan((2Q + R) / srt) - atan(R / srt), written to stay finite as srt -> 0.
            let angle = if srt > 0.0 {
                ((2.0 * q_coef + r) / srt).atan() - (r / srt).atan()
            } else {
                0.0
            };
            let (log0, log1) = (s.ln(), q1.ln());
            // J = integral over [0, 1] of log q(t).
            let j_int = (1.0 + r / (2.0 * q_coef)) * log1 - r / (2.0 * q_coef) * log0 - 2.0
                + srt / q_coef * angle;
            psi[j] = -length / (2.0 * tau) * j_int;
            let h = (a - eta).dot(normal);
            if srt > 0.0 {
                let i0 = 2.0 / srt * angle;
                let i1 = (log1 - log0) / (2.0 * q_coef) - r / (2.0 * q_coef) * i0;
                let f = h * length / tau;
                phi[j] += f * (i0 - i1);
                phi[(j + 1) % n] += f * i1;
            }
        }
        GreenWeights { phi, psi }
    }

    fn outward_normal(&self, d: DVec2) -> DVec2 {
        let right = DVec2::new(d.y, -d.x) / d.length();
        if self.cage.is_counter_clockwise() {
            right
        } else {
            -right
        }
    }

    /// The point for weights `w` under a cage pose (vertex positions in the cage's order).
    pub fn deform(&self, w: &GreenWeights, pose: &[DVec2]) -> DVec2 {
        let n = self.cage.len();
        let mut p = DVec2::ZERO;
        for i in 0..n {
            let (rest_a, rest_b) = self.cage.edge(i);
            let (a, b) = (pose[i], pose[(i + 1) % n]);
            let stretch = (b - a).length() / (rest_b - rest_a).length();
            p += w.phi[i] * pose[i] + w.psi[i] * stretch * self.outward_normal(b - a);
        }
        p
    }
}
