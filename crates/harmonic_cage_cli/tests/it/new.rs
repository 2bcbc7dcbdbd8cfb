//! `harmonic-cage new` on pictures made for the test: a rig file that validates, the notch
//! between two legs kept and reported, a preview written, and its refusals.

use std::path::Path;

use crate::commands::{run, scratch, stderr};

/// An RGBA PNG of `width x height`, opaque where `opaque` says.
fn write_png(path: &Path, width: u32, height: u32, opaque: impl Fn(u32, u32) -> bool) {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    let mut writer = encoder.write_header().unwrap();
    let pixels: Vec<u8> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .flat_map(|(x, y)| {
            if opaque(x, y) {
                [90, 120, 200, 255]
            } else {
                [0, 0, 0, 0]
            }
        })
        .collect();
    writer.write_image_data(&pixels).unwrap();
    writer.finish().unwrap();
    std::fs::write(path, out).unwrap();
}

#[test]
fn new_traces_a_picture_into_a_rig_that_validates_and_keeps_the_legs_apart() {
    let dir = scratch("new");
    let art = dir.join("art");
    std::fs::create_dir(&art).unwrap();
    // Two legs 30 pixels apart under a body, touching the image's bottom edge.
    write_png(&art.join("walker.png"), 120, 160, |x, y| {
        let body = (20..100).contains(&x) && (10..70).contains(&y);
        let legs = (70..160).contains(&y) && ((20..45).contains(&x) || (75..100).contains(&x));
        body || legs
    });
    let rig = dir.join("walker.cage.ron");
    let out = run(&[
        "new",
        art.join("walker.png").to_str().unwrap(),
        "--out",
        rig.to_str().unwrap(),
        "--vertices",
        "12",
    ]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("cage vertices around 9300 opaque pixels"),
        "{text}"
    );
    assert!(text.contains("kept as notches"), "{text}");
    assert!(text.contains(": ok: "), "{text}");
    let file = std::fs::read_to_string(&rig).unwrap();
    assert!(file.contains("image: \"art/walker.png\""), "{file}");
    // Between the legs (world: the image centred, y up) is outside the cage.
    let parsed = harmonic_cage_rig::parse("walker", &file).unwrap();
    assert!(parsed.cage.len() <= 12);
    let cage = harmonic_cage::Cage::new(
        parsed
            .cage
            .iter()
            .map(|&(x, y)| glam::DVec2::new(x as f64, y as f64)),
    )
    .unwrap();
    let between = glam::DVec2::new(0.0, 80.0 - 130.0);
    assert!(
        matches!(
            cage.locate(between, 1e-9),
            harmonic_cage::Location::Outside(_)
        ),
        "{:?}",
        parsed.cage
    );
    assert!(dir.join("walker.preview.png").exists());
    // The written file is what `validate` passes, its mesh drawing every opaque pixel.
    let out = run(&["validate", rig.to_str().unwrap()]);
    let report = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{report}");
    assert!(!report.contains("opaque pixels"), "{report}");
    // Not over an existing file without `--force`.
    let again = run(&[
        "new",
        art.join("walker.png").to_str().unwrap(),
        "--out",
        rig.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr(&again).contains("exists; `--force` overwrites it"),
        "{}",
        stderr(&again)
    );
}

/// The same walker drawn at several sizes, up to one whose mesh cells are 40 pixels wide (the
/// mesh stops a quarter cell inside the cage, so the margin widens to keep it off the art): each
/// traced rig validates with every opaque pixel drawn.
#[test]
fn new_draws_every_opaque_pixel_at_any_picture_size() {
    let dir = scratch("new-sizes");
    for zoom in [1u32, 3, 8, 16] {
        let art = dir.join(format!("walker{zoom}.png"));
        write_png(&art, 120 * zoom, 160 * zoom, |x, y| {
            let (x, y) = (x / zoom, y / zoom);
            let head = (x as i32 - 60).pow(2) + (y as i32 - 20).pow(2) < 150;
            let body = (25..95).contains(&x) && (30..80).contains(&y);
            let legs = (80..160).contains(&y) && ((25..50).contains(&x) || (70..95).contains(&x));
            head || body || legs
        });
        let rig = dir.join(format!("walker{zoom}.cage.ron"));
        let out = run(&["new", art.to_str().unwrap(), "--out", rig.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "{text}{}", stderr(&out));
        assert!(
            text.contains(": ok: ") && !text.contains("opaque pixels ("),
            "{text}"
        );
    }
}

#[test]
fn new_refuses_a_picture_with_nothing_opaque_and_a_wrong_name() {
    let dir = scratch("new-empty");
    let png = dir.join("empty.png");
    write_png(&png, 16, 16, |_, _| false);
    let rig = dir.join("empty.cage.ron");
    let out = run(&["new", png.to_str().unwrap(), "--out", rig.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("no pixel has alpha at or above the threshold 0.5"),
        "{}",
        stderr(&out)
    );
    assert!(!rig.exists());
    let out = run(&[
        "new",
        png.to_str().unwrap(),
        "--out",
        dir.join("x.ron").to_str().unwrap(),
    ]);
    assert!(
        stderr(&out).contains("a rig file's name ends in `.cage.ron`"),
        "{}",
        stderr(&out)
    );
}

/// A folder of part pictures and its `layers.ron` (a torso with two legs, a head and an arm
/// lying over the torso, each hung from the torso at a pivot): one part per layer in the
/// stack's order, each cage traced from its own picture, children on sockets the parent gets.
#[test]
fn new_imports_layered_art_as_a_parted_rig_in_the_stacks_order() {
    let dir = scratch("new-layers");
    let art = dir.join("knight");
    std::fs::create_dir(&art).unwrap();
    write_png(&art.join("torso.png"), 80, 140, |x, y| {
        (y < 80 && (5..75).contains(&x))
            || (y >= 80 && ((5..35).contains(&x) || (45..75).contains(&x)))
    });
    write_png(&art.join("head.png"), 50, 50, |x, y| {
        (x as i32 - 25).pow(2) + (y as i32 - 25).pow(2) < 22 * 22
    });
    write_png(&art.join("arm.png"), 90, 20, |x, y| {
        (3..17).contains(&y) && (3..87).contains(&x)
    });
    let layers = r#"(layers: [
        (name: "torso", image: "torso.png", at: (35, 60)),
        (name: "head", image: "head.png", at: (50, 12), parent: "torso", pivot: (75, 64)),
        (name: "arm", image: "arm.png", at: (60, 75), parent: "torso", pivot: (70, 85)),
    ])"#;
    std::fs::write(art.join("layers.ron"), layers).unwrap();
    let rig = dir.join("knight.cage.ron");
    let out = run(&["new", art.to_str().unwrap(), "--out", rig.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("ok: 3 parts, back to front `torso`, `head`, `arm`"),
        "{text}"
    );
    let parsed =
        harmonic_cage_rig::parse("knight", &std::fs::read_to_string(&rig).unwrap()).unwrap();
    let names: Vec<&str> = parsed.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["torso", "head", "arm"]);
    let torso = &parsed.parts[0];
    assert_eq!(torso.sockets.keys().collect::<Vec<_>>(), ["arm", "head"]);
    assert_eq!(
        parsed.parts[2].attach,
        harmonic_cage_rig::Attach::Socket("arm".into())
    );
    // The canvas (what holds every layer: 150 x 200) centred on the origin, y up: the arm's
    // pivot at canvas (70, 85) is at (-5, 15).
    assert_eq!(torso.sockets["arm"].at, (-5.0, 15.0));
    // Every part's cage encloses its own picture where the canvas puts it: the arm's picture
    // spans canvas x 60..150, so world -15..75.
    let arm = &parsed.parts[2].cage;
    let (lo, hi) = arm.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    assert!(
        lo <= -12.0 && hi >= 72.0 && lo > -25.0 && hi < 85.0,
        "{arm:?}"
    );
    // The torso's legs keep their notch.
    let cage = harmonic_cage::Cage::new(
        torso
            .cage
            .iter()
            .map(|&(x, y)| glam::DVec2::new(x as f64, y as f64)),
    )
    .unwrap();
    let between = glam::DVec2::new(35.0 + 40.0 - 75.0, 100.0 - (60.0 + 120.0));
    assert!(
        matches!(
            cage.locate(between, 1e-9),
            harmonic_cage::Location::Outside(_)
        ),
        "{:?}",
        torso.cage
    );
    // Mistakes in the manifest are named.
    std::fs::write(
        art.join("layers.ron"),
        layers.replace(", pivot: (75, 64)", ""),
    )
    .unwrap();
    let out = run(&[
        "new",
        art.to_str().unwrap(),
        "--out",
        rig.to_str().unwrap(),
        "--force",
    ]);
    assert!(
        stderr(&out).contains("layer `head` names a `parent` but no `pivot`"),
        "{}",
        stderr(&out)
    );
    std::fs::write(
        art.join("layers.ron"),
        layers.replace("at: (35, 60)", "at: (35, 60), z: 1"),
    )
    .unwrap();
    let out = run(&[
        "new",
        art.to_str().unwrap(),
        "--out",
        rig.to_str().unwrap(),
        "--force",
    ]);
    assert!(stderr(&out).contains("layers.ron:2:"), "{}", stderr(&out));
}

/// One layer of a PSD made for the test: name, rectangle on the canvas, visibility, and the
/// colour of each of its pixels (x, y within the layer).
struct PsdLayer<'a> {
    name: &'a str,
    left: i32,
    top: i32,
    width: i32,
    height: i32,
    visible: bool,
    colour: &'a dyn Fn(i32, i32) -> [u8; 4],
    /// A group's record, not a layer: 1 is the group's own record, above its layers (its name
    /// and visibility), 3 the hidden divider below them; 0 for a layer.
    divider: i32,
}

