//! The hierarchy and its V-cycle: sweeps on the finest level in `f64`, the restricted residual,
//! a V-cycle on the coarse levels in `f32` for the correction, added at its energy-minimising
//! step length, sweeps in the reverse order.

use faer::Mat;

use super::coarse::{Level, coarsen, upper_matrix};
use super::finest::{Fine, Finest, PARENT_WEIGHT, Rhs, RhsCursor};
use super::lanes::{Lanes, Lanes32, lanes};
use crate::coordinates::table::LANES;
use crate::error::SolveError;
use crate::solve::factor::Factor;

/// Gauss-Seidel sweeps before and after each coarse-grid correction (measured on the human cage,
/// 256 x 256: 1 sweep takes 21 cycles, 2 take 11, 3 and 4 take 10; 2 are the fastest).
const SWEEPS: usize = 2;

/// Coarsening stops at this many unknowns; that level is factorised.
const COARSEST: usize = 400;

/// The multigrid hierarchy and the coarsest level's factor.
pub(super) struct Hierarchy {
    pub(super) finest: Finest,
    /// The coarse levels, finest first (none for a grid of a few hundred unknowns).
    pub(super) levels: Vec<Level>,
    /// The factor of the last coarse level, or of level 0 when there is none.
    pub(super) coarsest: Factor,
}

/// One thread's scratch vectors for one coarse level (each one entry longer than the level: the
/// zero that absent neighbours and parents point at).
pub(super) struct LevelWork {
    pub(super) b: Vec<Lanes32>,
    pub(super) x: Vec<Lanes32>,
}

impl Hierarchy {
    pub(super) fn new(mut finest: Finest) -> Result<Self, SolveError> {
        let mut levels: Vec<Level> = Vec::new();
        if finest.len() > COARSEST {
            levels.extend(coarsen(&mut finest));
            while let Some(last) = levels.last_mut().filter(|l| l.len() > COARSEST) {
                let Some(next) = coarsen(last) else {
                    break;
                };
                levels.push(next);
            }
        }
        // The coarse levels' node maps and coordinates were needed only to build the links.
        for level in &mut levels {
            level.ids = Vec::new();
            level.coords = Vec::new();
        }
        let coarsest = match levels.last() {
            Some(level) => Factor::simplicial(&upper_matrix(level)?)?,
            None => Factor::simplicial(&upper_matrix(&finest)?)?,
        };
        Ok(Self {
            finest,
            levels,
            coarsest,
        })
    }

    pub(super) fn bytes(&self) -> usize {
        self.finest.bytes()
            + self.levels.iter().map(Level::bytes).sum::<usize>()
            + self.coarsest.bytes()
    }

    /// One thread's scratch for the coarse levels.
    pub(super) fn work(&self) -> Vec<LevelWork> {
        self.levels
            .iter()
            .map(|l| LevelWork {
                b: vec![[0.0; LANES]; l.len() + 1],
                x: vec![[0.0; LANES]; l.len() + 1],
            })
            .collect()
    }

    /// One cycle on the finest level, in place on `x` (see the module docs); returns the lanes'
    /// true `||b - A x||^2` of the solution after the first sweeps. Where every lane is within
    /// `goal`, the cycle stops right there: `x` is the solution that residual belongs to.
    pub(super) fn fine_cycle(
        &self,
        rhs: &Rhs,
        x: &mut [Lanes],
        work: &mut [LevelWork],
        goal: Lanes,
    ) -> Lanes {
        let fine = &self.finest;
        let Some((next, below)) = work.split_first_mut() else {
            return self.direct_correction(rhs, x, goal);
        };
        for _ in 0..SWEEPS {
            fine.sweep(rhs, x, false);
        }
        // The residual, its norm, and its restriction b_c = P^T (b - A x), in one pass (the entry
        // past the end collects the absent parents' shares and is cleared after).
        let (mut cb, mut cx) = (std::mem::take(&mut next.b), std::mem::take(&mut next.x));
        cb.fill([0.0; LANES]);
        let mut r2 = [0.0; LANES];
        let mut b = RhsCursor::new(rhs, 0);
        fine.each_with_parents(|u, parents, w| {
            let (bu, ax) = (b.at(u), fine.apply(u, &|q| x[q]));
            let residual: Lanes = lanes(|k| bu[k] - ax[k]);
            for k in 0..LANES {
                r2[k] += residual[k] * residual[k];
            }
            let share: Lanes32 = lanes(|k| w * residual[k] as f32);
            for c in parents {
                let target = &mut cb[c as usize];
                for k in 0..LANES {
                    target[k] += share[k];
                }
            }
        });
        if (0..LANES).all(|k| r2[k] <= goal[k]) {
            (next.b, next.x) = (cb, cx);
            return r2;
        }
        let coarse_len = self.levels[0].len();
        cb[coarse_len] = [0.0; LANES];
        self.cycle(0, &cb, &mut cx, below);
        let alpha = step_length(&self.levels[0], &cb, &cx);
        // Interpolate the correction: x += P x_c (absent parents read the zero past the end).
        fine.each_with_parents(|u, parents, w| {
            let [a, b, c, d] = parents.map(|c| &cx[c as usize]);
            for k in 0..LANES {
                x[u][k] += alpha[k] * f64::from(w * (a[k] + b[k] + c[k] + d[k]));
            }
        });
        (next.b, next.x) = (cb, cx);
        for _ in 0..SWEEPS {
            fine.sweep(rhs, x, true);
        }
        r2
    }

