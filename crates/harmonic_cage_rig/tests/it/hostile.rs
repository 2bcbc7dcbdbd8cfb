//! Hostile and careless files: images that claim more pixels than they hold, settings that
//! would cost gigabytes, typos, numbers out of range, other encodings, deep nesting. Each is
//! refused before anything is spent on it, with an error naming the file, the field and why.

use crate::common::load_with_image as load;
use harmonic_cage::{DEFAULT_MEMORY_BUDGET, SettingsError};
use harmonic_cage_rig::{
    AlphaMask, CageFileError, ImageError, Limits, Rig, SpriteError, check_png, parse, parse_bytes,
};
use proptest::prelude::*;

const SQUARE: &str = "cage: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]";
const MESH: &str =
    "mesh: (positions: [(-0.5, -0.5), (0.5, -0.5), (0.0, 0.5)], triangles: [(0, 1, 2)])";
const SPRITE: &str = "sprite: (image: \"t.png\", size: (1.6, 1.6), spacing: 0.1)";

/// A PNG whose header claims `width x height` RGBA pixels and whose data is 64 zero bytes:
/// what the 69-byte reproducer writes.
fn claiming(width: u32, height: u32) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend(kind);
        out.extend(data);
        let crc = crc32(&out[start..]);
        out.extend(crc.to_be_bytes());
    }
    let mut header = Vec::new();
    header.extend(width.to_be_bytes());
    header.extend(height.to_be_bytes());
    header.extend([8, 6, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut out, b"IHDR", &header);
    // zlib: a stored block of 64 zero bytes.
    let mut data = vec![0x78, 0x01, 0x01, 64, 0, !64, 0xff];
    data.extend([0u8; 64]);
    data.extend(adler32(&[0u8; 64]).to_be_bytes());
    chunk(&mut out, b"IDAT", &data);
    chunk(&mut out, b"IEND", &[]);
    out
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in bytes {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// A real, fully opaque RGBA PNG of `width x height`.
fn opaque(width: u32, height: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    let mut writer = encoder.write_header().unwrap();
    writer
        .write_image_data(&vec![255; (width * height * 4) as usize])
        .unwrap();
    writer.finish().unwrap();
    out
}

#[test]
fn a_png_claiming_billions_of_pixels_is_refused_before_decoding() {
    for (width, height) in [
        (32, (1 << 31) - 1),
        (4096, 300_000),
        (65_536, 65_536),
        (4097, 4096),
    ] {
        let bytes = claiming(width, height);
        let err = load(&format!("({SQUARE}, {SPRITE})"), Some(&bytes)).unwrap_err();
        match &err {
            CageFileError::Sprite {
                image,
                source:
                    SpriteError::Image(ImageError::TooLarge {
                        width: w,
                        height: h,
                        ..
                    }),
                ..
            } => assert_eq!((image.as_str(), *w, *h), ("t.png", width, height)),
            other => panic!("{width} x {height}: {other}"),
        }
        let message = err.to_string();
        assert!(
            message.contains("t.png") && message.contains(&format!("{width} x {height}")),
            "{message}"
        );
        assert!(matches!(
            check_png(&bytes, &Limits::default()),
            Err(ImageError::TooLarge { .. })
        ));
    }
}

#[test]
fn the_image_limit_is_exact_and_set_by_the_caller() {
    for (width, height) in [(1, 1), (3, 5), (16, 9), (40, 1), (1, 40)] {
        let bytes = opaque(width, height);
        let pixels = (width * height) as u64;
        let at = Limits {
            max_image_pixels: pixels,
            ..Limits::default()
        };
        let below = Limits {
            max_image_pixels: pixels - 1,
            ..Limits::default()
        };
        let mask = AlphaMask::from_png(&bytes, &at).unwrap();
        assert_eq!((mask.width(), mask.height()), (width, height));
        assert!(matches!(
            AlphaMask::from_png(&bytes, &below),
            Err(SpriteError::Image(ImageError::TooLarge { .. }))
        ));
        assert_eq!(check_png(&bytes, &at).unwrap(), (width, height));
    }
}

#[test]
fn a_solve_over_the_memory_budget_is_refused_at_load_naming_the_settings() {
    let err = load(&format!("({SQUARE}, {MESH}, solver: (cells: 7700))"), None).unwrap_err();
    assert!(
        matches!(
            &err,
            CageFileError::Solver {
                source: SettingsError::OverMemoryBudget { .. },
                ..
            }
        ),
        "{err}"
    );
    let message = err.to_string();
    assert!(
        message.contains("`cells`") && message.contains("`memory_budget`"),
        "{message}"
    );
    assert_eq!(DEFAULT_MEMORY_BUDGET, 1 << 30);
}

#[test]
fn load_refuses_exactly_the_solves_the_estimate_puts_over_the_budget() {
    // A sweep of resolutions and cage sizes across the 1 GiB budget: the loader refuses a
    // file exactly when the bind would (the estimate says over budget).
    for vertices in [4usize, 40, 400] {
        let cage: Vec<String> = (0..vertices)
            .map(|k| {
                let a = k as f64 / vertices as f64 * std::f64::consts::TAU;
                format!("({:.6}, {:.6})", 1.2 * a.cos(), 1.2 * a.sin())
            })
            .collect();
        for cells in (500..=6000).step_by(500) {
            let text = format!(
                "(cage: [{}], {MESH}, solver: (cells: {cells}))",
                cage.join(", ")
            );
            let loaded = load(&text, None);
            let file = parse("t", &text).unwrap();
            let settings = harmonic_cage::BindSettings {
                resolution: harmonic_cage::Resolution::CellsOnLongerSide(cells),
                ..Default::default()
            };
            let cage = harmonic_cage::Cage::new(
                file.cage
                    .iter()
                    .map(|&(x, y)| glam::DVec2::new(x as f64, y as f64)),
            )
            .unwrap();
            let estimate = settings.estimate(&cage).unwrap().unwrap();
            assert_eq!(
                loaded.is_err(),
                estimate.over_budget,
                "{vertices} vertices, {cells} cells: {:?}",
                loaded.err().map(|e| e.to_string())
            );
            assert!(estimate.seconds > 0.0 && estimate.bytes > 0);
        }
    }
}

/// Every field of every struct in the file, and where it goes.
const FIELDS: &[(&str, &[&str])] = &[
    (
        "",
        &[
            "version", "cage", "mesh", "sprite", "texture", "solver", "outside", "clips",
        ],
    ),
    ("mesh", &["positions", "triangles", "uvs"]),
    (
        "sprite",
        &["image", "size", "center", "spacing", "threshold"],
    ),
    (
        "solver",
        &["method", "cells", "tolerance", "harmonic_solver"],
    ),
];

/// A file with `field: value` added to the struct at `place` (the top level when empty).
fn with_field(place: &str, field: &str) -> String {
    let value = "1";
    match place {
        "" => format!("({SQUARE}, {MESH}, {field}: {value})"),
        "mesh" => format!(
            "({SQUARE}, mesh: (positions: [(-0.5, -0.5), (0.5, -0.5), (0.0, 0.5)], \
             triangles: [(0, 1, 2)], {field}: {value}))"
        ),
        "sprite" => format!(
            "({SQUARE}, sprite: (image: \"t.png\", size: (1.6, 1.6), spacing: 0.1, {field}: {value}))"
        ),
        _ => format!("({SQUARE}, {MESH}, solver: ({field}: {value}))"),
    }
}

#[test]
fn a_misspelt_field_is_an_error_that_names_the_field_it_meant() {
    // Each field with one letter dropped, doubled or swapped: a typo, not a new field.
    for (place, fields) in FIELDS {
        for field in *fields {
            let n = field.len();
            let typos = [
                format!("{}{}", &field[..n - 1], ""),
                format!("{field}{}", &field[n - 1..]),
                format!("{}{}{}", &field[..1], &field[2..3], &field[1..2]) + &field[3..],
            ];
            for typo in typos.iter().filter(|t| !fields.contains(&t.as_str())) {
                let err = parse("t.cage.ron", &with_field(place, typo)).unwrap_err();
                let message = err.to_string();
                assert!(
                    message.contains(&format!("unknown field `{typo}`"))
                        && message.contains(&format!("did you mean `{field}`")),
                    "{place}.{typo}: {message}"
                );
                if !place.is_empty() {
                    assert!(message.contains(&format!("in `{place}`")), "{message}");
                }
            }
        }
    }
    let err = parse("t.cage.ron", &format!("({SQUARE}, {MESH}, clip: {{}})")).unwrap_err();
    assert!(err.to_string().contains("did you mean `clips`"), "{err}");
}

#[test]
fn every_setting_is_range_checked_at_load_naming_the_field() {
    let solver = |s: &str| format!("({SQUARE}, {MESH}, solver: ({s}))");
    let sprite = |s: &str| format!("({SQUARE}, sprite: (image: \"t.png\", size: (1.6, 1.6), {s}))");
    let cases = [
        (solver("tolerance: 0.0"), "solver.tolerance"),
        (solver("tolerance: -1e-3"), "solver.tolerance"),
        (solver("tolerance: NaN"), "solver.tolerance"),
        (solver("tolerance: inf"), "solver.tolerance"),
        (solver("tolerance: 1e-300"), "solver.tolerance"),
        (solver("tolerance: 1e-14"), "solver.tolerance"),
        (solver("cells: 2"), "solver.cells"),
        (solver("cells: 3"), "solver.cells"),
        (solver("cells: 4294967295"), "solver.cells"),
        (sprite("spacing: 0.1, threshold: NaN"), "sprite.threshold"),
        (sprite("spacing: 0.1, threshold: 5.0"), "sprite.threshold"),
        (sprite("spacing: 0.1, threshold: -0.5"), "sprite.threshold"),
        (
            sprite("spacing: 0.1, center: (NaN, 0.0)"),
            "sprite.center[0]",
        ),
        (sprite("spacing: 0.0"), "sprite.spacing"),
        (sprite("spacing: NaN"), "sprite.spacing"),
        (
            format!(
                "({SQUARE}, mesh: (positions: [(-0.5, -0.5), (0.5, -0.5), (NaN, 0.5)], \
                 triangles: [(0, 1, 2)]))"
            ),
            "mesh.positions[2]",
        ),
        (
            format!(
                "({SQUARE}, mesh: (positions: [(-0.5, -0.5), (1e308, -0.5), (0.0, 0.5)], \
                 triangles: [(0, 1, 2)]))"
            ),
            "mesh.positions[1]",
        ),
        (
            format!(
                "({SQUARE}, {MESH}, clips: {{\"c\": (keys: [(time: 0.0, pose: [(-1.0, -1.0), \
                 (1.0, -1.0), (1.0, 1.0), (-1.0, inf)])])}})"
            ),
            "clips.c.keys[0].pose[3]",
        ),
    ];
    let png = opaque(4, 4);
    for (text, field) in cases {
        let err = load(&text, Some(&png)).unwrap_err();
        match &err {
            CageFileError::Setting { field: f, .. } => assert_eq!(f, field, "{text}"),
            other => panic!("{text}: {other}"),
        }
        assert!(err.to_string().starts_with("t.cage.ron: `"), "{err}");
    }
    // A number beyond f32's range says so, not only "inf".
    let err = load(
        &format!(
            "({SQUARE}, mesh: (positions: [(-0.5, -0.5), (1e308, -0.5), (0.0, 0.5)], \
             triangles: [(0, 1, 2)]))"
        ),
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("f32's range"), "{err}");
    // A tolerance below what the solve reaches says so (the solve would run, then fail).
    let err = load(&solver("tolerance: 1e-300"), None).unwrap_err();
    assert!(err.to_string().contains("must be at least 1e-13"), "{err}");
    assert!(load(&solver("tolerance: 1e-13"), None).is_ok());
    // A count written with a fraction names the real mistake.
    let err = parse("t", &solver("cells: 1.5")).unwrap_err();
    assert!(err.to_string().contains("whole number, got 1.5"), "{err}");
}

#[test]
fn other_encodings_and_deep_nesting_are_named() {
    let text = format!("({SQUARE}, {MESH})");
    let bom = [&[0xef, 0xbb, 0xbf][..], text.as_bytes()].concat();
    let utf16: Vec<u8> = text.encode_utf16().flat_map(|u| u.to_le_bytes()).collect();
    let utf16_bom = [&[0xff, 0xfe][..], &utf16].concat();
    let latin1 = format!("// caf\u{e9}\n{text}")
        .chars()
        .map(|c| c as u32 as u8)
        .collect::<Vec<u8>>();
    for (bytes, says) in [
        (bom, "byte-order mark"),
        (utf16, "UTF-16"),
        (utf16_bom, "UTF-16"),
        (latin1, "line 1: byte 6 is not UTF-8"),
    ] {
        let err = parse_bytes("t.cage.ron", &bytes).unwrap_err();
        assert!(
            matches!(err, CageFileError::Encoding { .. }) && err.to_string().contains(says),
            "{err}"
        );
    }
    assert!(parse_bytes("t.cage.ron", text.as_bytes()).is_ok());
    // A value nested deeply under a misspelt field is refused at the field, not parsed (the
    // parser's recursion is bounded either way, and says so in the file's terms).
    for depth in [40, 1000, 100_000] {
        let deep = format!(
            "({SQUARE}, {MESH}, extra: {}{})",
            "[".repeat(depth),
            "]".repeat(depth)
        );
        let message = parse("t.cage.ron", &deep).unwrap_err().to_string();
        assert!(
            message.contains("unknown field `extra`") && !message.contains("serde"),
            "{message}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// Mutated images (bytes flipped, the header's size rewritten, cut short) are a result,
    /// never a panic or an allocation past the limit.
    #[test]
    fn mutated_images_are_a_result(
        width in 1u32..64,
        height in 1u32..64,
        claimed in (0u32..u32::MAX, 0u32..u32::MAX),
        flips in proptest::collection::vec((0usize..4096, any::<u8>()), 0..8),
        cut in 0usize..4096,
    ) {
        let mut bytes = opaque(width, height);
        if claimed.0 % 2 == 0 {
            bytes[16..20].copy_from_slice(&claimed.0.to_be_bytes());
            bytes[20..24].copy_from_slice(&claimed.1.to_be_bytes());
        }
        for (at, byte) in flips {
            let at = at % bytes.len();
            bytes[at] ^= byte;
        }
        bytes.truncate(cut.max(8).min(bytes.len()));
        let limits = Limits { max_image_pixels: 1 << 16, ..Limits::default() };
        if let Ok(mask) = AlphaMask::from_png(&bytes, &limits) {
            prop_assert!(mask.width() as u64 * mask.height() as u64 <= 1 << 16);
        }
    }
}

/// The shipped rig files, and the image the character names.
fn shipped() -> [(&'static str, Vec<u8>); 2] {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let read = |name: &str| std::fs::read(assets.join(name)).unwrap();
    [
        ("flag.cage.ron", read("flag.cage.ron")),
        ("character.cage.ron", read("character.cage.ron")),
    ]
}

/// One edit of a file's bytes: a byte replaced, a run deleted, or text a fuzzer likes inserted
/// (numbers at the edges of `f32` and `u32`, `NaN`, brackets, a field name).
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Delete(usize, usize),
    Insert(usize, &'static str),
}

fn edit() -> impl Strategy<Value = Edit> {
    const INSERTS: &[&str] = &[
        "NaN",
        "inf",
        "-inf",
        "1e308",
        "1e-45",
        "4294967295",
        "-1",
        "0",
        "((((",
        "]]]]",
        ",",
        "cells: ",
        "spacing: 1e-30",
        "size: (1e30, 1e30)",
        "\u{feff}",
        "\0",
        "\"",
        "//",
    ];
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Edit::Replace(at, b)),
        (any::<usize>(), 1usize..40).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), proptest::sample::select(INSERTS)).prop_map(|(at, s)| Edit::Insert(at, s)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    /// The fuzz target: the shipped files under random edits are a result (a rig, or an error
    /// that names the file), never a panic; a rig that loads answers every later question.
    #[test]
    fn mutated_rig_files_are_a_result(
        which in 0usize..2,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let [(name, mut bytes), ..] = {
            let mut files = shipped();
            files.rotate_left(which);
            files
        };
        for e in edits {
            let len = bytes.len().max(1);
            match e {
                Edit::Replace(at, b) => {
                    if !bytes.is_empty() {
                        bytes[at % len] = b;
                    }
                }
                Edit::Delete(at, n) => {
                    let at = at % len;
                    bytes.drain(at..(at + n).min(bytes.len()));
                }
                Edit::Insert(at, s) => {
                    let at = at % (bytes.len() + 1);
                    bytes.splice(at..at, s.bytes());
                }
            }
        }
        let image = std::fs::read(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/character.png"),
        )
        .unwrap();
        let loaded = parse_bytes(name, &bytes)
            .and_then(|file| Rig::from_file(name, file, Some(&image), &Limits::default()));
        match loaded {
            Ok(rig) => {
                let _ = rig.settings.estimate(&rig.cage);
                let _ = rig.bake_key();
            }
            Err(e) => prop_assert!(e.to_string().starts_with(name), "{e}"),
        }
    }
}

#[test]
fn vertices_merged_by_f32_are_named_as_such() {
    // Around 1e7, f32 resolves 1.0: a cage 1 wide there has its vertices merged by the parse.
    for (centre, merged) in [(1e7f64, true), (3e7, true), (1.0, false), (1e3, false)] {
        let cage: Vec<String> = [
            (-0.5, -0.5),
            (0.5, -0.5),
            (0.5, 0.5),
            (0.5, 0.5),
            (-0.5, 0.5),
        ]
        .iter()
        .map(|(x, y)| format!("({}, {})", centre + x, centre + y))
        .collect();
        let text = format!(
            "(cage: [{}], mesh: (positions: [], triangles: []))",
            cage.join(", ")
        );
        let err = load(&text, None).unwrap_err();
        assert_eq!(
            matches!(err, CageFileError::Precision { .. }),
            merged,
            "{centre}: {err}"
        );
        assert!(err.to_string().contains(" coincide at "), "{err}");
    }
}
