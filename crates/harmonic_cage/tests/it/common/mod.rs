//! Cages and helpers shared by the integration tests.
#![allow(dead_code)]

use glam::DVec2;
use harmonic_cage::{Cage, Grid};
use serde::Deserialize;

/// One of the prototype's benchmark cases (`assets/seed-cases/*.json`).
#[derive(Debug, Deserialize)]
pub struct SeedCase {
    pub name: String,
    pub cage: Vec<[f64; 2]>,
    pub model: Vec<[f64; 2]>,
    pub grid: SeedGrid,
}

#[derive(Debug, Deserialize)]
pub struct SeedGrid {
    pub s: u32,
    pub cells_per_side: u32,
    pub spacing: f64,
    pub top_left: [f64; 2],
}

impl SeedCase {
    pub fn load(name: &str) -> Self {
        let path = format!(
            "{}/../../assets/seed-cases/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    pub fn cage(&self) -> Cage {
        Cage::new(self.cage.iter().map(|p| DVec2::from(*p))).expect("seed cage is valid")
    }

    pub fn grid(&self) -> Grid {
        let n = self.grid.cells_per_side;
        Grid::from_top_left(DVec2::from(self.grid.top_left), self.grid.spacing, n, n).unwrap()
    }
}

pub fn cage(points: &[[f64; 2]]) -> Cage {
    Cage::new(points.iter().map(|p| DVec2::from(*p))).expect("test cage is valid")
}

/// An irregular convex pentagon.
pub fn convex() -> Cage {
    cage(&[[0.0, 0.0], [5.0, -0.5], [6.5, 3.0], [3.0, 5.5], [-0.5, 3.5]])
}

/// A five-pointed star (10 vertices, strongly concave).
pub fn star() -> Cage {
    let points: Vec<[f64; 2]> = (0..10)
        .map(|k| {
            let angle = std::f64::consts::PI * (0.5 + k as f64 / 5.0);
            let r = if k % 2 == 0 { 5.0 } else { 2.0 };
            [r * angle.cos(), r * angle.sin()]
        })
        .collect();
    cage(&points)
}

/// A U with two long legs separated by a narrow gap (legs 1 wide, gap 0.4, 8 tall).
pub fn u_shape() -> Cage {
    cage(&[
        [0.0, 0.0],
        [2.4, 0.0],
        [2.4, 8.0],
        [1.4, 8.0],
        [1.4, 1.0],
        [1.0, 1.0],
        [1.0, 8.0],
        [0.0, 8.0],
    ])
}

/// The prototype's 19-vertex human cage.
pub fn humanoid() -> Cage {
    SeedCase::load("seed_human_s6").cage()
}

/// The four cages the property tests run on: convex, star, U, humanoid.
pub fn test_cages() -> [Cage; 4] {
    [convex(), star(), u_shape(), humanoid()]
}

/// Points inside `cage` on a jittered lattice, plus points within one cell of the boundary, on
/// edges and on vertices. Deterministic.
pub fn sample_points(cage: &Cage, count: usize, cell: f64) -> Vec<DVec2> {
    let (min, max) = cage.bounds();
    let mut rng = Lcg(0x9e3779b97f4a7c15);
    let mut points = Vec::new();
    while points.len() < count {
        let p = min + (max - min) * DVec2::new(rng.next(), rng.next());
        if cage.contains(p) {
            points.push(p);
        }
    }
    for (_, a, b) in cage.edges() {
        points.push(a);
        let normal = (b - a).perp().normalize();
        for k in 1..8 {
            let t = k as f64 / 8.0;
            let on = a + (b - a) * t;
            points.push(on);
            for offset in [0.01, 0.3, 0.99] {
                for side in [-1.0, 1.0] {
                    let q = on + normal * side * offset * cell;
                    if cage.contains(q) {
                        points.push(q);
                    }
                }
            }
        }
    }
    points
}

/// A small deterministic generator, so tests need no extra dependency for sampling.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The example game's character cage (`assets/character.cage.ron`): legs meeting at a
/// reflex crotch, feet on the bounding box.
pub fn character() -> Cage {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/character.cage.ron"
    );
    let text = std::fs::read_to_string(path).expect("the character's cage file");
    let line = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("cage: ["))
        .expect("a `cage: [...]` line");
    let numbers: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().expect("a number"))
        .collect();
    let points: Vec<[f64; 2]> = numbers.chunks(2).map(|p| [p[0], p[1]]).collect();
    cage(&points)
}

/// A band wound two turns round a centre (its turns 1 apart): long, thin and curved.
pub fn spiral() -> Cage {
    let steps = 36;
    let at = |r: f64, theta: f64| [r * theta.cos(), r * theta.sin()];
    let theta = |k: usize| std::f64::consts::PI * (1.0 + 4.0 * k as f64 / steps as f64);
    let outer = (0..=steps).map(|k| at(1.0 + theta(k) / std::f64::consts::PI, theta(k)));
    let inner = (0..=steps)
        .rev()
        .map(|k| at(theta(k) / std::f64::consts::PI, theta(k)));
    cage(&outer.chain(inner).collect::<Vec<_>>())
}

/// A U (legs 1 wide, 8 tall, the outside 2 + `gap` wide) whose legs are `gap` apart.
pub fn u_with_gap(gap: f64) -> Cage {
    let right = 2.0 + gap;
    cage(&[
        [0.0, 0.0],
        [right, 0.0],
        [right, 8.0],
        [1.0 + gap, 8.0],
        [1.0 + gap, 1.0],
        [1.0, 1.0],
        [1.0, 8.0],
        [0.0, 8.0],
    ])
}