    /// The cycle of a hierarchy without coarse levels: the residual, and unless it is within
    /// `goal`, its exact correction by the factor (a step of iterative refinement).
    fn direct_correction(&self, rhs: &Rhs, x: &mut [Lanes], goal: Lanes) -> Lanes {
        let fine = &self.finest;
        let mut residual = Mat::<f64>::zeros(fine.len(), LANES);
        let r2 = fine.residuals(
            rhs,
            |q| x[q],
            |p, r| {
                for (k, r) in r.into_iter().enumerate() {
                    residual[(p, k)] = r;
                }
            },
        );
        if (0..LANES).all(|k| r2[k] <= goal[k]) {
            return r2;
        }
        self.coarsest.solve_in_place(residual.as_mut());
        for (p, xp) in x[..fine.len()].iter_mut().enumerate() {
            for k in 0..LANES {
                xp[k] += residual[(p, k)];
            }
        }
        r2
    }

    /// `x = M^-1 b`: one V-cycle on coarse level `l` from a zero guess. `work[0]` belongs to
    /// level `l + 1`.
    fn cycle(&self, l: usize, b: &[Lanes32], x: &mut [Lanes32], work: &mut [LevelWork]) {
        let level = &self.levels[l];
        let Some(coarse) = self.levels.get(l + 1) else {
            let mut m = Mat::<f64>::from_fn(level.len(), LANES, |p, k| f64::from(b[p][k]));
            self.coarsest.solve_in_place(m.as_mut());
            for (p, xp) in x[..level.len()].iter_mut().enumerate() {
                *xp = lanes(|k| m[(p, k)] as f32);
            }
            return;
        };
        x[..level.len()].fill([0.0; LANES]);
        for _ in 0..SWEEPS {
            level.sweep(x, b, false);
        }
        let (next, below) = work
            .split_first_mut()
            .expect("one work entry per coarse level");
        let (mut cb, mut cx) = (std::mem::take(&mut next.b), std::mem::take(&mut next.x));
        // Restrict the residual, b_c = P^T (b - A x), without storing it.
        cb.fill([0.0; LANES]);
        for u in 0..level.len() {
            let off = level.off_diagonal(u, x);
            let w = PARENT_WEIGHT[level.parity[u] as usize];
            let share: Lanes32 = lanes(|k| w * (b[u][k] - level.diag[u] * x[u][k] - off[k]));
            for &c in &level.parents[u] {
                let target = &mut cb[c as usize];
                for k in 0..LANES {
                    target[k] += share[k];
                }
            }
        }
        cb[coarse.len()] = [0.0; LANES];
        self.cycle(l + 1, &cb, &mut cx, below);
        // Interpolate the correction: x += P x_c.
        for (u, xu) in x[..level.len()].iter_mut().enumerate() {
            let w = PARENT_WEIGHT[level.parity[u] as usize];
            let [a, b, c, d] = level.parents[u].map(|c| &cx[c as usize]);
            for k in 0..LANES {
                xu[k] += w * (a[k] + b[k] + c[k] + d[k]);
            }
        }
        (next.b, next.x) = (cb, cx);
        for _ in 0..SWEEPS {
            level.sweep(x, b, true);
        }
    }
}

/// The step length that makes the coarse-grid correction `P x_c` minimise the error's energy
/// norm, per lane: `(r . P x_c) / (P x_c . A P x_c)`. With Galerkin coarse levels both are
/// coarse-level products, `b_c . x_c` and `x_c . A_c x_c` (one coarse stencil pass). It would be
/// 1 if the coarse solve were exact; the V-cycle's approximate one is measured 5-13 % short, and
/// the longer step takes 10 cycles instead of 13 at 1024 x 1024 (tolerance 1e-8, human cage).
/// A lane with no correction keeps step 1.
fn step_length(coarse: &Level, b: &[Lanes32], x: &[Lanes32]) -> Lanes {
    let (mut bx, mut xax) = ([0.0; LANES], [0.0; LANES]);
    for c in 0..coarse.len() {
        let off = coarse.off_diagonal(c, x);
        for k in 0..LANES {
            let ax = coarse.diag[c] * x[c][k] + off[k];
            bx[k] += f64::from(b[c][k]) * f64::from(x[c][k]);
            xax[k] += f64::from(x[c][k]) * f64::from(ax);
        }
    }
    lanes(|k| if xax[k] > 0.0 { bx[k] / xax[k] } else { 1.0 })
}