impl<'a> PsdLayer<'a> {
    /// A group's own record, above its layers (the stack lists them bottom first, so after).
    fn group(name: &'a str, visible: bool) -> Self {
        Self {
            name,
            left: 0,
            top: 0,
            width: 0,
            height: 0,
            visible,
            colour: &|_, _| [0; 4],
            divider: 1,
        }
    }

    /// The divider below a group's layers (before them, bottom first), with the group's
    /// visibility as Photoshop writes it.
    fn below_group(visible: bool) -> Self {
        Self {
            divider: 3,
            ..Self::group("</Layer group>", visible)
        }
    }
}

/// An uncompressed 8-bit RGB PSD with an alpha channel per layer, as the format's
/// specification lays it out (header, empty colour mode and resource sections, the layer
/// records and their channels, then the merged image).
fn psd(width: u32, height: u32, layers: &[PsdLayer]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend(b"8BPS");
    out.extend(1u16.to_be_bytes());
    out.extend([0; 6]);
    out.extend(4u16.to_be_bytes());
    out.extend(height.to_be_bytes());
    out.extend(width.to_be_bytes());
    out.extend(8u16.to_be_bytes());
    out.extend(3u16.to_be_bytes());
    out.extend(0u32.to_be_bytes()); // colour mode data
    out.extend(0u32.to_be_bytes()); // image resources
    let mut info = Vec::new();
    info.extend((layers.len() as i16).to_be_bytes());
    // Photoshop stores the bottom layer first, as `layers` lists them.
    for layer in layers {
        info.extend(layer.top.to_be_bytes());
        info.extend(layer.left.to_be_bytes());
        info.extend((layer.top + layer.height).to_be_bytes());
        info.extend((layer.left + layer.width).to_be_bytes());
        info.extend(4u16.to_be_bytes());
        for channel in [-1i16, 0, 1, 2] {
            info.extend(channel.to_be_bytes());
            info.extend((2 + (layer.width * layer.height) as u32).to_be_bytes());
        }
        info.extend(b"8BIMnorm");
        info.extend([255, 0, if layer.visible { 0 } else { 2 }, 0]);
        let mut name = vec![layer.name.len() as u8];
        name.extend(layer.name.as_bytes());
        while name.len() % 4 != 0 {
            name.push(0);
        }
        // A group's record carries a section divider setting after its name.
        let divider = if layer.divider != 0 { 16 } else { 0 };
        info.extend((8 + name.len() as u32 + divider).to_be_bytes());
        info.extend(0u32.to_be_bytes()); // mask data
        info.extend(0u32.to_be_bytes()); // blending ranges
        info.extend(name);
        if layer.divider != 0 {
            info.extend(b"8BIMlsct");
            info.extend(4u32.to_be_bytes());
            info.extend(layer.divider.to_be_bytes());
        }
    }
    for layer in layers {
        for channel in [3usize, 0, 1, 2] {
            info.extend(0u16.to_be_bytes());
            for y in 0..layer.height {
                for x in 0..layer.width {
                    info.push((layer.colour)(x, y)[channel]);
                }
            }
        }
    }
    if info.len() % 2 == 1 {
        info.push(0);
    }
    out.extend((info.len() as u32 + 8).to_be_bytes());
    out.extend((info.len() as u32).to_be_bytes());
    out.extend(info);
    out.extend(0u32.to_be_bytes()); // global layer mask
    out.extend(0u16.to_be_bytes()); // the merged image, raw, white
    out.extend(vec![255u8; (width * height * 4) as usize]);
    out
}

