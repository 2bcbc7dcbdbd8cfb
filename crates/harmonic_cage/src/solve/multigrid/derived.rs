//! Three vertices for free: the exact discrete weights sum to one and reproduce each node's
//! position, so the weights of three vertices spanning a wide triangle follow from the others'.

use glam::DVec2;

use crate::cage::Cage;

/// Three cage vertices spanning a wide triangle, in O(n): the vertex with the least x, the vertex
/// farthest from it, and the vertex farthest from the line through those two. Their coordinates
/// are derived, not solved (see [`derive_three`]); a wide triangle keeps that 2 x 2 system well
/// conditioned. A valid cage has three non-collinear vertices, so the triangle is never flat.
pub(super) fn wide_triangle(cage: &Cage) -> [usize; 3] {
    let v = cage.vertices();
    let farthest = |score: &dyn Fn(DVec2) -> f64| {
        (0..v.len())
            .max_by(|&i, &j| score(v[i]).total_cmp(&score(v[j])))
            .unwrap_or(0)
    };
    let a = farthest(&|p| -p.x);
    let b = farthest(&|p| p.distance_squared(v[a]));
    let c = farthest(&|p| (v[b] - v[a]).perp_dot(p - v[a]).abs());
    [a, b, c]
}

/// Fills the coordinates of the three vertices `derived` from the others in the row of a node at
/// `p`, using
/// the two identities the exact discrete solution satisfies: the weights sum to one, and they
/// reproduce the node's position (`sum_i w_i C_i = p`; the scheme reproduces linear functions).
/// With `C` measured from the first derived vertex, that is a 2 x 2 system for the other two, as
/// well conditioned as their triangle is wide. Three fewer solves (16 instead of 19 for a human
/// cage: four blocks of four lanes instead of five).
pub(super) fn derive_three(row: &mut [f64], p: DVec2, derived: [usize; 3], cage: &Cage) {
    let v = cage.vertices();
    let origin = v[derived[0]];
    let (e1, e2) = (v[derived[1]] - origin, v[derived[2]] - origin);
    let det = e1.perp_dot(e2);
    let (mut sum, mut at) = (0.0, DVec2::ZERO);
    for (i, w) in row.iter().enumerate() {
        if !derived.contains(&i) {
            sum += w;
            at += *w * (v[i] - origin);
        }
    }
    let rest = p - origin - at;
    let w1 = rest.perp_dot(e2) / det;
    let w2 = e1.perp_dot(rest) / det;
    row[derived[1]] = w1;
    row[derived[2]] = w2;
    row[derived[0]] = 1.0 - sum - w1 - w2;
}
