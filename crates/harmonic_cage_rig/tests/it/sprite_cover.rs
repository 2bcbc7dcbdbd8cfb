//! The sprite mesh swept over generated art and cages: every opaque pixel the cage holds is drawn.
//!
//! Random pictures (discs and boxes, with holes punched in them, in several pieces, often running
//! off the image's border) under random star-shaped cages (concave, crossing the art, sometimes
//! leaving the image), at spacings from 1.5 to 9 pixels and pixel sizes from 0.05 to 3 units.

use glam::{DVec2, Vec2};
use harmonic_cage::{Cage, check_rest};
use harmonic_cage_rig::{AlphaMask, Limits, SpriteError, SpriteSpec, tessellate};
use proptest::prelude::*;

/// A shape painted into the picture: a disc or a box, opaque or punching a hole.
#[derive(Debug, Clone)]
struct Shape {
    centre: (f64, f64),
    radius: f64,
    boxed: bool,
    hole: bool,
}

fn shapes() -> impl Strategy<Value = Vec<Shape>> {
    proptest::collection::vec(
        (
            (-0.2f64..1.2, -0.2f64..1.2),
            0.04f64..0.45,
            any::<bool>(),
            0u8..4,
        )
            .prop_map(|(centre, radius, boxed, kind)| Shape {
                centre,
                radius,
                boxed,
                hole: kind == 0,
            }),
        1..6,
    )
}

/// The picture, `width x height` pixels, shapes in unit coordinates over it (holes after).
fn paint(width: u32, height: u32, shapes: &[Shape]) -> AlphaMask {
    let mut alpha = vec![0u8; (width * height) as usize];
    for pass in [false, true] {
        for shape in shapes.iter().filter(|s| s.hole == pass) {
            for y in 0..height {
                for x in 0..width {
                    let u = (x as f64 + 0.5) / width as f64 - shape.centre.0;
                    let v = (y as f64 + 0.5) / height as f64 - shape.centre.1;
                    let hit = if shape.boxed {
                        u.abs().max(v.abs()) < shape.radius
                    } else {
                        u.hypot(v) < shape.radius
                    };
                    if hit {
                        alpha[(y * width + x) as usize] = if pass { 0 } else { 255 };
                    }
                }
            }
        }
    }
    AlphaMask::new(width, height, alpha).unwrap()
}

/// A star-shaped cage about the picture's middle (unit coordinates, `y` up), radii between
/// 0.15 and 0.75 of the picture: concave, and leaving the picture where a radius is long.
fn star() -> impl Strategy<Value = Vec<(f64, f64)>> {
    proptest::collection::vec((0.0f64..1.0, 0.15f64..0.75), 5..24)
}

fn cage_from(star: &[(f64, f64)], size: DVec2, centre: DVec2) -> Option<Cage> {
    let n = star.len() as f64;
    let points = star.iter().enumerate().map(|(k, &(jitter, radius))| {
        let angle = (k as f64 + 0.8 * jitter) / n * std::f64::consts::TAU;
        centre + DVec2::new(angle.cos(), angle.sin()) * radius * size
    });
    Cage::new(points).ok()
}

