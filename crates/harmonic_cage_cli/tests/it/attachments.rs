//! Attachments through the commands: `render` draws the picture a clip keys, or the one `--skin`
//! chooses before the clip keys any, and refuses a skin no part has; `validate` accepts the file.

use std::path::Path;

use crate::commands::{run, scratch, stderr};
use crate::parts::{BLUE, RED, colour_at, solid_png};

const GREEN: [u8; 3] = [40, 180, 60];

/// A sheet of 32 x 16 pixels: red on the left half, green on the right.
fn sheet_png(path: &Path) {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, 32, 16);
    encoder.set_color(png::ColorType::Rgba);
    let mut writer = encoder.write_header().unwrap();
    let pixels: Vec<u8> = (0..32 * 16)
        .flat_map(|k| {
            let [r, g, b] = if k % 32 < 16 { RED } else { GREEN };
            [r, g, b, 255]
        })
        .collect();
    writer.write_image_data(&pixels).unwrap();
    writer.finish().unwrap();
    std::fs::write(path, out).unwrap();
}

/// A one-part file: the sheet's red half as its picture, its green half the attachment
/// `green`, and `blue.png` the attachment `blue`; the clip `blink` keys `green` at 0.5 s.
fn file(dir: &Path) -> String {
    sheet_png(&dir.join("sheet.png"));
    solid_png(&dir.join("blue.png"), BLUE);
    let file = dir.join("hat.cage.ron");
    let rest = "[(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]";
    std::fs::write(
        &file,
        format!(
            r#"(cage: {rest},
    sprite: (image: "sheet.png", size: (2.0, 2.0), spacing: 0.1, rect: (0, 0, 16, 16)),
    solver: (cells: 32),
    attachments: {{ "green": (rect: (16, 0, 16, 16)), "blue": (image: "blue.png") }},
    clips: {{ "blink": (keys: [(time: 0.0, pose: {rest}), (time: 1.0, pose: {rest})],
                        attachment: [(time: 0.5, name: Some("green"))]) }})"#
        ),
    )
    .unwrap();
    file.to_string_lossy().into_owned()
}

#[test]
fn render_draws_the_keyed_picture_or_the_skins() {
    let dir = scratch("attachments-render");
    let file = file(&dir);
    let out = run(&["validate", &file]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("1 clips, 2 attachments (`blue`, `green`); solve:"),
        "{text}"
    );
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
    let cases = [
        ("rest.png", vec![], RED),
        ("skin.png", vec!["--skin", "blue"], BLUE),
        ("early.png", vec!["--clip", "blink", "--time", "0.25"], RED),
        (
            "early-skin.png",
            vec!["--clip", "blink", "--time", "0.25", "--skin", "blue"],
            BLUE,
        ),
        (
            "keyed.png",
            vec!["--clip", "blink", "--time", "0.75", "--skin", "blue"],
            GREEN,
        ),
    ];
    for (name, extra, colour) in cases {
        let png = render(name, &extra);
        // Across the whole picture, the sheet's seam between its halves included.
        for step in 0..10 {
            let (x, y) = (-0.9 + 0.2 * step as f64, 0.85 - 0.19 * step as f64);
            assert_eq!(colour_at(&png, x, y), colour, "{name} at ({x}, {y})");
        }
    }
    let out = run(&[
        "render",
        &file,
        "--skin",
        "gold",
        "--out",
        dir.join("no.png").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("no attachment `gold` for `--skin` (attachments: blue, green)"),
        "{}",
        stderr(&out)
    );
}
