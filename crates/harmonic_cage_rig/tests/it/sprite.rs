//! Sprite meshes: the opaque part of an image, tessellated inside the cage.

use glam::{DVec2, Vec2};
use harmonic_cage::{Cage, check_rest};
use harmonic_cage_rig::{AlphaMask, Limits, SpriteError, SpriteSpec, tessellate};

/// An `n x n` image, opaque inside a disc of radius `n / 3` around the centre.
fn disc(n: u32) -> AlphaMask {
    let alpha = (0..n * n)
        .map(|k| {
            let (x, y) = ((k % n) as f32 + 0.5, (k / n) as f32 + 0.5);
            let d = Vec2::new(x, y).distance(Vec2::splat(n as f32 / 2.0));
            if d < n as f32 / 3.0 { 255 } else { 0 }
        })
        .collect();
    AlphaMask::new(n, n, alpha).unwrap()
}

fn spec(spacing: f32) -> SpriteSpec {
    SpriteSpec {
        image: "disc.png".into(),
        size: (2.0, 2.0),
        center: (0.0, 0.0),
        spacing,
        threshold: 0.5,
        rect: None,
    }
}

/// A U-shaped cage over the image: the gap between its legs cuts through the disc.
fn u_cage() -> Cage {
    Cage::new(
        [
            [-1.0, -1.0],
            [-0.1, -1.0],
            [-0.1, 0.5],
            [0.1, 0.5],
            [0.1, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
        ]
        .map(DVec2::from),
    )
    .unwrap()
}

#[test]
fn the_mesh_covers_the_opaque_part_and_stays_inside_the_cage() {
    let cage = u_cage();
    let mask = disc(64);
    let mesh = tessellate(&cage, &mask, &spec(0.05), &Limits::default()).unwrap();
    let rest: Vec<DVec2> = mesh.positions.iter().map(|p| p.as_dvec2()).collect();
    assert!(
        check_rest(&cage, &rest, &mesh.triangles).is_empty(),
        "inside, no edge leaves"
    );
    assert_eq!(mesh.uvs.len(), mesh.positions.len());
    assert!(mesh.uvs.iter().flatten().all(|c| (0.0..=1.0).contains(c)));
    // Counter-clockwise triangles, none degenerate.
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        assert!((b - a).perp_dot(c - a) > 0.0);
    }
    // Every opaque pixel well inside the cage (farther than two cells from its boundary) is covered.
    let covered = |p: Vec2| {
        mesh.triangles.iter().any(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            [(a, b), (b, c), (c, a)]
                .iter()
                .all(|(u, v)| (*v - *u).perp_dot(p - *u) >= -1e-6)
        })
    };
    let mut checked = 0;
    for y in 0..64 {
        for x in 0..64 {
            if mask.alpha(x, y) < 128 {
                continue;
            }
            let p = Vec2::new((x as f32 + 0.5) / 32.0 - 1.0, 1.0 - (y as f32 + 0.5) / 32.0);
            let boundary = cage.closest_boundary_point(p.as_dvec2()).distance;
            if cage.contains(p.as_dvec2()) && boundary > 0.1 {
                assert!(covered(p), "opaque pixel ({x}, {y}) at {p} is not covered");
                checked += 1;
            }
        }
    }
    assert!(checked > 500, "{checked}");
    // Nothing is meshed where the image is transparent (beyond a cell of the disc).
    for p in &mesh.positions {
        assert!(p.length() < 2.0 / 3.0 + 0.1, "{p} is far outside the disc");
    }
}

#[test]
fn a_spacing_that_does_not_divide_the_image_keeps_the_mesh_on_it() {
    let mesh = tessellate(&u_cage(), &disc(64), &spec(0.3), &Limits::default()).unwrap();
    assert!(mesh.uvs.iter().flatten().all(|c| (0.0..=1.0).contains(c)));
    assert!(
        mesh.positions
            .iter()
            .all(|p| p.x.abs() <= 1.0 && p.y.abs() <= 1.0)
    );
}

#[test]
fn huge_sizes_and_tiny_spacings_are_refused_not_overflowed() {
    let cage = u_cage();
    let mask = disc(8);
    for (size, spacing) in [
        ((1e30, 1e30), 1.0),
        ((2.0, 2.0), 1e-30),
        ((f32::MAX, 1.0), 1e-3),
    ] {
        let spec = SpriteSpec {
            size,
            spacing,
            ..spec(0.1)
        };
        assert!(matches!(
            tessellate(&cage, &mask, &spec, &Limits::default()),
            Err(SpriteError::TooFine { .. })
        ));
    }
}

