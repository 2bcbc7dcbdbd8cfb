//! Layered files through the commands: `render` composes the parts in draw order (a clip's
//! order key swaps which part covers the other), `validate` reports each part, `bake` writes a
//! weights file per part that `validate` and `render` then use, and the per-part flags name
//! the parts when one is needed.

use std::path::Path;

use crate::commands::{run, scratch, stderr};

pub(crate) const RED: [u8; 3] = [220, 40, 40];
pub(crate) const BLUE: [u8; 3] = [40, 60, 220];

pub(crate) fn solid_png(path: &Path, [r, g, b]: [u8; 3]) {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, 16, 16);
    encoder.set_color(png::ColorType::Rgba);
    let mut writer = encoder.write_header().unwrap();
    let pixels: Vec<u8> = (0..16 * 16).flat_map(|_| [r, g, b, 255]).collect();
    writer.write_image_data(&pixels).unwrap();
    writer.finish().unwrap();
    std::fs::write(path, out).unwrap();
}

/// A red square (`back`, cage `[-2, 2]^2`, art `[-1, 1]^2`) and a blue one (`front`, art
/// `[-0.2, 1.8] x [-1, 1]`) carried through its field, drawn after it; `back`'s clip `swap`
/// brings it to the front at 0.5 s.
fn layered(dir: &Path) -> String {
    solid_png(&dir.join("red.png"), RED);
    solid_png(&dir.join("blue.png"), BLUE);
    let file = dir.join("layered.cage.ron");
    std::fs::write(
        &file,
        r#"(parts: [
    (name: "back",
     cage: [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)],
     sprite: (image: "red.png", size: (2.0, 2.0), spacing: 0.1),
     solver: (cells: 32),
     clips: { "swap": (keys: [
         (time: 0.0, pose: [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]),
         (time: 1.0, pose: [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]),
     ], order: [(time: 0.5, order: 2.0)]) },
     sockets: { "pin": (at: (0.0, 0.0)) }),
    (name: "front", parent: "back",
     cage: [(-0.3, -1.1), (1.9, -1.1), (1.9, 1.1), (-0.3, 1.1)],
     sprite: (image: "blue.png", size: (2.0, 2.0), center: (0.8, 0.0), spacing: 0.1),
     solver: (cells: 32)),
])"#,
    )
    .unwrap();
    file.to_string_lossy().into_owned()
}

/// The colour `render --size 220` gives the world point `(x, y)` of [`layered`]'s view: the
/// back cage `[-2, 2]^2` with a 5 % margin, 50 pixels a unit.
pub(crate) fn colour_at(png: &Path, x: f64, y: f64) -> [u8; 3] {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    let (px, py) = (((x + 2.2) * 50.0) as u32, ((2.2 - y) * 50.0) as u32);
    let k = 4 * (py * info.width + px) as usize;
    [buffer[k], buffer[k + 1], buffer[k + 2]]
}

#[test]
fn render_draws_the_front_part_over_the_back_and_a_clip_swaps_them() {
    let dir = scratch("parts-render");
    let file = layered(&dir);
    let render = |name: &str, extra: &[&str]| {
        let png = dir.join(name);
        let mut args = vec![
            "render",
            &file,
            "--size",
            "220",
            "--out",
            png.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        png
    };
    let rest = render("rest.png", &[]);
    let early = render("early.png", &["--clip", "swap", "--time", "0.25"]);
    let late = render("late.png", &["--clip", "swap", "--time", "0.75"]);
    // Sweep the overlap, both parts alone, and outside both.
    for step in 0..8 {
        let x = -0.1 + 0.13 * step as f64;
        let y = -0.8 + 0.2 * step as f64;
        for png in [&rest, &early] {
            assert_eq!(colour_at(png, x, y), BLUE, "front over back at ({x}, {y})");
        }
        assert_eq!(
            colour_at(&late, x, y),
            RED,
            "the clip brought back forward at ({x}, {y})"
        );
        for png in [&rest, &early, &late] {
            assert_eq!(colour_at(png, -0.6, y), RED, "back alone");
            assert_eq!(colour_at(png, 1.5, y), BLUE, "front alone");
            assert_eq!(colour_at(png, -1.6, y), [244, 241, 234], "background");
        }
    }
}

#[test]
fn validate_reports_each_part_and_bake_writes_a_file_per_part() {
    let dir = scratch("parts-bake");
    let file = layered(&dir);
    let out = run(&["validate", &file]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("ok: 2 parts, back to front `back`, `front`"),
        "{text}"
    );
    assert!(
        text.contains(&format!("{file}: part `back`: ok: 4 cage vertices")),
        "{text}"
    );
    assert!(
        text.contains(&format!("{file}: part `front`: ok: 4 cage vertices")),
        "{text}"
    );
    let out = run(&["bake", &file]);
    assert!(out.status.success(), "{}", stderr(&out));
    for part in ["back", "front"] {
        let baked = dir.join(format!("layered.cage.{part}.weights"));
        assert!(baked.exists(), "{}", baked.display());
    }
    let out = run(&["validate", &file]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(text.matches("match").count(), 2, "{text}");
    // The baked rows are the solve's: the picture is the same.
    let png = dir.join("baked.png");
    let out = run(&[
        "render",
        &file,
        "--size",
        "220",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success() && stderr(&out).is_empty(),
        "{}",
        stderr(&out)
    );
    assert_eq!(colour_at(&png, 0.4, 0.0), BLUE);
    let out = run(&[
        "bake",
        &file,
        "--out",
        dir.join("x.weights").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("one weights file per part"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn per_part_flags_name_the_part_when_one_is_needed() {
    let dir = scratch("parts-flags");
    let file = layered(&dir);
    let png = dir.join("w.png");
    let out = run(&[
        "render",
        &file,
        "--overlay",
        "weights:1",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("name it with `--part` (parts: `back`, `front`)"),
        "{}",
        stderr(&out)
    );
    let out = run(&[
        "render",
        &file,
        "--overlay",
        "weights:1",
        "--part",
        "front",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&[
        "render",
        &file,
        "--part",
        "arm",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        stderr(&out).contains("no part `arm` (parts: `back`, `front`)"),
        "{}",
        stderr(&out)
    );
    let points = dir.join("p.csv");
    std::fs::write(&points, "0.5,0.0\n").unwrap();
    let csv = dir.join("w.csv");
    let weights = |part: Option<&str>| {
        let mut args = vec![
            "weights",
            &file,
            "--at",
            points.to_str().unwrap(),
            "--out",
            csv.to_str().unwrap(),
        ];
        if let Some(part) = part {
            args.extend(["--part", part]);
        }
        run(&args)
    };
    let out = weights(None);
    assert!(
        stderr(&out).contains("name one with `--part`"),
        "{}",
        stderr(&out)
    );
    let out = weights(Some("front"));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let row: Vec<f64> = text
        .lines()
        .rfind(|l| !l.is_empty())
        .unwrap()
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    assert_eq!(row.len(), 4, "{text}");
    assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-6, "{text}");
}
