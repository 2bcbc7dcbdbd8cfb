//! Looks at the screenshots `scripts/screenshots.sh DIR` rendered (a real window, Xvfb, Mesa's
//! software Vulkan): not blank, the character's colours where the character stands, the editor's
//! panel and heat map present.
//!
//! Needs the pictures, so it is ignored by default; run it after the script:
//! `HARMONIC_CAGE_SCREENSHOTS=DIR cargo test -p harmonic_cage_examples --test screenshots -- --ignored`

use std::path::PathBuf;

struct Picture {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

impl Picture {
    fn load(name: &str) -> Self {
        let dir = std::env::var("HARMONIC_CAGE_SCREENSHOTS")
            .expect("set HARMONIC_CAGE_SCREENSHOTS to the folder scripts/screenshots.sh wrote");
        let path = PathBuf::from(dir).join(name);
        let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        let channels = info.color_type.samples();
        let rgb = buffer[..info.buffer_size()]
            .chunks_exact(channels)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        Self {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    fn at(&self, x: u32, y: u32) -> [u8; 3] {
        self.rgb[(y * self.width + x) as usize]
    }

    /// Pixels of the rectangle `[x0, x1) x [y0, y1)` close to `colour`.
    fn count(
        &self,
        (x0, x1): (u32, u32),
        (y0, y1): (u32, u32),
        colour: [u8; 3],
        tolerance: i32,
    ) -> usize {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| close(self.at(x, y), colour, tolerance))
            .count()
    }

    fn everywhere(&self, colour: [u8; 3], tolerance: i32) -> usize {
        self.count((0, self.width), (0, self.height), colour, tolerance)
    }
}

fn close(a: [u8; 3], b: [u8; 3], tolerance: i32) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (*x as i32 - *y as i32).abs() <= tolerance)
}

const SHIRT: [u8; 3] = [47, 127, 216];
const SKIN: [u8; 3] = [242, 194, 155];
const SKY: [u8; 3] = [158, 204, 237];

/// The player stands at world (-300, -102): screen x 340; its torso centre (local y 30) is at
/// screen y 432 and its head (local y 100) at 362, the window being 1280 x 720 around the origin.
const PLAYER_BOX: ((u32, u32), (u32, u32)) = ((250, 430), (210, 615));

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_game_shows_the_character_where_it_stands() {
    let game = Picture::load("game.png");
    assert_eq!((game.width, game.height), (1280, 720));
    // Not blank: sky at the top, and many colours.
    assert!(game.count((0, 1280), (60, 120), SKY, 12) > 1280 * 50, "sky");
    let mut colours: Vec<[u8; 3]> = game.rgb.clone();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 200, "{} colours", colours.len());
    // The shirt fills the torso; the face is skin; and the shirt's blue is nowhere else.
    let torso = game.count((320, 360), (412, 452), SHIRT, 30);
    assert!(
        torso > 40 * 40 * 7 / 10,
        "torso: {torso} shirt pixels of 1600"
    );
    let face = game.count((330, 350), (355, 372), SKIN, 30);
    assert!(face > 20 * 17 / 2, "face: {face} skin pixels");
    let (xs, ys) = PLAYER_BOX;
    let inside = game.count(xs, ys, SHIRT, 30);
    let all = game.everywhere(SHIRT, 30);
    assert!(
        inside as f64 >= 0.98 * all as f64,
        "{inside} of {all} shirt pixels on the character"
    );
}

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_editor_shows_its_panel_the_twin_and_the_heat_map() {
    let editor = Picture::load("editor.png");
    let game = Picture::load("game.png");
    // The side panel (egui's dark theme) on the right.
    let dark = (1000..1280)
        .flat_map(|x| (200..700).map(move |y| (x, y)))
        .filter(|&(x, y)| editor.at(x, y).iter().all(|c| *c < 70))
        .count();
    assert!(dark > 280 * 500 / 2, "panel: {dark} dark pixels");
    // The heat map's bright end (the selected vertex, the left foot) shows.
    let hot = editor
        .rgb
        .iter()
        .filter(|p| p[0] > 180 && p[1] > 150 && p[2] < 110)
        .count();
    assert!(hot > 30, "{hot} hot pixels");
    // The mean value twin stands beside the player (x 610): the character's pixels are there in the
    // editor and not in the game.
    let twin_area = ((540, 680), (300, 600));
    let differs = (twin_area.0.0..twin_area.0.1)
        .flat_map(|x| (twin_area.1.0..twin_area.1.1).map(move |y| (x, y)))
        .filter(|&(x, y)| !close(editor.at(x, y), game.at(x, y), 20))
        .count();
    assert!(
        differs > 3000,
        "twin: {differs} pixels differ from the game"
    );
}

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn sixteen_characters_are_on_screen() {
    let crowd = Picture::load("crowd.png");
    let game = Picture::load("game.png");
    // Far more shirt than one character has.
    assert!(crowd.everywhere(SHIRT, 30) > 3 * game.everywhere(SHIRT, 30));
}

