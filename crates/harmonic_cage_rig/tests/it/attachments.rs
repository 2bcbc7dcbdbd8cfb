//! Attachments: other pictures a sprite shows. Swept over generated pictures (blobs in random
//! places, in pieces, touching the border) as separate images and as `rect`s of a sheet: the
//! one mesh draws every opaque pixel of every picture, and each attachment's uv map takes a mesh
//! vertex to the same spot of its picture. Then each way a file can get them wrong.

use std::collections::BTreeMap;

use glam::Vec2;
use harmonic_cage_rig::{AlphaMask, CageFileError, Limits, Masks, Rig, parse};
use proptest::prelude::*;

/// Blobs (discs) in unit coordinates over a picture.
fn blobs() -> impl Strategy<Value = Vec<((f64, f64), f64)>> {
    proptest::collection::vec(((-0.1f64..1.1, -0.1f64..1.1), 0.05f64..0.3), 1..4)
}

/// `sheet` (`width x height` alpha) with `blobs` painted opaque into `rect`.
fn paint(sheet: &mut [u8], width: u32, rect: (u32, u32, u32, u32), blobs: &[((f64, f64), f64)]) {
    for y in 0..rect.3 {
        for x in 0..rect.2 {
            let u = (x as f64 + 0.5) / rect.2 as f64;
            let v = (y as f64 + 0.5) / rect.3 as f64;
            if blobs
                .iter()
                .any(|&((cu, cv), r)| (u - cu).hypot(v - cv) < r)
            {
                sheet[((rect.1 + y) * width + rect.0 + x) as usize] = 255;
            }
        }
    }
}

fn inside_triangle(p: Vec2, [a, b, c]: [Vec2; 3]) -> bool {
    let side = |a: Vec2, b: Vec2| (b - a).perp_dot(p - a);
    let (d0, d1, d2) = (side(a, b), side(b, c), side(c, a));
    let eps = 1e-4;
    (d0 >= -eps && d1 >= -eps && d2 >= -eps) || (d0 <= eps && d1 <= eps && d2 <= eps)
}

