//! End to end: `render`, the mesh where it is, the overlays, and its errors.

use std::path::Path;

use crate::commands::{run, scratch, stderr};

/// Decodes an RGBA PNG written by `render`.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    (info.width, info.height, buffer)
}

#[test]
fn render_draws_the_mesh_where_the_mesh_is() {
    let dir = scratch("render");
    let png = dir.join("flag.png");
    let out = run(&[
        "render",
        "assets/flag.cage.ron",
        "--size",
        "400",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, h, pixels) = read_png(&png);
    let at = |x: u32, y: u32| {
        let k = 4 * (y * w + x) as usize;
        [pixels[k], pixels[k + 1], pixels[k + 2]]
    };
    // The flag (no texture) is drawn in its flat mesh colour; the view frames the cage with a 5 %
    // margin, so the image centre is on the mesh and the corners are background.
    assert_eq!(at(w / 2, h / 2), [157, 180, 216], "centre");
    assert_eq!(at(1, 1), [244, 241, 234], "corner");
    let mesh = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| at(x, y) == [157, 180, 216])
        .count();
    let share = mesh as f64 / (w * h) as f64;
    assert!(
        (0.4..0.9).contains(&share),
        "mesh covers {share} of the image"
    );
}

#[test]
fn render_overlays_and_a_posed_textured_character() {
    let dir = scratch("render2");
    let png = dir.join("character.png");
    let out = run(&[
        "render",
        "assets/character.cage.ron",
        "--clip",
        "jump",
        "--time",
        "0.3",
        "--overlay",
        "weights:4",
        "--overlay",
        "labels",
        "--overlay",
        "mesh",
        "--size",
        "300",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, h, _) = read_png(&png);
    assert!(w > 100 && h > 100);
    // `parts`: the groups' vertices (green) and the sockets (blue) drawn where the pose takes
    // them; none of either colour without the overlay.
    let count = |png: &Path, (r, g, b): (u8, u8, u8)| {
        let (_, _, pixels) = read_png(png);
        pixels
            .chunks_exact(4)
            .filter(|p| p[0] == r && p[1] == g && p[2] == b)
            .count()
    };
    let parts = dir.join("parts.png");
    for (overlay, with) in [(Some("parts"), true), (None, false)] {
        let mut args = vec!["render", "assets/character.cage.ron", "--clip", "jump"];
        args.extend([
            "--time",
            "0.3",
            "--size",
            "300",
            "--out",
            parts.to_str().unwrap(),
        ]);
        if let Some(o) = overlay {
            args.extend(["--overlay", o]);
        }
        let out = run(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let (sockets, groups) = (count(&parts, (30, 90, 220)), count(&parts, (40, 160, 60)));
        assert_eq!(
            (sockets > 20, groups > 100),
            (with, with),
            "{sockets} {groups}"
        );
        // The groups' names, in a darker green: a few pixels of ink a letter.
        let names = count(&parts, (20, 80, 30));
        assert_eq!(names > 300, with, "{names}");
        assert_eq!(
            (sockets == 0, groups == 0),
            (!with, !with),
            "{sockets} {groups}"
        );
    }
    let bad = run(&[
        "render",
        "assets/character.cage.ron",
        "--overlay",
        "weights:99",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("the cage has 26 vertices"),
        "{}",
        stderr(&bad)
    );
    let bad = run(&[
        "render",
        "assets/character.cage.ron",
        "--clip",
        "dance",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        stderr(&bad).contains("no clip `dance` (clips: idle, jump, walk)"),
        "{}",
        stderr(&bad)
    );
}

/// `--frames N` writes N numbered pictures of one size (the whole clip's bounds frame them
/// all) showing the clip's motion; `--background transparent` leaves alpha 0 where nothing is
/// drawn; `--frames` needs a clip.
#[test]
fn render_writes_a_clip_as_frames_on_a_transparent_background() {
    let dir = scratch("frames");
    let out = dir.join("wave.png");
    let done = run(&[
        "render",
        "assets/flag.cage.ron",
        "--clip",
        "wave",
        "--frames",
        "5",
        "--background",
        "transparent",
        "--size",
        "200",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(done.status.success(), "{}", stderr(&done));
    let frames: Vec<_> = (0..5)
        .map(|k| read_png(&dir.join(format!("wave-{k:03}.png"))))
        .collect();
    assert!(!out.exists(), "the frames are numbered");
    let (w, h, first) = &frames[0];
    for (fw, fh, _) in &frames {
        assert_eq!((fw, fh), (w, h), "one framing for the whole clip");
    }
    // Corners are empty; the mesh's middle is drawn, opaque.
    assert_eq!(first[3], 0, "a transparent corner");
    let drawn = first.chunks_exact(4).filter(|p| p[3] == 255).count();
    assert!(drawn > (w * h / 10) as usize, "{drawn} opaque pixels");
    // The wave moves: some frames differ from the first.
    assert!(
        frames[1..].iter().any(|(_, _, pixels)| pixels != first),
        "the clip's motion shows"
    );
    let paper = dir.join("paper.png");
    let done = run(&[
        "render",
        "assets/flag.cage.ron",
        "--out",
        paper.to_str().unwrap(),
    ]);
    assert!(done.status.success());
    assert_eq!(read_png(&paper).2[3], 255, "the paper background is opaque");
    let without_clip = run(&[
        "render",
        "assets/flag.cage.ron",
        "--frames",
        "3",
        "--out",
        paper.to_str().unwrap(),
    ]);
    assert_eq!(without_clip.status.code(), Some(2));
    assert!(
        stderr(&without_clip).contains("--clip"),
        "{}",
        stderr(&without_clip)
    );
    let too_many = run(&[
        "render",
        "assets/flag.cage.ron",
        "--clip",
        "wave",
        "--frames",
        "0",
        "--out",
        paper.to_str().unwrap(),
    ]);
    assert!(
        stderr(&too_many).contains("`--frames` must be from 1 to 10000, got 0"),
        "{}",
        stderr(&too_many)
    );
}

/// A pose the check finds tangled is marked in the fault colour, with the check's words on the
/// picture and on stdout; swept over the clip, exactly the times past the fold (t = 2/3, where
/// vertex 2 crosses edge 0) are marked, and the clean ones carry no fault colour at all.
#[test]
fn render_marks_a_tangled_pose_in_red_with_the_checks_words() {
    let dir = scratch("render-tangled");
    let png = dir.join("fold.png");
    for k in 0..=12 {
        let t = k as f32 / 12.0;
        let time = t.to_string();
        let out = run(&[
            "render",
            "tests/broken/clip_folds_cage.cage.ron",
            "--clip",
            "fold",
            "--time",
            &time,
            "--size",
            "300",
            "--out",
            png.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let (_, _, pixels) = read_png(&png);
        let red = pixels
            .chunks_exact(4)
            .filter(|p| (p[0], p[1], p[2]) == (230, 0, 20))
            .count();
        // Only strictly past the fold: at 2/3 vertex 2 lies on edge 0, touching, not crossing.
        let folded = t > 2.0 / 3.0 + 1e-3;
        if folded {
            assert!(
                text.contains("tangled: the cage intersects itself: edges 0 and 2"),
                "t = {t}: {text}"
            );
            assert!(red > 500, "t = {t}: {red} pixels of the fault colour");
        } else if t < 2.0 / 3.0 - 1e-3 {
            assert!(!text.contains(": tangled:"), "t = {t}: {text}");
            assert_eq!(red, 0, "t = {t}");
        }
    }
}
