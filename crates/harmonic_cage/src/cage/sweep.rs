//! The sweep-line search for contacts (Shamos and Hoey, 1976), in `O(n log n)` for an `n`-gon:
//! the all-pairs search is quadratic, which for a cage of 200 000 vertices (a traced outline) is
//! 2 * 10^10 pairs, half a minute.
//!
//! A vertical line sweeps the plane from left to right. The edges it crosses, the *active* ones,
//! are kept in a [`BTreeSet`] in their order along the line. Two edges that share a point become
//! neighbours in that order before the sweep passes their first shared point, so each edge is
//! tested only against its neighbours: an edge when it enters, and the two edges either side of
//! a vertex whose edges both leave.
//!
//! The order is decided by the exact orientation predicate alone (see [`Edge`]'s `Ord`), never by
//! a computed crossing height, so the search finds a contact exactly when one exists: exactly when
//! the all-pairs search does, and it reports a pair that really meets (not always the same pair).
//!
//! # Degeneracies
//! - *Vertical edges and events on one vertical line.* Events are visited in lexicographic order
//!   (by `x`, then `y`), which is a left-to-right sweep of the plane sheared by an infinitesimal
//!   `x += epsilon y`. The shear keeps every orientation sign (its determinant is 1), turns no edge
//!   vertical and gives every vertex its own sweep position, so the classic argument holds as it
//!   is; nothing here computes the shear, it only justifies the lexicographic order.
//! - *Repeated vertices* (a figure-eight pinch) are found while sorting the events: equal points
//!   are neighbours in the sorted order. Afterwards every point is the end of at most two edges,
//!   the two consecutive ones of its vertex.
//! - *Consecutive edges* meet at their shared vertex, which is allowed; they are never tested
//!   against each other, because the fold-backs (the only way they meet elsewhere) are refused
//!   first, in one pass.
//! - *A vertex on another edge, collinear overlaps.* An edge that starts on an active edge (the
//!   first point of any collinear overlap is such a start) is ordered next to the edges through
//!   that point, and so tested against one of them; see [`Edge::against_later`].
//! - At a vertex the edges that end there leave before the edges that start there enter, so an
//!   edge and its successor through a vertex are never compared.
//!
//! Why nothing is missed: take the first point `q` (in sweep order) where two edges that should not
//! meet do. The edges through `q` that were active before it form one run of neighbours in the
//! order (an edge between two of them would have to cross one before `q`). If two of those meet
//! badly, some neighbouring pair in the run does (the only allowed pair is the two edges ending at
//! `q`), and every pair that is neighbours once a vertex is done was tested when it became so.
//! Otherwise an edge starting at `q` lies on an active edge; the edge entering at `q` is ordered
//! among the edges through `q`, so one of them is its neighbour, and that pair is tested at once.

use std::cmp::Ordering;
use std::collections::BTreeSet;
use std::ops::Bound;

use glam::DVec2;

use super::contact::{Contact, consecutive, fold_back, touching};
use crate::geometry::{orient, orient_fast};

/// The first contact the sweep meets, or `None` when the polygon is simple.
///
/// Takes what [`Cage::new`](super::Cage::new) has already checked: at least three vertices, all
/// finite, no two consecutive ones equal.
pub(super) fn first_contact(vertices: &[DVec2]) -> Option<Contact> {
    let n = vertices.len();
    debug_assert!(n >= 3);
    // Consecutive edges meet elsewhere than at their shared vertex only by folding back: refused
    // here, so that the sweep never needs to test a consecutive pair.
    if let Some(contact) = (0..n).find_map(|i| fold_back(vertices, i)) {
        return Some(contact);
    }
    let mut events: Vec<usize> = (0..n).collect();
    events.sort_unstable_by(|&a, &b| lexicographic(vertices[a], vertices[b]));
    // Equal points are neighbours in sweep order. Edges `k` and `m` both start at the repeated
    // point, and are not consecutive (vertices `k` and `m` are not: no two consecutive vertices
    // are equal).
    if let Some(pair) = events
        .windows(2)
        .find(|pair| vertices[pair[0]] == vertices[pair[1]])
    {
        let (first, second) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
        return Some(Contact {
            first,
            second,
            at: vertices[first],
        });
    }
    let mut active: BTreeSet<Edge> = BTreeSet::new();
    let test = |i: usize, j: usize| {
        if consecutive(n, i, j) {
            None
        } else {
            touching(vertices, i, j)
        }
    };
    for &vertex in &events {
        // The two edges of this vertex: the one arriving from the previous vertex, the one
        // leaving for the next.
        let edges = [(vertex + n - 1) % n, vertex].map(|e| Edge::new(vertices, e));
        // No other vertex is at this point: an edge ends here when its right end is here.
        let at = vertices[vertex];
        let mut left = None;
        for edge in edges.iter().filter(|e| e.right == at) {
            let removed = active.remove(edge);
            debug_assert!(removed, "edge {} was active", edge.index);
            left = Some(*edge);
        }
        let mut entered = false;
        for edge in edges.iter().filter(|e| e.right != at) {
            let (below, above) = neighbours(&active, edge);
            // Test before the other edge of this vertex enters: if this one starts on an active
            // edge, a neighbour is an edge through this vertex now, and the order the second one
            // would be inserted by is only guaranteed while there is no contact.
            for other in [below, above].into_iter().flatten() {
                if let Some(contact) = test(edge.index, other.index) {
                    return Some(contact);
                }
            }
            active.insert(*edge);
            entered = true;
        }
        // Only pairs that are neighbours once the vertex is done need a test. An edge that
        // enters takes the place of the one that left (the neighbours of both are the edges
        // just below and just above the vertex) and has been tested against them. When both
        // edges leave, they were neighbours (an edge between two that meet here crosses one of
        // them before, or passes through here, and the tests so far have found either), and the
        // edges either side of them now are.
        if let (false, Some(edge)) = (entered, left)
            && let (Some(below), Some(above)) = neighbours(&active, &edge)
            && let Some(contact) = test(below.index, above.index)
        {
            return Some(contact);
        }
    }
    None
}