/// A rig file: a sprite of `size` world units (`rect` of its sheet, if any), a cage well
/// around it, and `attachments` (RON map entries).
fn file(size: (f32, f32), rect: Option<(u32, u32, u32, u32)>, attachments: &str) -> String {
    let (w, h) = (size.0 * 0.6, size.1 * 0.6);
    let rect = rect.map_or(String::new(), |r| format!(", rect: {r:?}"));
    format!(
        "(cage: [({}, {}), ({w}, {}), ({w}, {h}), ({}, {h})], \
          sprite: (image: \"sheet.png\", size: ({}, {}), spacing: {}{rect}), \
          solver: (method: MeanValue), attachments: {{ {attachments} }})",
        -w,
        -h,
        -h,
        -w,
        size.0,
        size.1,
        size.0.max(size.1) / 9.0,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// A sheet holding the sprite's picture and one attachment side by side, and a second
    /// attachment in an image of its own: every opaque pixel of all three lies in a triangle of
    /// the one mesh, and each attachment's uv map takes every mesh vertex to the same place in
    /// its picture as in the sprite's.
    #[test]
    fn one_mesh_draws_every_picture_whole(
        own in blobs(),
        fist in blobs(),
        glove in blobs(),
        (width, height) in (12u32..40, 12u32..40),
        unit in 0.1f32..3.0,
    ) {
        let sheet_w = 2 * width + 3;
        let sheet_h = height + 5;
        let mut sheet = vec![0u8; (sheet_w * sheet_h) as usize];
        let own_rect = (1, 2, width, height);
        let fist_rect = (width + 2, 3, width, height);
        paint(&mut sheet, sheet_w, own_rect, &own);
        paint(&mut sheet, sheet_w, fist_rect, &fist);
        let mut glove_alpha = vec![0u8; (width * height) as usize];
        paint(&mut glove_alpha, width, (0, 0, width, height), &glove);
        // One blob always in the sprite's own picture, so it has a mesh of its own to cut.
        paint(&mut sheet, sheet_w, own_rect, &[((0.5, 0.5), 0.2)]);
        let size = (width as f32 * unit, height as f32 * unit);
        let text = file(
            size,
            Some(own_rect),
            &format!("\"fist\": (rect: {fist_rect:?}), \"glove\": (image: \"glove.png\")"),
        );
        let masks = Masks {
            sprite: AlphaMask::new(sheet_w, sheet_h, sheet.clone()),
            attachments: BTreeMap::from([(
                "glove".to_string(),
                AlphaMask::new(width, height, glove_alpha.clone()).unwrap(),
            )]),
        };
        let rig = Rig::from_file_with_masks(
            "t.cage.ron",
            parse("t.cage.ron", &text).unwrap(),
            &masks,
            &Limits::default(),
        )
        .unwrap();
        prop_assert!(rig.cut_off.is_none(), "{:?}", rig.cut_off);
        let triangles: Vec<[Vec2; 3]> = rig
            .triangles
            .iter()
            .map(|t| t.map(|v| rig.positions[v as usize]))
            .collect();
        // A picture's pixel (x, y) of the sprite's rect, in world units (y up, centred).
        let world = |x: u32, y: u32| {
            Vec2::new(
                -size.0 / 2.0 + (x as f32 + 0.5) * unit,
                size.1 / 2.0 - (y as f32 + 0.5) * unit,
            )
        };
        let pictures: [(&str, &dyn Fn(u32, u32) -> u8); 3] = [
            ("own", &|x, y| sheet[((own_rect.1 + y) * sheet_w + own_rect.0 + x) as usize]),
            ("fist", &|x, y| sheet[((fist_rect.1 + y) * sheet_w + fist_rect.0 + x) as usize]),
            ("glove", &|x, y| glove_alpha[(y * width + x) as usize]),
        ];
        for (name, alpha) in pictures {
            for y in 0..height {
                for x in 0..width {
                    if alpha(x, y) < 128 {
                        continue;
                    }
                    let p = world(x, y);
                    prop_assert!(
                        triangles.iter().any(|&t| inside_triangle(p, t)),
                        "{name}'s opaque pixel ({x}, {y}) at {p} is drawn by no triangle"
                    );
                }
            }
        }
        // The uv maps: a vertex's place in the sprite's picture, in pixels, is its place in
        // the attachment's picture.
        let uvs = rig.uvs.as_ref().unwrap();
        for (name, origin, image_size) in [
            ("fist", (fist_rect.0, fist_rect.1), (sheet_w, sheet_h)),
            ("glove", (0, 0), (width, height)),
        ] {
            let map = rig.attachments[name].uv;
            for uv in uvs {
                let here = Vec2::from(*uv) * Vec2::new(sheet_w as f32, sheet_h as f32)
                    - Vec2::new(own_rect.0 as f32, own_rect.1 as f32);
                let there = Vec2::from(map.apply(*uv))
                    * Vec2::new(image_size.0 as f32, image_size.1 as f32)
                    - Vec2::new(origin.0 as f32, origin.1 as f32);
                prop_assert!(
                    here.distance(there) < 1e-3,
                    "{name}: uv {uv:?} is at {here} in the picture, {there} in the attachment"
                );
            }
        }
        prop_assert_eq!(&rig.attachments["fist"].image, "sheet.png");
        prop_assert_eq!(&rig.attachments["glove"].image, "glove.png");
    }
}

/// `text`'s error, read with a 10 x 10 sheet (a 10 x 8 picture at its top when `rect` is
/// given) and the attachment images `images` of their sizes.
fn refused(text: &str, images: &[(&str, (u32, u32))]) -> String {
    let masks = Masks {
        sprite: AlphaMask::new(10, 10, vec![255; 100]),
        attachments: images
            .iter()
            .map(|&(name, (w, h))| {
                let mask = AlphaMask::new(w, h, vec![255; (w * h) as usize]).unwrap();
                (name.to_string(), mask)
            })
            .collect(),
    };
    let parsed = match parse("t.cage.ron", text) {
        Ok(parsed) => parsed,
        Err(e) => return e.to_string(),
    };
    match Rig::from_file_with_masks("t.cage.ron", parsed, &masks, &Limits::default()) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => {
            if let CageFileError::Attachment { attachment, .. } = &e {
                assert!(!attachment.is_empty());
            }
            e.to_string()
        }
    }
}

const CAGE: &str = "cage: [(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, 9.0)]";

fn sprite(rect: &str) -> String {
    format!("sprite: (image: \"s.png\", size: (10.0, 8.0), spacing: 2.0{rect})")
}

