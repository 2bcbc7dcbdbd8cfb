//! Cages traced from generated pictures the tracer was not tuned to: random blobs, U shapes and
//! figures with legs a few pixels apart, rings, scattered pieces, one-pixel features, art
//! touching the image's border. Every cage must be a simple polygon of at most the asked
//! vertices that encloses every opaque pixel, and keep every gap wider than it reports as a
//! notch.

use glam::DVec2;
use harmonic_cage::Cage;
use harmonic_cage_rig::{AlphaMask, TraceSettings, TracedCage, trace};
use proptest::prelude::*;

/// A picture of `width x height` with the pixels `opaque` says.
fn picture(width: u32, height: u32, opaque: impl Fn(f64, f64) -> bool) -> AlphaMask {
    let alpha = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| {
            if opaque(x as f64 + 0.5, y as f64 + 0.5) {
                255
            } else {
                0
            }
        })
        .collect();
    AlphaMask::new(width, height, alpha).unwrap()
}

/// Winding number of `polygon` around `p`, or `None` when `p` is on an edge.
fn winding(polygon: &[DVec2], p: DVec2) -> Option<i32> {
    let n = polygon.len();
    let mut wn = 0;
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        let cross = (b - a).perp_dot(p - a);
        let within = p.x >= a.x.min(b.x)
            && p.x <= a.x.max(b.x)
            && p.y >= a.y.min(b.y)
            && p.y <= a.y.max(b.y);
        if cross == 0.0 && within {
            return None;
        }
        if a.y <= p.y {
            if b.y > p.y && cross > 0.0 {
                wn += 1;
            }
        } else if b.y <= p.y && cross < 0.0 {
            wn -= 1;
        }
    }
    Some(wn)
}

/// Checks the cage's promises on `mask`.
fn check(mask: &AlphaMask, settings: &TraceSettings) -> Result<TracedCage, String> {
    let cage = trace(mask, settings).map_err(|e| e.to_string())?;
    let v = &cage.vertices;
    if v.len() > settings.max_vertices || v.len() < 3 {
        return Err(format!(
            "{} vertices for a budget of {}",
            v.len(),
            settings.max_vertices
        ));
    }
    Cage::new(v.iter().copied()).map_err(|e| format!("not a simple polygon: {e}: {v:?}"))?;
    // Counter-clockwise in a y-up world: clockwise in these y-down pixel coordinates.
    let area: f64 = (0..v.len())
        .map(|i| v[i].perp_dot(v[(i + 1) % v.len()]))
        .sum();
    if area >= 0.0 {
        return Err(format!("clockwise in the world: {v:?}"));
    }
    for y in 0..mask.height() {
        for x in 0..mask.width() {
            if mask.alpha(x, y) < 128 {
                continue;
            }
            for corner in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                let p = DVec2::new(x as f64 + corner.0, y as f64 + corner.1);
                if winding(v, p) == Some(0) {
                    return Err(format!("opaque pixel ({x}, {y}) is outside at {p}: {v:?}"));
                }
            }
        }
    }
    if !(cage.area_ratio.is_finite() && cage.area_ratio >= 1.0) {
        return Err(format!("area ratio {}", cage.area_ratio));
    }
    Ok(cage)
}

fn outside(cage: &TracedCage, p: DVec2) -> bool {
    winding(&cage.vertices, p) == Some(0)
}

#[test]
fn a_u_keeps_its_gap_as_a_notch_at_every_width_past_the_reported_one() {
    for gap in 8..=24 {
        for offset in [0.0, 0.3, 0.5, 0.8] {
            // Two legs 20 pixels wide, joined at the top, `gap` apart, shifted by a sub-pixel.
            let left = 10.0 + offset;
            let mask = picture(96, 100, |x, y| {
                let legs = (x >= left && x < left + 20.0)
                    || (x >= left + 20.0 + gap as f64 && x < left + 40.0 + gap as f64);
                let top =
                    (10.0..35.0).contains(&y) && (left..left + 40.0 + gap as f64).contains(&x);
                (legs && (10.0..90.0).contains(&y)) || top
            });
            let cage = check(&mask, &TraceSettings::default()).unwrap();
            assert!(
                cage.notch_width <= 8.0,
                "gap {gap}: notch width {}",
                cage.notch_width
            );
            let middle = DVec2::new(left + 20.0 + gap as f64 / 2.0, 70.0);
            assert!(
                outside(&cage, middle),
                "gap {gap} offset {offset}: the gap is filled: {:?}",
                cage.vertices
            );
        }
    }
}

#[test]
fn a_slit_narrower_than_the_gap_setting_is_closed_over() {
    // Legs one pixel apart: the closing fills it, no notch for the slit.
    let mask = picture(64, 80, |x, y| {
        (5.0..59.0).contains(&x) && (5.0..75.0).contains(&y) && !(31.0..32.0).contains(&x)
            || ((5.0..59.0).contains(&x) && (5.0..20.0).contains(&y))
    });
    let cage = check(&mask, &TraceSettings::default()).unwrap();
    assert!(
        !outside(&cage, DVec2::new(31.5, 60.0)),
        "{:?}",
        cage.vertices
    );
    // The margin's staircase at the corners costs no vertices: a box with its corners cut.
    assert!(cage.vertices.len() <= 10, "{:?}", cage.vertices);
}