/// Where the game printed the sword at the screenshot's frame (`sword at (x, y) along (dx, dy)`,
/// window pixels from the top left): the socket entity's place, which the headless tests check
/// against the core's deformation.
fn sword(name: &str) -> (f32, f32, f32, f32) {
    let dir = std::env::var("HARMONIC_CAGE_SCREENSHOTS").expect("the screenshots' folder");
    let text = std::fs::read_to_string(PathBuf::from(dir).join(format!("{name}.txt"))).unwrap();
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("sword at ("))
        .unwrap_or_else(|| panic!("{name}.txt names no sword: {text}"));
    let numbers: Vec<f32> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    (numbers[0], numbers[1], numbers[2], numbers[3])
}

/// The blade's colour (`game::BLADE_COLOUR`) as rendered.
const BLADE: [u8; 3] = [204, 214, 230];

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_sword_is_in_the_hand_in_two_clips() {
    for name in ["game", "walk"] {
        let picture = Picture::load(&format!("{name}.png"));
        let (x, y, dx, dy) = sword(name);
        let near = |cx: f32, cy: f32, r: i32, colour: [u8; 3], tolerance: i32| {
            let (cx, cy) = (cx.round() as i32, cy.round() as i32);
            (cx - r..=cx + r)
                .flat_map(|px| (cy - r..=cy + r).map(move |py| (px, py)))
                .filter(|&(px, py)| {
                    px >= 0
                        && py >= 0
                        && (px as u32) < picture.width
                        && (py as u32) < picture.height
                        && close(picture.at(px as u32, py as u32), colour, tolerance)
                })
                .count()
        };
        // The blade runs from the guard along the socket's direction: blade pixels at most
        // points along it.
        let along: Vec<usize> = (0..16)
            .map(|k| {
                let t = 20.0 + 4.5 * k as f32;
                near(x + t * dx, y + t * dy, 2, BLADE, 24)
            })
            .collect();
        let on_blade = along.iter().filter(|n| **n > 0).count();
        assert!(
            on_blade >= 13,
            "{name}: blade pixels at {on_blade} of 16 points along the sword from ({x}, {y}): {along:?}"
        );
        // And the grip is in the hand: the hand's skin right around it.
        let skin = near(x, y, 10, SKIN, 30);
        assert!(
            skin > 12,
            "{name}: {skin} skin pixels around the grip at ({x}, {y})"
        );
    }
    // The two clips hold it in different places (the hand moves with the clip).
    let (a, b) = (sword("game"), sword("walk"));
    assert!(
        (a.0 - b.0).abs() + (a.1 - b.1).abs() > 5.0,
        "{a:?} and {b:?}"
    );
}

/// The feet the game printed at the screenshot's frame: `(x, y, ground's y, how far the ground
/// is raised there)`, window pixels (y down) and world units.
fn feet(name: &str) -> Vec<(f32, f32, f32, f32)> {
    let dir = std::env::var("HARMONIC_CAGE_SCREENSHOTS").expect("the screenshots' folder");
    let text = std::fs::read_to_string(PathBuf::from(dir).join(format!("{name}.txt"))).unwrap();
    text.lines()
        .filter(|l| l.starts_with("foot_l at (") || l.starts_with("foot_r at ("))
        .map(|line| {
            let numbers: Vec<f32> = line[7..]
                .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
                .filter(|s| !s.is_empty())
                .filter_map(|s| s.parse().ok())
                .collect();
            (numbers[0], numbers[1], numbers[2], numbers[3])
        })
        .collect()
}

const SHOE: [u8; 3] = [139, 74, 34];
const GRASS: [u8; 3] = [77, 158, 64];

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn a_foot_stands_on_the_ground_where_it_is_not_flat() {
    let game = Picture::load("game.png");
    let feet = feet("game");
    assert_eq!(feet.len(), 2, "both feet printed: {feet:?}");
    // One foot is on the hill's slope, raised off the flat ground, the other on the flat.
    let raised: Vec<_> = feet.iter().filter(|f| f.3 > 4.0).collect();
    assert!(!raised.is_empty(), "a foot on raised ground: {feet:?}");
    for &&(x, y, ground, rise) in &raised {
        // The foot's target is on the ground there ...
        assert!(
            (y - ground).abs() < 1.5,
            "the foot's target {y} is on the ground {ground}"
        );
        // ... the shoe is drawn just above it, and the grass right under it.
        let (x, ground) = (x.round() as i32, ground.round() as i32);
        let count = |colour: [u8; 3], ys: std::ops::Range<i32>| {
            (x - 12..=x + 12)
                .flat_map(|px| ys.clone().map(move |py| (px, py)))
                .filter(|&(px, py)| close(game.at(px as u32, py as u32), colour, 30))
                .count()
        };
        // (The shoe's sole is drawn 6 pixels above the cage's, which stands on the ground.)
        let shoe = count(SHOE, ground - 20..ground - 2);
        let grass = count(GRASS, ground + 2..ground + 8);
        assert!(
            shoe > 30,
            "foot raised {rise}: {shoe} shoe pixels just above the ground at {x}"
        );
        assert!(
            grass > 40,
            "foot raised {rise}: {grass} grass pixels under it"
        );
    }
}