#[test]
fn bad_sprites_are_typed_errors() {
    let cage = u_cage();
    let mask = disc(16);
    assert!(matches!(
        tessellate(&cage, &mask, &spec(0.0), &Limits::default()),
        Err(SpriteError::BadSetting {
            setting: "spacing",
            ..
        })
    ));
    assert!(matches!(
        tessellate(&cage, &mask, &spec(1e-5), &Limits::default()),
        Err(SpriteError::TooFine { .. })
    ));
    let clear = AlphaMask::new(4, 4, vec![0; 16]).unwrap();
    assert_eq!(
        tessellate(&cage, &clear, &spec(0.1), &Limits::default()),
        Err(SpriteError::Empty)
    );
    // Not a PNG at all: named as no image format, the words the plugin uses too.
    assert!(matches!(
        AlphaMask::from_png(b"not a png", &Limits::default()),
        Err(SpriteError::Image(
            harmonic_cage_rig::ImageError::Unrecognised
        ))
    ));
    // A PNG's signature with a broken header after it: a decoding error.
    let mut damaged = b"\x89PNG\r\n\x1a\n".to_vec();
    damaged.extend_from_slice(b"garbage after the signature");
    assert!(matches!(
        AlphaMask::from_png(&damaged, &Limits::default()),
        Err(SpriteError::Image(harmonic_cage_rig::ImageError::Decode(_)))
    ));
    assert!(AlphaMask::new(2, 2, vec![0; 3]).is_none());
}

#[test]
fn the_shipped_character_png_decodes() {
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/character.png"
    ))
    .unwrap();
    let mask = AlphaMask::from_png(&bytes, &Limits::default()).unwrap();
    assert_eq!((mask.width(), mask.height()), (200, 300));
    // Transparent corner, opaque torso (the image centre).
    assert_eq!(mask.alpha(0, 0), 0);
    assert_eq!(mask.alpha(100, 110), 255);
}

/// `mask` pasted into a transparent `width x height` sheet at `(x, y)`.
fn sheet(mask: &AlphaMask, width: u32, height: u32, (x, y): (u32, u32)) -> AlphaMask {
    let mut alpha = vec![0u8; (width * height) as usize];
    for j in 0..mask.height() {
        for i in 0..mask.width() {
            alpha[((y + j) * width + x + i) as usize] = mask.alpha(i, j);
        }
    }
    AlphaMask::new(width, height, alpha).unwrap()
}

#[test]
fn a_rect_of_a_sheet_makes_the_mesh_of_that_part_with_uvs_into_the_sheet() {
    // The disc alone, and the disc at many places in bigger sheets: the same mesh, and UVs that
    // land on the same pixels of the sheet.
    let cage = u_cage();
    let part = disc(32);
    let alone = tessellate(&cage, &part, &spec(0.07), &Limits::default()).unwrap();
    for (width, height, at) in [
        (32, 32, (0, 0)),
        (64, 32, (32, 0)),
        (100, 77, (13, 40)),
        (33, 200, (1, 168)),
    ] {
        let sheet = sheet(&part, width, height, at);
        let in_sheet = SpriteSpec {
            rect: Some((at.0, at.1, 32, 32)),
            ..spec(0.07)
        };
        let mesh = tessellate(&cage, &sheet, &in_sheet, &Limits::default()).unwrap();
        assert_eq!(
            mesh.positions, alone.positions,
            "{width} x {height} at {at:?}"
        );
        assert_eq!(mesh.triangles, alone.triangles);
        for (uv, own) in mesh.uvs.iter().zip(&alone.uvs) {
            let pixel = [uv[0] * width as f32, uv[1] * height as f32];
            let expected = [at.0 as f32 + own[0] * 32.0, at.1 as f32 + own[1] * 32.0];
            for k in 0..2 {
                assert!(
                    (pixel[k] - expected[k]).abs() < 1e-3,
                    "{pixel:?} vs {expected:?}"
                );
            }
        }
        // The rest of the sheet is transparent: a part of it beside the disc is empty.
        if at.0 >= 32 {
            let beside = SpriteSpec {
                rect: Some((0, at.1, 32, 32)),
                ..spec(0.07)
            };
            assert_eq!(
                tessellate(&cage, &sheet, &beside, &Limits::default()),
                Err(SpriteError::Empty)
            );
        }
    }
}

