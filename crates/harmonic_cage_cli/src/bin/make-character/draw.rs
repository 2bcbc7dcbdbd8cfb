//! The example figure drawn with tiny-skia, whole (`character.png`) or piece by piece (the
//! layered character's pictures and their attachments).

use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

use super::{HEIGHT, WIDTH};

/// Which of the figure's pieces a picture holds (left first in each pair), and how.
#[derive(Clone, Copy, Default)]
pub(super) struct Pieces {
    pub legs: [bool; 2],
    pub arms: [bool; 2],
    pub torso: bool,
    pub head: bool,
    /// The hands open, fingers spread (the arms' attachment `open`).
    pub open_hands: bool,
    /// A red cap instead of the hair (the head's attachment `cap`).
    pub cap: bool,
}

impl Pieces {
    /// The whole figure (`character.png`).
    pub const WHOLE: Self = Self {
        legs: [true; 2],
        arms: [true; 2],
        torso: true,
        head: true,
        open_hands: false,
        cap: false,
    };
}

/// Four fingers spread from the hand at `(66 side, 4)`, away from the forearm.
fn open_fingers(pixmap: &mut Pixmap, side: f32, skin: u32) {
    let centre = glam::Vec2::new(66.0 * side, 4.0);
    let along = glam::Vec2::new(13.0 * side, -22.0).normalize();
    for turn in [-0.6f32, -0.2, 0.2, 0.6] {
        let d = glam::Vec2::from_angle(turn).rotate(along);
        let (a, b) = (centre + d * 6.5, centre + d * 11.0);
        limb(pixmap, (a.x, a.y), (b.x, b.y), 3.4, skin);
    }
}

/// World (y up, origin at the centre) to pixel.
pub(super) fn px(x: f32, y: f32) -> (f32, f32) {
    (x + WIDTH as f32 / 2.0, HEIGHT as f32 / 2.0 - y)
}

pub(super) fn paint(hex: u32) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8((hex >> 16) as u8, (hex >> 8) as u8, hex as u8, 255);
    paint.anti_alias = true;
    paint
}