#[test]
fn holes_pieces_single_pixels_and_the_border() {
    let cases: Vec<(&str, AlphaMask)> = vec![
        (
            "ring",
            picture(80, 80, |x, y| {
                let r = ((x - 40.0).powi(2) + (y - 40.0).powi(2)).sqrt();
                (20.0..35.0).contains(&r)
            }),
        ),
        (
            "pieces",
            picture(120, 60, |x, y| {
                ((x - 20.0).powi(2) + (y - 30.0).powi(2) < 150.0)
                    || ((x - 100.0).powi(2) + (y - 15.0).powi(2) < 40.0)
                    || (60.0..62.0).contains(&x) && (50.0..51.0).contains(&y)
            }),
        ),
        ("single pixel", picture(9, 9, |x, y| x == 4.5 && y == 4.5)),
        (
            "one-pixel line",
            picture(50, 50, |x, y| (x - y).abs() < 0.6),
        ),
        ("full image", picture(30, 20, |_, _| true)),
        (
            "touching the border",
            picture(40, 40, |x, y| {
                x < 10.0 || y > 35.0 || (x - 40.0).powi(2) + y * y < 200.0
            }),
        ),
        (
            "checkerboard",
            picture(24, 24, |x, y| ((x as i32) + (y as i32)) % 2 == 0),
        ),
    ];
    for (name, mask) in cases {
        for max_vertices in [4, 6, 12, 24, 64] {
            let settings = TraceSettings {
                max_vertices,
                ..Default::default()
            };
            let cage =
                check(&mask, &settings).unwrap_or_else(|e| panic!("{name}, {max_vertices}: {e}"));
            if name == "pieces" {
                assert_eq!((cage.pieces, cage.bridges), (3, 2), "{name}");
            }
            if name == "ring" {
                assert_eq!(cage.holes, 1, "{name}");
            }
        }
    }
}

#[test]
fn nothing_opaque_and_bad_settings_are_named() {
    let empty = picture(8, 8, |_, _| false);
    assert_eq!(
        trace(&empty, &TraceSettings::default())
            .unwrap_err()
            .to_string(),
        "no pixel has alpha at or above the threshold 0.5: nothing to trace"
    );
    let one = picture(8, 8, |_, _| true);
    for (settings, words) in [
        (
            TraceSettings {
                max_vertices: 3,
                ..Default::default()
            },
            "`max_vertices` must be from 4 to 4096, got 3",
        ),
        (
            TraceSettings {
                margin: f64::NAN,
                ..Default::default()
            },
            "`margin` must be from 0 to 256 pixels, got NaN",
        ),
        (
            TraceSettings {
                threshold: 2.0,
                ..Default::default()
            },
            "`threshold` must be from 0 to 1, got 2",
        ),
    ] {
        assert_eq!(trace(&one, &settings).unwrap_err().to_string(), words);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random blobs (unions of discs) and random humanoids (a head, a body, two legs a random
    /// gap apart, arms), at random sizes, margins and budgets.
    #[test]
    fn random_pictures_give_valid_enclosing_cages(
        discs in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 1.0f64..18.0), 1..7),
        width in 8u32..90,
        height in 8u32..90,
        margin in 0.0f64..4.0,
        max_vertices in 4usize..40,
    ) {
        let (w, h) = (width as f64, height as f64);
        let mask = picture(width, height, |x, y| {
            discs.iter().any(|&(cx, cy, r)| (x - cx * w).powi(2) + (y - cy * h).powi(2) < r * r)
        });
        if (0..height).all(|y| (0..width).all(|x| mask.alpha(x, y) == 0)) {
            return Ok(());
        }
        let settings = TraceSettings { margin, max_vertices, ..Default::default() };
        check(&mask, &settings).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn humanoids_get_a_notch_between_their_legs(
        gap in 9.0f64..20.0,
        leg in 8.0f64..16.0,
        arms in any::<bool>(),
        offset in 0.0f64..1.0,
    ) {
        let cx = 60.0 + offset;
        let mask = picture(120, 160, |x, y| {
            let head = (x - cx).powi(2) + (y - 20.0).powi(2) < 144.0;
            let body = (x - cx).abs() < leg + gap / 2.0 && (32.0..90.0).contains(&y);
            let legs = (90.0..150.0).contains(&y)
                && ((x - cx).abs() >= gap / 2.0 && (x - cx).abs() < gap / 2.0 + leg);
            let arm = arms && (40.0..48.0).contains(&y) && (x - cx).abs() < 55.0;
            head || body || legs || arm
        });
        let cage = check(&mask, &TraceSettings::default()).map_err(TestCaseError::fail)?;
        if cage.notch_width < gap {
            prop_assert!(outside(&cage, DVec2::new(cx, 125.0)), "legs joined: {:?}", cage.vertices);
        }
    }
}

/// Past the working size the tracer works on blocks of pixels: still every opaque pixel
/// enclosed (single pixels among them, and art touching the border), the budget kept, and a
/// wide gap still a notch.
#[test]
fn a_large_picture_is_traced_on_blocks_and_still_encloses_every_pixel() {
    for (width, height) in [(1100u32, 700u32), (513, 1600)] {
        let (w, h) = (width as f64, height as f64);
        let mask = picture(width, height, |x, y| {
            let legs =
                y > 0.3 * h && ((x - 0.3 * w).abs() < 0.1 * w || (x - 0.7 * w).abs() < 0.1 * w);
            let top = y <= 0.3 * h && (0.2 * w..0.8 * w).contains(&x) && y > 0.05 * h;
            let speck = (x - 3.5).abs() < 0.1 && (y - 5.5).abs() < 0.1;
            legs || top || speck
        });
        let cage = check(&mask, &TraceSettings::default()).unwrap();
        assert!(
            outside(&cage, DVec2::new(0.5 * w, 0.8 * h)),
            "{width} x {height}: {:?}",
            cage.vertices
        );
    }
}