#[test]
fn a_rect_outside_its_image_is_refused() {
    let cage = u_cage();
    let mask = disc(16);
    for rect in [
        (0, 0, 17, 16),
        (1, 0, 16, 16),
        (0, 16, 16, 1),
        (0, 0, 0, 16),
        (0, 0, 16, 0),
        (u32::MAX, 0, 2, 2),
        (0, u32::MAX - 1, 1, 5),
    ] {
        let spec = SpriteSpec {
            rect: Some(rect),
            ..spec(0.1)
        };
        assert_eq!(
            tessellate(&cage, &mask, &spec, &Limits::default()),
            Err(SpriteError::RectOutside {
                rect,
                width: 16,
                height: 16
            }),
            "{rect:?}"
        );
    }
}

/// A sprite whose side is a whole number of spacings only up to f32 rounding (160 over a
/// spacing of 160 / 48) gets no last row of cells without height, which the mesh check would
/// refuse as triangles with no area: swept over sides and spacings, with the art filling the
/// image to its border.
#[test]
fn a_spacing_that_divides_the_side_up_to_rounding_makes_no_empty_row() {
    let png = {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, 12, 16);
        encoder.set_color(png::ColorType::Rgba);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&[255; 12 * 16 * 4]).unwrap();
        writer.finish().unwrap();
        out
    };
    for (w, h) in [
        (120.0f32, 160.0f32),
        (200.0, 300.0),
        (7.0, 13.0),
        (1000.0, 999.0),
    ] {
        for k in [7u32, 13, 33, 48, 49, 64] {
            let spacing = w.max(h) / k as f32;
            let text = format!(
                "(cage: [({x0}, {y0}), ({x1}, {y0}), ({x1}, {y1}), ({x0}, {y1})], \
                 sprite: (image: \"a.png\", size: ({w}, {h}), spacing: {spacing}), \
                 solver: (method: MeanValue))",
                x0 = -w,
                x1 = w,
                y0 = -h,
                y1 = h
            );
            let rig = crate::common::load_with_image(&text, Some(&png))
                .unwrap_or_else(|e| panic!("{w} x {h}, spacing {spacing}: {e}"));
            assert!(!rig.triangles.is_empty());
        }
    }
}

/// A cage that cuts a corner off the art: the pixels left out are counted exactly (against an
/// independent count of the centres past the cut, or within the mesh's inset of it) and reported
/// as a note, where they are.
#[test]
fn opaque_pixels_outside_the_cage_are_a_finding() {
    let png = {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, 12, 16);
        encoder.set_color(png::ColorType::Rgba);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&[255; 12 * 16 * 4]).unwrap();
        writer.finish().unwrap();
        out
    };
    for cut in [10.3f32, 8.6, 6.2, 12.7] {
        let text = format!(
            "(cage: [(-6.5, -8.5), (6.5, -8.5), (6.5, {a}), ({b}, 8.5), (-6.5, 8.5)], \
             sprite: (image: \"a.png\", size: (12.0, 16.0), spacing: 1.0), \
             solver: (method: MeanValue))",
            a = cut - 6.5,
            b = cut - 8.5
        );
        let rig = crate::common::load_with_image(&text, Some(&png)).unwrap();
        let expected = (0..16)
            .flat_map(|py| (0..12).map(move |px| (px, py)))
            .filter(|&(px, py)| {
                // Past the cut, or nearer it than the mesh's inset (a quarter of the spacing).
                let reach = harmonic_cage_rig::SPRITE_INSET as f32 * std::f32::consts::SQRT_2;
                (-6.0 + px as f32 + 0.5) + (8.0 - py as f32 - 0.5) > cut - reach
            })
            .count();
        let found: Vec<_> = rig
            .findings()
            .into_iter()
            .filter(|f| matches!(f, harmonic_cage_rig::Finding::CutOff(_)))
            .collect();
        assert_eq!(found.len(), 1, "cut {cut}");
        let harmonic_cage_rig::Finding::CutOff(c) = &found[0] else {
            unreachable!()
        };
        assert_eq!((c.pixels, c.opaque), (expected, 12 * 16), "cut {cut}");
        assert!(
            c.max.x + c.max.y > cut && c.min.x >= -6.0 && c.max.y <= 8.0,
            "{c:?}"
        );
        assert!(!found[0].is_problem());
        assert!(
            found[0]
                .to_string()
                .starts_with(&format!("sprite: {expected} of its 192 opaque pixels")),
            "{}",
            found[0]
        );
    }
}