/// A limb: a thick round-capped stroke from `a` to `b`, outlined.
fn limb(pixmap: &mut Pixmap, a: (f32, f32), b: (f32, f32), width: f32, colour: u32) {
    let mut path = PathBuilder::new();
    let (a, b) = (px(a.0, a.1), px(b.0, b.1));
    path.move_to(a.0, a.1);
    path.line_to(b.0, b.1);
    let path = path.finish().expect("a segment");
    for (w, c) in [(width + 3.0, 0x1d1d24), (width, colour)] {
        let stroke = Stroke {
            width: w,
            line_cap: LineCap::Round,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
    }
}

fn ellipse(pixmap: &mut Pixmap, centre: (f32, f32), rx: f32, ry: f32, colour: u32) {
    let (x, y) = px(centre.0, centre.1);
    for (grow, c) in [(1.5, 0x1d1d24), (0.0, colour)] {
        let rect = tiny_skia::Rect::from_xywh(
            x - rx - grow,
            y - ry - grow,
            2.0 * (rx + grow),
            2.0 * (ry + grow),
        )
        .expect("a positive size");
        let path = PathBuilder::from_oval(rect).expect("an oval");
        pixmap.fill_path(
            &path,
            &paint(c),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

fn rect(pixmap: &mut Pixmap, left: f32, top: f32, right: f32, bottom: f32, colour: u32) {
    let (x0, y0) = px(left, top);
    let (x1, y1) = px(right, bottom);
    for (grow, c) in [(1.5, 0x1d1d24), (0.0, colour)] {
        let r = tiny_skia::Rect::from_ltrb(x0 - grow, y0 - grow, x1 + grow, y1 + grow)
            .expect("a rectangle");
        pixmap.fill_rect(r, &paint(c), Transform::identity(), None);
    }
}

/// The figure's `pieces`: legs, arms, torso, head, in that order so the torso covers the joints.
pub(super) fn draw(pieces: Pieces) -> Pixmap {
    const SKIN: u32 = 0xf2c29b;
    const SHIRT: u32 = 0x2f7fd8;
    const TROUSERS: u32 = 0x34495e;
    const SHOES: u32 = 0x8b4a22;
    const HAIR: u32 = 0x5b3a29;
    let mut pixmap = Pixmap::new(WIDTH, HEIGHT).expect("a valid size");
    pixmap.fill(Color::TRANSPARENT);
    for (k, side) in [-1.0f32, 1.0].into_iter().enumerate() {
        if pieces.legs[k] {
            limb(
                &mut pixmap,
                (14.0 * side, -8.0),
                (20.0 * side, -126.0),
                18.0,
                TROUSERS,
            );
            ellipse(&mut pixmap, (22.0 * side, -135.0), 13.0, 7.0, SHOES);
        }
        if !pieces.arms[k] {
            continue;
        }
        limb(
            &mut pixmap,
            (34.0 * side, 62.0),
            (51.0 * side, 30.0),
            13.0,
            SHIRT,
        );
        limb(
            &mut pixmap,
            (51.0 * side, 30.0),
            (64.0 * side, 8.0),
            11.0,
            SKIN,
        );
        // Spread fingers under the palm's edge.
        if pieces.open_hands {
            open_fingers(&mut pixmap, side, SKIN);
        }
        ellipse(&mut pixmap, (66.0 * side, 4.0), 7.5, 7.5, SKIN);
    }
    if pieces.torso {
        torso(&mut pixmap, SKIN, SHIRT);
    }
    if pieces.head {
        head(&mut pixmap, SKIN, HAIR, pieces.cap);
    }
    pixmap
}

fn torso(pixmap: &mut Pixmap, skin: u32, shirt: u32) {
    rect(pixmap, -26.0, 70.0, 26.0, -12.0, shirt);
    rect(pixmap, -26.0, -2.0, 26.0, -12.0, 0x3b2a1e); // belt
    rect(pixmap, -4.0, -3.0, 4.0, -11.0, 0xd4af37); // buckle
    rect(pixmap, -7.0, 80.0, 7.0, 68.0, skin); // neck
}

/// The head: ponytail, face, hair (or, with `cap`, a red cap over it), hair tie, eyes, smile.
fn head(pixmap: &mut Pixmap, skin: u32, hair_colour: u32, cap: bool) {
    // A ponytail out of the back of the head, to the right (on a spring in the rig file): a
    // tapering lock under the head and the cap, inside the cage's vertices 21 to 25 with a few
    // units to spare, and a hair tie where it leaves the head.
    let mut tail = PathBuilder::new();
    let p = [
        px(12.0, 132.0),
        px(30.0, 140.0),
        px(58.0, 139.0),
        px(80.0, 129.0),
        px(85.0, 124.0),
        px(79.0, 119.0),
        px(62.0, 116.0),
        px(44.0, 126.0),
        px(30.0, 130.0),
        px(12.0, 126.0),
    ];
    tail.move_to(p[0].0, p[0].1);
    tail.cubic_to(p[1].0, p[1].1, p[2].0, p[2].1, p[3].0, p[3].1);
    tail.quad_to(p[4].0, p[4].1, p[5].0, p[5].1);
    tail.cubic_to(p[6].0, p[6].1, p[7].0, p[7].1, p[8].0, p[8].1);
    tail.line_to(p[9].0, p[9].1);
    tail.close();
    pixmap.fill_path(
        &tail.finish().expect("a closed path"),
        &paint(hair_colour),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
    ellipse(pixmap, (0.0, 100.0), 25.0, 26.0, skin);
    // Hair: a cap over the top of the head.
    let (cx, cy) = px(0.0, 104.0);
    let mut hair = PathBuilder::new();
    hair.move_to(cx - 26.0, cy);
    hair.cubic_to(cx - 26.0, cy - 34.0, cx + 26.0, cy - 34.0, cx + 26.0, cy);
    hair.line_to(cx + 18.0, cy - 6.0);
    hair.line_to(cx - 18.0, cy - 6.0);
    hair.close();
    let hair = hair.finish().expect("a closed path");
    pixmap.fill_path(
        &hair,
        &paint(if cap { 0xc8302c } else { hair_colour }),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
    if cap {
        // The cap's band and its bobble.
        rect(pixmap, -24.0, 108.0, 24.0, 104.0, 0xf4f1ea);
        ellipse(pixmap, (0.0, 131.0), 4.5, 4.5, 0xf4f1ea);
    }
    ellipse(pixmap, (40.0, 131.0), 3.0, 4.5, 0xd23c3c);
    for side in [-1.0f32, 1.0] {
        ellipse(pixmap, (9.0 * side, 98.0), 3.0, 3.5, 0x1d1d24);
    }
    // A smile.
    let mut smile = PathBuilder::new();
    let (sx, sy) = px(-9.0, 88.0);
    smile.move_to(sx, sy);
    smile.quad_to(sx + 9.0, sy + 8.0, sx + 18.0, sy);
    let stroke = Stroke {
        width: 2.0,
        line_cap: LineCap::Round,
        ..Stroke::default()
    };
    pixmap.stroke_path(
        &smile.finish().expect("a curve"),
        &paint(0x7a2e2e),
        &stroke,
        Transform::identity(),
        None,
    );
}