/// Per cage vertex, how far the inset moves it per unit inset (the miter's length).
fn largest_miter(cage: &Cage) -> f64 {
    let v = cage.vertices();
    let n = v.len();
    let normal = |k: usize| (v[(k + 1) % n] - v[k]).perp().normalize();
    (0..n)
        .map(|k| (2.0 / (1.0 + normal((k + n - 1) % n).dot(normal(k))).max(1e-6)).sqrt())
        .fold(1.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn every_opaque_pixel_the_cage_holds_is_drawn(
        width in 16u32..72,
        height in 16u32..72,
        pixel in 0.05f64..3.0,
        spacing_pixels in 1.5f64..9.0,
        centre in (-50.0f64..50.0, -50.0f64..50.0),
        shapes in shapes(),
        star in star(),
    ) {
        let mask = paint(width, height, &shapes);
        let size = DVec2::new(width as f64, height as f64) * pixel;
        let centre = DVec2::from(centre);
        let Some(cage) = cage_from(&star, size, centre) else {
            return Ok(());
        };
        let spec = SpriteSpec {
            image: "generated.png".into(),
            size: (size.x as f32, size.y as f32),
            center: (centre.x as f32, centre.y as f32),
            spacing: (spacing_pixels * pixel) as f32,
            threshold: 0.5,
            rect: None,
        };
        // The pixel centres, in world units as the sprite places them.
        let left = spec.center.0 as f64 - spec.size.0 as f64 / 2.0;
        let top = spec.center.1 as f64 + spec.size.1 as f64 / 2.0;
        let (px, py) = (spec.size.0 as f64 / width as f64, spec.size.1 as f64 / height as f64);
        let at = |x: u32, y: u32| DVec2::new(left + (x as f64 + 0.5) * px, top - (y as f64 + 0.5) * py);
        let opaque: Vec<(u32, u32)> = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .filter(|&(x, y)| mask.alpha(x, y) >= 128)
            .collect();
        // How near the cage's edge a drawn pixel may be missed: the inset, times the sharpest
        // corner's miter.
        let inset = harmonic_cage_rig::SPRITE_INSET * spec.spacing as f64;
        let allowance = inset * largest_miter(&cage) * 1.001 + 1e-9 * size.max_element();
        let mesh = match tessellate(&cage, &mask, &spec, &Limits::default()) {
            Ok(mesh) => mesh,
            Err(SpriteError::Empty) => {
                for &(x, y) in &opaque {
                    let p = at(x, y);
                    prop_assert!(
                        !cage.contains(p) || cage.closest_boundary_point(p).distance <= allowance,
                        "empty, yet pixel ({x}, {y}) is well inside"
                    );
                }
                return Ok(());
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let rest: Vec<DVec2> = mesh.positions.iter().map(|p| p.as_dvec2()).collect();
        let problems = check_rest(&cage, &rest, &mesh.triangles);
        prop_assert!(problems.is_empty(), "{problems:?}");
        prop_assert!(mesh.uvs.iter().flatten().all(|c| (0.0..=1.0).contains(c)));
        let slack = 1e-5 * (size.max_element() + centre.abs().max_element()) as f32;
        let (lo, hi) = (Vec2::new(left as f32, (top - size.y) as f32), Vec2::new((left + size.x) as f32, top as f32));
        for p in &mesh.positions {
            prop_assert!(p.cmpge(lo - slack).all() && p.cmple(hi + slack).all(), "{p} off the image");
        }
        // Which pixel centres the triangles cover, triangle by triangle over its box.
        let mut covered = vec![false; (width * height) as usize];
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| rest[v as usize]);
            prop_assert!((b - a).perp_dot(c - a) > 0.0, "a triangle is not counter-clockwise");
            let (min, max) = (a.min(b).min(c), a.max(b).max(c));
            let x0 = (((min.x - left) / px).floor().max(0.0) as u32).min(width);
            let x1 = (((max.x - left) / px).ceil().max(0.0) as u32).min(width);
            let y0 = (((top - max.y) / py).floor().max(0.0) as u32).min(height);
            let y1 = (((top - min.y) / py).ceil().max(0.0) as u32).min(height);
            for y in y0..y1 {
                for x in x0..x1 {
                    let p = at(x, y);
                    let side = |u: DVec2, v: DVec2| (v - u).perp_dot(p - u) >= -1e-12 * size.max_element().powi(2);
                    if side(a, b) && side(b, c) && side(c, a) {
                        covered[(y * width + x) as usize] = true;
                    }
                }
            }
        }
        let mut missed = 0;
        for &(x, y) in &opaque {
            if covered[(y * width + x) as usize] {
                continue;
            }
            missed += 1;
            let p = at(x, y);
            prop_assert!(
                !cage.contains(p) || cage.closest_boundary_point(p).distance <= allowance,
                "opaque pixel ({x}, {y}) at {p}, {} inside the cage (allowed {allowance}), is not drawn",
                cage.closest_boundary_point(p).distance
            );
        }
        // The finding counts exactly the pixels left out.
        prop_assert_eq!(mesh.cut_off.map_or(0, |c| c.pixels), missed);
    }
}