/// The player's pose problems a run of the game printed at its screenshot's frame.
fn pose_problems(name: &str) -> usize {
    let dir = std::env::var("HARMONIC_CAGE_SCREENSHOTS").expect("the screenshots' folder");
    let text = std::fs::read_to_string(PathBuf::from(dir).join(format!("{name}.txt"))).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("player pose problems: "))
        .unwrap_or_else(|| panic!("{name}.txt counts no problems: {text}"))
        .trim()
        .parse()
        .unwrap()
}

#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_pointer_in_the_middle_of_the_window_folds_nothing() {
    // Where Xvfb or a window manager puts the pointer at launch: to the right of the player at
    // chest height, across the body from the aiming arm.
    for name in ["centre", "game", "walk"] {
        assert_eq!(pose_problems(name), 0, "{name}: the player's pose folded");
    }
    let centre = Picture::load("centre.png");
    // The face is whole (no arm across it) and the shirt stays on the character.
    let face = centre.count((330, 350), (355, 372), SKIN, 30);
    assert!(face > 20 * 17 / 2, "face: {face} skin pixels");
    let torso = centre.count((320, 360), (412, 452), SHIRT, 30);
    assert!(
        torso > 40 * 40 * 7 / 10,
        "torso: {torso} shirt pixels of 1600"
    );
    let (xs, ys) = PLAYER_BOX;
    let inside = centre.count(xs, ys, SHIRT, 30);
    let all = centre.everywhere(SHIRT, 30);
    assert!(
        inside as f64 >= 0.98 * all as f64,
        "{inside} of {all} shirt pixels"
    );
}

/// The layered character (`HARMONIC_CAGE_LAYERED=1`) aiming right of itself at chest height: its
/// left arm, a part of its own in front of the body, lies across the chest (skin and sleeve where
/// the one-part character shows its shirt), the face and the shirt below the arm whole, and no
/// pose problem in any part.
#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_layered_characters_arm_crosses_the_chest() {
    assert_eq!(pose_problems("layered"), 0, "a part's pose folded");
    let layered = Picture::load("layered.png");
    let game = Picture::load("game.png");
    // The upper chest right of the middle (local x 10 to 40, y 52 to 68).
    let (xs, ys) = ((350, 380), (394, 410));
    let arm = layered.count(xs, ys, SKIN, 30);
    let before = game.count(xs, ys, SKIN, 30);
    assert!(
        arm > 120 && before < 20,
        "skin across the chest: {arm} (one-part game: {before})"
    );
    let face = layered.count((330, 350), (355, 372), SKIN, 30);
    assert!(face > 20 * 17 / 2, "face: {face} skin pixels");
    let belly = layered.count((320, 360), (425, 452), SHIRT, 30);
    assert!(
        belly > 40 * 27 * 7 / 10,
        "shirt under the arm: {belly} pixels"
    );
}

/// The cap's red (`make-character`'s `0xc8302c`).
const CAP: [u8; 3] = [200, 48, 44];

/// The layered character in its `cap` skin (`HARMONIC_CAGE_SKIN=cap`), walking: the head part
/// shows its attachment (the cap's red over the head, which the hair's skinless picture lacks),
/// and no part's pose folds.
#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_cap_skin_puts_the_cap_on_the_layered_character() {
    assert_eq!(pose_problems("layered-cap"), 0, "a part's pose folded");
    // Left of the flag (its red is near the cap's).
    let area = ((0, 1000), (0, 720));
    let cap = Picture::load("layered-cap.png").count(area.0, area.1, CAP, 30);
    let hair = Picture::load("layered.png").count(area.0, area.1, CAP, 30);
    assert!(
        cap > 300 && hair < 100,
        "cap-red pixels: {cap} with the skin, {hair} without"
    );
}

/// The editor example opened on a file other than the example character (`assets/flag.cage.ron`,
/// `HARMONIC_CAGE_OPEN`): its panel on the right, the file's cage drawn for the rig and its twin
/// left of it, and nothing folded.
#[test]
#[ignore = "needs the pictures of scripts/screenshots.sh (see the file's header)"]
fn the_editor_example_opens_any_file() {
    assert_eq!(pose_problems("editor-flag"), 0, "the opened rig folded");
    let editor = Picture::load("editor-flag.png");
    let dark = (1000..1280)
        .flat_map(|x| (200..700).map(move |y| (x, y)))
        .filter(|&(x, y)| editor.at(x, y).iter().all(|c| *c < 70))
        .count();
    assert!(dark > 280 * 500 / 2, "panel: {dark} dark pixels");
    // The cage's orange, in both halves of the canvas (the rig, then its twin).
    let orange = |x0: u32, x1: u32| {
        (x0..x1)
            .flat_map(|x| (0..720).map(move |y| (x, y)))
            .filter(|&(x, y)| {
                let [r, g, b] = editor.at(x, y);
                r > 200 && (80..170).contains(&g) && b < 90
            })
            .count()
    };
    let (rig, twin) = (orange(0, 475), orange(475, 950));
    assert!(rig > 300 && twin > 300, "cage pixels: {rig} and {twin}");
}