#[test]
fn each_malformed_attachment_is_refused_by_name() {
    let own = sprite(", rect: (0, 0, 10, 8)");
    let cases = [
        (
            format!("({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 2, 10, 9))}})"),
            vec![],
            "attachment `a`: `rect` (0, 2, 10, 9) (x, y, width, height) does not fit in the \
             sprite's 10 x 10 pixel image",
        ),
        (
            format!("({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 1, 9, 8))}})"),
            vec![],
            "attachment `a`: `rect` is 9 x 8 pixels, the sprite's picture 10 x 8",
        ),
        (
            format!("({CAGE}, {own}, attachments: {{\"a\": (image: \"a.png\")}})"),
            vec![("a", (10, 10))],
            "attachment `a`: its image `a.png` is 10 x 10 pixels, the sprite's picture 10 x 8",
        ),
        (
            format!("({CAGE}, {own}, attachments: {{\"a\": (image: \"a.png\")}})"),
            vec![],
            "attachment `a`: its image `a.png` was not read",
        ),
        (
            format!("({CAGE}, {own}, attachments: {{\"a\": ()}})"),
            vec![],
            "attachment `a`: give exactly one of `image`",
        ),
        (
            format!(
                "({CAGE}, {own}, attachments: {{\"a\": (image: \"a.png\", rect: (0, 0, 10, 8))}})"
            ),
            vec![("a", (10, 8))],
            "attachment `a`: give exactly one of `image`",
        ),
        (
            format!(
                "({CAGE}, mesh: (positions: [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], \
                 triangles: [(0, 1, 2)]), attachments: {{\"a\": (rect: (0, 0, 10, 8))}})"
            ),
            vec![],
            "attachment `a`: attachments are other pictures of a `sprite`",
        ),
        (
            format!(
                "({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 2, 10, 8))}}, clips: {{\"c\": \
                 (keys: [(time: 0.0, pose: [(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, \
                 9.0)])], attachment: [(time: 0.0, name: Some(\"b\"))])}})"
            ),
            vec![],
            "clip `c`: attachment key 0 names `b`, which is no attachment of the file (its \
             attachments: `a`)",
        ),
        (
            format!(
                "({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 2, 10, 8))}}, clips: {{\"c\": \
                 (keys: [(time: 0.0, pose: [(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, \
                 9.0)])], attachment: [(time: 0.5, name: None), (time: 0.2, name: Some(\"a\"))])}})"
            ),
            vec![],
            "clip `c`: attachment key 1 time 0.2 is not finite and increasing",
        ),
        (
            format!(
                "({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 2, 10, 8)), \"a\": (rect: \
                 (0, 2, 10, 8))}})"
            ),
            vec![],
            "`a` is named twice",
        ),
    ];
    for (text, images, expected) in cases {
        let error = refused(&text, &images);
        assert!(
            error.contains(expected),
            "{text}\n  said: {error}\n  expected: {expected}"
        );
    }
}

/// A clip keys pictures by time (stepped, wrapped with a looping clip); before its first key,
/// and in a clip without keys, the skin chooses, and a skin the rig has no attachment for
/// leaves its own picture.
#[test]
fn clip_keys_win_over_the_skin_and_the_skin_over_the_own_picture() {
    let own = sprite(", rect: (0, 0, 10, 8)");
    let pose = "[(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, 9.0)]";
    let text = format!(
        "({CAGE}, {own}, attachments: {{\"a\": (rect: (0, 2, 10, 8)), \"b\": (rect: (0, 1, 10, \
         8))}}, clips: {{\"c\": (looping: true, keys: [(time: 0.0, pose: {pose}), (time: 1.0, \
         pose: {pose})], attachment: [(time: 0.25, name: Some(\"a\")), (time: 0.5, name: None), \
         (time: 0.75, name: Some(\"b\"))]), \"plain\": (keys: [(time: 0.0, pose: {pose})])}})"
    );
    let masks = Masks {
        sprite: AlphaMask::new(10, 10, vec![255; 100]),
        attachments: BTreeMap::new(),
    };
    let rig = Rig::from_file_with_masks(
        "t.cage.ron",
        parse("t.cage.ron", &text).unwrap(),
        &masks,
        &Limits::default(),
    )
    .unwrap();
    let clip = &rig.clips["c"];
    for k in 0..=40 {
        let t = k as f32 * 0.05 - 0.5;
        let local = t.rem_euclid(1.0);
        let keyed = clip.attachment_at(t);
        let expected = match local {
            l if l < 0.25 => None,
            l if l < 0.5 => Some(Some("a")),
            l if l < 0.75 => Some(None),
            _ => Some(Some("b")),
        };
        assert_eq!(keyed, expected, "t = {t}");
        for skin in [None, Some("b"), Some("hat")] {
            let shown = rig.shown(keyed, skin);
            let expected = match expected {
                Some(keyed) => keyed,
                None => skin.filter(|s| *s == "b"),
            };
            assert_eq!(shown, expected, "t = {t}, skin {skin:?}");
        }
    }
    assert_eq!(rig.clips["plain"].attachment_at(0.3), None);
    assert_eq!(rig.shown(None, Some("a")), Some("a"));
}
