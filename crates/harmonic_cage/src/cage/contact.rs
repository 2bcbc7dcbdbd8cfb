//! Where two edges of a polygon meet when they should not: the pairwise tests both searches share,
//! and the all-pairs search that small cages use.
//!
//! A polygon is simple when no two edges share a point, except that consecutive edges share
//! their common vertex. Consecutive edges can meet anywhere else only by folding back along each
//! other (a spike of zero width), which [`fold_back`] tests; every other pair is at fault as soon
//! as the closed segments touch ([`touching`]).

use glam::DVec2;

use crate::error::CageError;
use crate::geometry::{orient, segment_intersection, segments_touch};

/// Two edges that meet where they should not, and a point where they meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Contact {
    /// The lower edge index.
    pub first: usize,
    /// The higher edge index.
    pub second: usize,
    /// A point both edges contain (rounded where the edges cross between representable points).
    pub at: DVec2,
}

impl Contact {
    /// The error [`Cage::new`](super::Cage::new) returns for this contact, on an `n`-gon.
    pub(super) fn error(self, n: usize) -> CageError {
        CageError::SelfIntersection {
            first: self.first,
            first_end: (self.first + 1) % n,
            second: self.second,
            second_end: (self.second + 1) % n,
            x: self.at.x,
            y: self.at.y,
        }
    }
}

/// End points of edge `i`, from vertex `i` to vertex `(i + 1) % n`.
#[inline]
pub(super) fn edge(vertices: &[DVec2], i: usize) -> (DVec2, DVec2) {
    (vertices[i], vertices[(i + 1) % vertices.len()])
}

/// Whether edges `i` and `j` are consecutive (share a vertex by their indices).
#[inline]
pub(super) fn consecutive(n: usize, i: usize, j: usize) -> bool {
    (i + 1) % n == j || (j + 1) % n == i
}

/// Edges `i` and `i + 1` share vertex `i + 1`; they are at fault only when the second folds back
/// along the first (the three vertices on one line and the second edge turning back).
#[inline]
pub(super) fn fold_back(vertices: &[DVec2], i: usize) -> Option<Contact> {
    let n = vertices.len();
    let (a, b) = edge(vertices, i);
    let c = vertices[(i + 2) % n];
    if orient(a, b, c) == 0.0 && (b - a).dot(c - b) < 0.0 {
        let (first, second) = if i + 1 < n { (i, i + 1) } else { (0, i) };
        return Some(Contact {
            first,
            second,
            at: b,
        });
    }
    None
}

/// Whether the closed edges `i` and `j` (not consecutive) share a point, exactly.
#[inline]
pub(super) fn touching(vertices: &[DVec2], i: usize, j: usize) -> Option<Contact> {
    let (first, second) = (i.min(j), i.max(j));
    let (a, b) = edge(vertices, first);
    let (c, d) = edge(vertices, second);
    let at = meet(a, b, c, d)?;
    Some(Contact { first, second, at })
}

/// A point the closed segments `a-b` and `c-d` share, if they share one (exactly).
#[inline]
fn meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Option<DVec2> {
    // Segments whose bounding boxes are apart cannot touch: most pairs stop here, before the four
    // exact orientation tests (the all-pairs search runs on every posed cage, every frame).
    let apart = a.max(b).cmplt(c.min(d)).any() || c.max(d).cmplt(a.min(b)).any();
    if apart || !segments_touch(a, b, c, d) {
        return None;
    }
    Some(segment_intersection(a, b, c, d).unwrap_or(c))
}

/// The first contact in the order of the edge pairs `(i, j)`, `i < j`, each fold-back checked
/// before the pairs of its first edge: quadratic in the vertex count, and the fastest search for
/// a few dozen vertices (no allocation, no sorting, mostly one bounding-box test per pair).
pub(super) fn all_pairs(vertices: &[DVec2]) -> Option<Contact> {
    let n = vertices.len();
    for i in 0..n {
        if let Some(contact) = fold_back(vertices, i) {
            return Some(contact);
        }
        let (a, b) = edge(vertices, i);
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue; // edges n-1 and 0 are consecutive
            }
            let (c, d) = edge(vertices, j);
            if let Some(at) = meet(a, b, c, d) {
                return Some(Contact {
                    first: i,
                    second: j,
                    at,
                });
            }
        }
    }
    None
}