#[test]
fn new_imports_a_psd_layer_by_layer_in_the_stacks_order() {
    let dir = scratch("new-psd");
    let body = |x: i32, y: i32| {
        let legs = y >= 60 && ((10..35).contains(&x) || (55..80).contains(&x));
        if y < 60 || legs {
            [40, 80, 200, 255]
        } else {
            [0, 0, 0, 0]
        }
    };
    let hat = |_: i32, _: i32| [200, 30, 30, 255];
    let hidden = |_: i32, _: i32| [0, 200, 0, 255];
    let bytes = psd(
        120,
        160,
        &[
            PsdLayer {
                name: "body",
                left: 15,
                top: 40,
                width: 90,
                height: 120,
                visible: true,
                colour: &body,
                divider: 0,
            },
            PsdLayer {
                name: "sketch",
                left: 0,
                top: 0,
                width: 120,
                height: 160,
                visible: false,
                colour: &hidden,
                divider: 0,
            },
            PsdLayer {
                name: "hat",
                left: 30,
                top: 5,
                width: 60,
                height: 25,
                visible: true,
                colour: &hat,
                divider: 0,
            },
        ],
    );
    let art = dir.join("hero.psd");
    std::fs::write(&art, &bytes).unwrap();
    let rig = dir.join("hero.cage.ron");
    let out = run(&["new", art.to_str().unwrap(), "--out", rig.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("ok: 2 parts, back to front `body`, `hat`"),
        "{text}"
    );
    assert!(dir.join("hero.body.png").exists() && dir.join("hero.hat.png").exists());
    assert!(
        !dir.join("hero.sketch.png").exists(),
        "a hidden layer is no part"
    );
    let parsed = harmonic_cage_rig::parse("hero", &std::fs::read_to_string(&rig).unwrap()).unwrap();
    let hat = &parsed.parts[1];
    assert_eq!(hat.sprite.as_ref().unwrap().image, "hero.hat.png");
    // The hat's pixels span canvas x 30..90, y 5..30: world x -30..30, y 50..75 (the canvas
    // centred, y up); its cage encloses them.
    let (lo, hi) = hat.cage.iter().fold(
        ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN)),
        |(lo, hi), p| {
            (
                (lo.0.min(p.0), lo.1.min(p.1)),
                (hi.0.max(p.0), hi.1.max(p.1)),
            )
        },
    );
    assert!(
        lo.0 <= -30.0 && hi.0 >= 30.0 && lo.1 <= 50.0 && hi.1 >= 75.0,
        "{:?}",
        hat.cage
    );
    assert!(
        lo.0 > -40.0 && hi.0 < 40.0 && lo.1 > 40.0 && hi.1 < 85.0,
        "{:?}",
        hat.cage
    );
    // A truncated file, a PSB and a canvas past the image limit are refused by name.
    for (bytes, words) in [
        (bytes[..bytes.len() / 2].to_vec(), "not a readable PSD"),
        (
            [&b"8BPS\x00\x02"[..], &bytes[6..]].concat(),
            "a large document (PSB)",
        ),
        (
            [
                &bytes[..14],
                &100_000u32.to_be_bytes(),
                &100_000u32.to_be_bytes(),
                &bytes[22..],
            ]
            .concat(),
            "more than the limit",
        ),
        (b"GIF89a".to_vec(), "not a PSD file"),
    ] {
        std::fs::write(&art, &bytes).unwrap();
        let out = run(&[
            "new",
            art.to_str().unwrap(),
            "--out",
            rig.to_str().unwrap(),
            "--force",
        ]);
        assert_eq!(out.status.code(), Some(2), "{words}");
        assert!(stderr(&out).contains(words), "{words}: {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
    }
}