/// The active edges just below and just above `edge` (which need not be active).
#[inline]
fn neighbours(active: &BTreeSet<Edge>, edge: &Edge) -> (Option<Edge>, Option<Edge>) {
    let below = active.range(..*edge).next_back().copied();
    let above = active
        .range((Bound::Excluded(*edge), Bound::Unbounded))
        .next()
        .copied();
    (below, above)
}

/// Sweep order: by `x`, then by `y` (finite coordinates, `-0.0` equal to `0.0` as in `==`).
#[inline]
fn lexicographic(a: DVec2, b: DVec2) -> Ordering {
    let by = |p: f64, q: f64| p.partial_cmp(&q).unwrap_or(Ordering::Equal);
    by(a.x, b.x).then_with(|| by(a.y, b.y))
}

/// The exact sign of [`orient`]: the plain determinant when its sign is certain, the adaptive
/// predicate otherwise (the comparisons of the sweep's ordered set are its inner loop).
#[inline]
fn side(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    orient_fast(a, b, c).unwrap_or_else(|| orient(a, b, c))
}

/// An edge as the sweep sees it: from its first end in sweep order to its last.
///
/// Its `Ord` is the order of the active edges along the sweep line, from below to above, and
/// depends on the two edges only (not on where the sweep is), which is what lets a `BTreeSet` hold
/// them. Edges active together that do not meet keep one order over the whole stretch where both
/// are active, so comparing them where the later one starts gives the order everywhere; with exact
/// signs this is a strict total order on any set of such edges.
#[derive(Debug, Clone, Copy)]
struct Edge {
    left: DVec2,
    right: DVec2,
    /// The edge's index in the polygon.
    index: usize,
}

impl Edge {
    #[inline]
    fn new(vertices: &[DVec2], index: usize) -> Self {
        let (start, end) = (vertices[index], vertices[(index + 1) % vertices.len()]);
        let (left, right) = if lexicographic(start, end) == Ordering::Less {
            (start, end)
        } else {
            (end, start)
        };
        Self { left, right, index }
    }

    /// How `self` compares with `later`, an edge that starts at or after `self`'s start and before
    /// `self`'s end in sweep order: by the side of `self` where `later` starts (positive
    /// orientation is above, the edge running left to right).
    #[inline]
    fn against_later(&self, later: &Edge) -> Ordering {
        let start = side(self.left, self.right, later.left);
        if start != 0.0 {
            return below_if_positive(start);
        }
        let end = side(self.left, self.right, later.right);
        if self.left == later.left {
            // Two edges leaving one vertex (the only allowed way to start on an active edge's
            // line): ordered by where they go. Never collinear, fold-backs being refused.
            return below_if_positive(end).then(self.index.cmp(&later.index));
        }
        // `later` starts on `self`: a contact the sweep is about to find. The entering edge is
        // placed among the edges through its start point in their order before that point,
        // where a steeper edge is lower: so it goes above `self` when it leaves below `self`'s
        // line. With that the set stays ordered (every comparison of the entering edge agrees
        // with the set's own order), so it lands next to an edge it touches.
        below_if_positive(-end).then(self.index.cmp(&later.index))
    }
}

/// `Less` (the first edge below) for a positive orientation, `Greater` for a negative one.
#[inline]
fn below_if_positive(orientation: f64) -> Ordering {
    0.0.partial_cmp(&orientation).unwrap_or(Ordering::Equal)
}

impl Ord for Edge {
    #[inline]
    fn cmp(&self, other: &Self) -> Ordering {
        if self.index == other.index {
            return Ordering::Equal;
        }
        match lexicographic(self.left, other.left) {
            Ordering::Greater => other.against_later(self).reverse(),
            _ => self.against_later(other),
        }
    }
}

impl PartialOrd for Edge {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Edge {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index
    }
}

impl Eq for Edge {}

#[cfg(test)]
mod tests;
