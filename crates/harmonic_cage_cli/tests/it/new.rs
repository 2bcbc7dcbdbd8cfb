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
    // The written file is what `validate` passes, and `render` draws.
    let out = run(&["validate", rig.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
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