/// A PSD's layer groups become parents: a group's bottom layer is its root, the group's other
/// layers and its subgroups' roots hang from it by a socket where the two overlap; a top-level
/// layer hangs from nothing, and a hidden group's layers are no parts.
#[test]
fn new_hangs_a_psds_layer_groups_from_their_bottom_layers() {
    let dir = scratch("new_psd_groups");
    let solid = |rgba: [u8; 4]| move |_: i32, _: i32| rgba;
    let (skin, shirt, red, green) = (
        solid([240, 190, 150, 255]),
        solid([40, 120, 220, 255]),
        solid([200, 30, 30, 255]),
        solid([0, 200, 0, 255]),
    );
    let layer = |name, (left, top, width, height), colour| PsdLayer {
        name,
        left,
        top,
        width,
        height,
        visible: true,
        colour,
        divider: 0,
    };
    let bytes = psd(
        160,
        160,
        // Bottom first, as Photoshop stores them: a group's divider, its layers, its record.
        &[
            PsdLayer::below_group(true),
            layer("body", (40, 40, 60, 100), &shirt),
            PsdLayer::below_group(true),
            layer("upper_arm", (90, 50, 20, 50), &skin),
            layer("hand", (95, 95, 20, 20), &skin),
            PsdLayer::group("arm", true),
            PsdLayer::group("hero", true),
            PsdLayer::below_group(false),
            layer("draft", (0, 0, 30, 30), &green),
            PsdLayer::group("sketches", false),
            layer("hat", (50, 10, 40, 25), &red),
        ],
    );
    let art = dir.join("hero.psd");
    std::fs::write(&art, &bytes).unwrap();
    let rig = dir.join("hero.cage.ron");
    let out = run(&["new", art.to_str().unwrap(), "--out", rig.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("ok: 4 parts, back to front `body`, `upper_arm`, `hand`, `hat`"),
        "{text}"
    );
    let parsed = harmonic_cage_rig::parse("hero", &std::fs::read_to_string(&rig).unwrap()).unwrap();
    let parent = |k: usize| parsed.parts[k].parent.clone();
    assert_eq!(
        (0..4).map(parent).collect::<Vec<_>>(),
        [None, Some("body".into()), Some("upper_arm".into()), None]
    );
    // Each child's socket on its parent lies where the two overlap (canvas x 90..100, y
    // 50..100 for the arm on the body; x 95..110, y 95..100 for the hand on the arm), in world
    // units (the canvas centred, y up).
    let world = |(x, y): (f32, f32)| (x - 80.0, 80.0 - y);
    for (parent, child, lo, hi) in [
        (0, "upper_arm", (90.0, 50.0), (100.0, 100.0)),
        (1, "hand", (95.0, 95.0), (110.0, 100.0)),
    ] {
        let at = parsed.parts[parent].sockets[child].at;
        let (x0, y1) = world(lo);
        let (x1, y0) = world(hi);
        assert!(
            (x0..=x1).contains(&at.0) && (y0..=y1).contains(&at.1),
            "{child} hangs at {at:?}, not in ({x0}, {y0})..({x1}, {y1})"
        );
    }
    assert!(
        !dir.join("hero.draft.png").exists(),
        "a hidden group's layer is no part"
    );
}

#[test]
fn new_carries_the_example_characters_clips_and_rigging_onto_a_cage_traced_from_its_picture() {
    let dir = scratch("new_clips_from");
    let assets = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets"));
    std::fs::copy(assets.join("character.png"), dir.join("hero.png")).unwrap();
    let reference = assets.join("character.cage.ron");
    let rig = dir.join("hero.cage.ron");
    let out = run(&[
        "new",
        dir.join("hero.png").to_str().unwrap(),
        "--out",
        rig.to_str().unwrap(),
        "--clips-from",
        reference.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(text.contains("carried from"), "{text}");
    assert!(
        text.contains(": ok: "),
        "the carried clips validate: {text}"
    );
    let limits = harmonic_cage_rig::Limits::default();
    let theirs = harmonic_cage_rig::Rig::load(&reference, &limits).unwrap();
    let ours = harmonic_cage_rig::Rig::load(&rig, &limits).unwrap();
    assert_ne!(ours.cage.len(), theirs.cage.len(), "a cage of its own");
    // Every clip, group, socket and spring the game uses, by the same names.
    assert!(theirs.clips.keys().eq(ours.clips.keys()));
    assert!(theirs.rigging.groups.keys().eq(ours.rigging.groups.keys()));
    assert!(
        theirs
            .rigging
            .sockets
            .keys()
            .eq(ours.rigging.sockets.keys())
    );
    assert!(ours.rigging.groups.values().all(|g| !g.is_empty()));
    // The traced rig binds and moves as the reference does: at every key, each traced vertex
    // is where the reference's own deformation puts that rest point (mean value coordinates),
    // so its motion is the reference's, and a key at the reference's rest is the traced rest.
    let binding = ours.bind().unwrap();
    let rest = ours.rest_pose();
    let moved_by = |pose: &[glam::Vec2]| -> f32 {
        pose.iter()
            .zip(&rest)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f32::max)
    };
    for (name, clip) in &ours.clips {
        let reference_clip = &theirs.clips[name];
        assert_eq!(clip.keys.len(), reference_clip.keys.len(), "clip {name}");
        let mut most = 0.0f32;
        for (k, (key, theirs_key)) in clip.keys.iter().zip(&reference_clip.keys).enumerate() {
            assert_eq!(key.1.len(), ours.cage.len());
            binding.deform(&key.1).unwrap();
            let reference_moved = theirs_key
                .1
                .iter()
                .zip(theirs.rest_pose())
                .map(|(p, q)| p.distance(q))
                .fold(0.0, f32::max);
            if reference_moved < 1e-6 {
                assert!(moved_by(&key.1) < 1e-3, "clip {name} key {k}: the rest");
            }
            most = most.max(moved_by(&key.1));
        }
        assert!(most > 1.0, "clip {name} moves the traced cage ({most})");
    }
}
