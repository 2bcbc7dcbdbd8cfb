//! `harmonic-cage render`: the (deformed) mesh, its cage and overlays drawn to a PNG on the CPU
//! with tiny-skia; no GPU needed. The README's pictures and the image tests come from here.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use glam::{DVec2, Vec2};
use harmonic_cage::{Binding, Grid, Label, Labels};
use harmonic_cage_rig::{Character, Limits, PartRows, Rig, check_png, quoted, sibling};
use tiny_skia::{
    Color, FillRule, FilterQuality, Paint, PathBuilder, Pattern, Pixmap, Rect, SpreadMode, Stroke,
    Transform,
};

use crate::input::InputError;

/// `render` arguments.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The rig file.
    pub rig: PathBuf,
    /// Pose the cage with this clip (default: the rest pose).
    #[arg(long)]
    pub clip: Option<String>,
    /// Seconds into the clip.
    #[arg(long, default_value_t = 0.0)]
    pub time: f32,
    /// Overlays, any of: `labels` (grid cells on the rest cage), `weights:I` (vertex I's weight
    /// as a heat map), `mesh` (wireframe), `rigging` (the file's vertex groups, green, and
    /// its sockets, where the pose takes them, with their direction; `parts`, its old name, is
    /// read the same), `vertices` (each cage vertex's index beside it). Repeat the flag for
    /// several.
    #[arg(long)]
    pub overlay: Vec<String>,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Largest solve accepted, in MiB (default 1024, what a game's bind may take).
    #[arg(long, value_name = "MIB")]
    pub memory_budget: Option<u64>,
    /// Size of the longer side of the image, in pixels.
    #[arg(long, default_value_t = 800)]
    pub size: u32,
    /// The part of a layered file whose cage the `labels` and `weights:I` overlays show.
    #[arg(long, value_name = "NAME")]
    pub part: Option<String>,
}

/// The overlays asked for.
#[derive(Debug, Default, PartialEq)]
struct Overlays {
    labels: bool,
    weights: Option<usize>,
    mesh: bool,
    rigging: bool,
    vertices: bool,
}

fn overlays(list: &[String], cage_len: usize) -> Result<Overlays, InputError> {
    let mut o = Overlays::default();
    for item in list {
        match item.as_str() {
            "labels" => o.labels = true,
            "mesh" => o.mesh = true,
            "vertices" => o.vertices = true,
            "rigging" | "parts" => o.rigging = true,
            other => {
                let index = other.strip_prefix("weights:").ok_or_else(|| {
                    format!(
                        "unknown overlay `{other}`: use labels, weights:I, mesh, rigging or \
                         vertices"
                    )
                })?;
                let i: usize = index
                    .parse()
                    .map_err(|_| format!("overlay `{other}`: `{index}` is not a vertex index"))?;
                if i >= cage_len {
                    return Err(format!(
                        "overlay `{other}`: the cage has {cage_len} vertices (0 to {})",
                        cage_len - 1
                    )
                    .into());
                }
                o.weights = Some(i);
            }
        }
    }
    Ok(o)
}

/// World to pixel: y up in the world, down in the image.
struct View {
    min: DVec2,
    scale: f64,
    height: f64,
}

impl View {
    fn fit(points: impl Iterator<Item = DVec2>, size: u32) -> (Self, u32, u32) {
        let (mut min, mut max) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in points {
            min = min.min(p);
            max = max.max(p);
        }
        let margin = (max - min).max_element() * 0.05;
        let (min, max) = (min - margin, max + margin);
        let extent = max - min;
        let scale = size as f64 / extent.max_element();
        let (w, h) = (
            (extent.x * scale).ceil() as u32,
            (extent.y * scale).ceil() as u32,
        );
        (
            Self {
                min,
                scale,
                height: h as f64,
            },
            w.max(1),
            h.max(1),
        )
    }

    fn px(&self, p: DVec2) -> (f32, f32) {
        let q = (p - self.min) * self.scale;
        (q.x as f32, (self.height - q.y) as f32)
    }
}

fn rgb(r: u8, g: u8, b: u8) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(r, g, b, 255);
    paint.anti_alias = false;
    paint
}

/// Heat map: 0 dark blue, 1 yellow; negative weights magenta, so they stand out.
fn heat(w: f32) -> (u8, u8, u8) {
    if w < -1e-4 {
        return (220, 0, 200);
    }
    let t = w.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32| (a + (b - a) * t) as u8;
    (lerp(30.0, 255.0), lerp(40.0, 220.0), lerp(120.0, 40.0))
}

pub fn run(args: RenderArgs) -> Result<(), InputError> {
    let limits = Limits {
        memory_budget: crate::input::budget_bytes(args.memory_budget),
        ..Limits::default()
    };
    let file = args.rig.to_string_lossy().to_string();
    let character = Character::load(&args.rig, &limits)?;
    let selected = selected_part(&character, args.part.as_deref(), &args.overlay)
        .map_err(|e| format!("{file}: {e}"))?;
    let overlays = overlays(&args.overlay, character.parts[selected].rig.cage.len())?;
    let rows = bindings(&character)?;
    if let Some(name) = &args.clip
        && !character
            .parts
            .iter()
            .any(|p| p.rig.clips.contains_key(name))
    {
        return Err(format!(
            "{file}: no clip `{name}` (clips: {})",
            character.clip_names().join(", ")
        )
        .into());
    }
    let own = character.own_poses(args.clip.as_deref(), args.time);
    let cages = character
        .compose(&own, &rows)
        .map_err(|e| format!("{file}: {e}"))?;
    let posed = rows
        .iter()
        .zip(&cages)
        .map(|(rows, cage)| rows.mesh.deform(cage))
        .collect::<Result<Vec<_>, _>>()?;
    let all = character
        .parts
        .iter()
        .flat_map(|p| p.rig.cage.vertices().iter().copied())
        .chain(cages.iter().chain(&posed).flatten().map(|p| p.as_dvec2()));
    let (view, width, height) = View::fit(all, args.size.clamp(16, 8192));
    let mut pixmap = Pixmap::new(width, height).ok_or("image size out of range")?;
    pixmap.fill(Color::from_rgba8(244, 241, 234, 255));

    if overlays.labels {
        draw_labels(&mut pixmap, &view, &character.parts[selected].rig)?;
    }
    for k in character.draw_order(args.clip.as_deref(), args.time) {
        let rig = &character.parts[k].rig;
        let texture = texture(rig, &file, &limits)?;
        let weights = overlays.weights.filter(|_| k == selected);
        draw_mesh(
            &mut pixmap,
            &view,
            rig,
            &posed[k],
            &rows[k].mesh,
            weights,
            texture.as_ref(),
        );
    }
    for (k, part) in character.parts.iter().enumerate() {
        if overlays.mesh {
            draw_wireframe(&mut pixmap, &view, &part.rig, &posed[k]);
        }
        let weights = overlays.weights.filter(|_| k == selected);
        draw_cage(&mut pixmap, &view, &cages[k], weights);
        if overlays.rigging {
            draw_rigging(&mut pixmap, &view, &part.rig, &cages[k], &rows[k].sockets)
                .map_err(|e| format!("{}: {e}", part.rig.name))?;
        }
        if overlays.vertices {
            draw_indices(&mut pixmap, &view, &cages[k]);
        }
    }
    pixmap
        .save_png(&args.out)
        .map_err(|e| format!("{}: {e}", args.out.display()))?;
    writeln!(
        std::io::stdout(),
        "{}: {width}x{height} pixels",
        args.out.display()
    )?;
    Ok(())
}

/// The part the `labels` and `weights:I` overlays show: the one `--part` names, the only one,
/// or an error saying which exist.
fn selected_part(
    character: &Character,
    part: Option<&str>,
    overlay: &[String],
) -> Result<usize, String> {
    let names = || {
        character
            .parts
            .iter()
            .map(|p| quoted(&p.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match part {
        Some(name) => character
            .part(name)
            .ok_or_else(|| format!("no part {} (parts: {})", quoted(name), names())),
        None if character.parts.len() == 1 => Ok(0),
        None => {
            let per_part = overlay
                .iter()
                .any(|o| o == "labels" || o.starts_with("weights:"));
            if per_part {
                Err(format!(
                    "the `labels` and `weights:I` overlays show one part's cage: name it with \
                     `--part` (parts: {})",
                    names()
                ))
            } else {
                Ok(0)
            }
        }
    }
}

/// Every part's rows: its baked weights next to the file, used the way the game uses them
/// (when they match; with a warning and a solve when they are refused), or solved.
fn bindings(character: &Character) -> Result<Vec<PartRows>, InputError> {
    let mut rows = Vec::with_capacity(character.parts.len());
    for (k, part) in character.parts.iter().enumerate() {
        let baked = character.baked_path(k);
        let part_rows = match std::fs::read(&baked).map(|bytes| character.read_baked(k, &bytes)) {
            Ok(Ok(part_rows)) => part_rows,
            found => {
                if let Ok(Err(e)) = found {
                    eprintln!("{baked}: not used, solving instead: {e}");
                }
                let all = part
                    .rig
                    .bind_all()
                    .map_err(|e| format!("{}: {e}", part.rig.name))?;
                PartRows::split(&part.rig, all)
            }
        };
        rows.push(part_rows);
    }
    Ok(rows)
}

/// The image a part's mesh is drawn with, decoded (its header's size checked before
/// tiny-skia allocates it).
fn texture(rig: &Rig, file: &str, limits: &Limits) -> Result<Option<Pixmap>, InputError> {
    let Some(image) = rig.file.image() else {
        return Ok(None);
    };
    let path = sibling(file, image);
    let bytes = std::fs::read(&path).map_err(|e| format!("{path}: {e}"))?;
    check_png(&bytes, limits).map_err(|e| format!("{path}: {e}"))?;
    Ok(Some(
        Pixmap::decode_png(&bytes).map_err(|e| format!("{path}: {e}"))?,
    ))
}

/// A part's posed mesh: textured where it has a texture and uvs, as a heat map of cage vertex
/// `weights`' weight when asked, flat otherwise.
fn draw_mesh(
    pixmap: &mut Pixmap,
    view: &View,
    rig: &Rig,
    posed: &[Vec2],
    binding: &Binding,
    weights: Option<usize>,
    texture: Option<&Pixmap>,
) {
    for tri in &rig.triangles {
        let corners = tri.map(|v| posed[v as usize]);
        match (weights, texture, &rig.uvs) {
            (Some(i), _, _) => {
                let w = tri
                    .iter()
                    .map(|&v| binding.weight(v as usize, i))
                    .sum::<f32>()
                    / 3.0;
                let (r, g, b) = heat(w);
                fill_triangle(pixmap, view, corners, &rgb(r, g, b));
            }
            (None, Some(texture), Some(uvs)) => {
                let uv = tri.map(|v| Vec2::from(uvs[v as usize]));
                if let Some(paint) = textured(texture, view, uv, corners) {
                    fill_triangle(pixmap, view, corners, &paint);
                }
            }
            _ => fill_triangle(pixmap, view, corners, &rgb(157, 180, 216)),
        }
    }
}

/// A part's mesh edges, as posed.
fn draw_wireframe(pixmap: &mut Pixmap, view: &View, rig: &Rig, posed: &[Vec2]) {
    let mut paint = Paint::default();
    paint.set_color_rgba8(70, 70, 80, 170);
    paint.anti_alias = true;
    let stroke = Stroke {
        width: 0.6,
        ..Stroke::default()
    };
    for [a, b] in harmonic_cage::mesh_edges(&rig.triangles) {
        line(
            pixmap,
            view,
            posed[a as usize],
            posed[b as usize],
            &paint,
            &stroke,
        );
    }
}

/// A paint that maps the texture onto one posed triangle: the affine map taking the triangle's
/// texture-pixel corners to its screen corners, so the texture deforms with the mesh. `None` for a
/// triangle with no area in texture space.
fn textured<'a>(
    texture: &'a Pixmap,
    view: &View,
    uv: [Vec2; 3],
    corners: [Vec2; 3],
) -> Option<Paint<'a>> {
    let size = Vec2::new(texture.width() as f32, texture.height() as f32);
    let t = uv.map(|c| (c * size).as_dvec2());
    let s = corners.map(|c| {
        let (x, y) = view.px(c.as_dvec2());
        DVec2::new(x as f64, y as f64)
    });
    let texture_basis = glam::DMat2::from_cols(t[1] - t[0], t[2] - t[0]);
    if texture_basis.determinant().abs() < 1e-12 {
        return None;
    }
    let linear = glam::DMat2::from_cols(s[1] - s[0], s[2] - s[0]) * texture_basis.inverse();
    let offset = s[0] - linear * t[0];
    let transform = Transform::from_row(
        linear.x_axis.x as f32,
        linear.x_axis.y as f32,
        linear.y_axis.x as f32,
        linear.y_axis.y as f32,
        offset.x as f32,
        offset.y as f32,
    );
    Some(Paint {
        anti_alias: false,
        shader: Pattern::new(
            texture.as_ref(),
            SpreadMode::Pad,
            FilterQuality::Bilinear,
            1.0,
            transform,
        ),
        ..Paint::default()
    })
}

fn fill_triangle(pixmap: &mut Pixmap, view: &View, [a, b, c]: [Vec2; 3], paint: &Paint) {
    let mut path = PathBuilder::new();
    let (ax, ay) = view.px(a.as_dvec2());
    path.move_to(ax, ay);
    for p in [b, c] {
        let (x, y) = view.px(p.as_dvec2());
        path.line_to(x, y);
    }
    path.close();
    if let Some(path) = path.finish() {
        pixmap.fill_path(&path, paint, FillRule::Winding, Transform::identity(), None);
        // A hairline of the same colour closes the seams between neighbouring triangles.
        let stroke = Stroke {
            width: 0.8,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, paint, &stroke, Transform::identity(), None);
    }
}

fn line(pixmap: &mut Pixmap, view: &View, a: Vec2, b: Vec2, paint: &Paint, stroke: &Stroke) {
    let mut path = PathBuilder::new();
    let (ax, ay) = view.px(a.as_dvec2());
    let (bx, by) = view.px(b.as_dvec2());
    path.move_to(ax, ay);
    path.line_to(bx, by);
    if let Some(path) = path.finish() {
        pixmap.stroke_path(&path, paint, stroke, Transform::identity(), None);
    }
}

/// Grid cells on the rest cage: interior green, boundary orange, exterior grey.
fn draw_labels(pixmap: &mut Pixmap, view: &View, rig: &Rig) -> Result<(), InputError> {
    let grid = Grid::fit(
        &rig.cage,
        rig.settings.resolution,
        rig.settings.memory_budget,
    )?;
    let labels = Labels::new(&rig.cage, &grid);
    let side = (grid.spacing * view.scale) as f32;
    for j in 0..grid.cells_y as usize {
        for i in 0..grid.cells_x as usize {
            let paint = match labels.cell(i, j) {
                Label::Interior => rgb(200, 230, 200),
                Label::Boundary => rgb(245, 200, 140),
                Label::Exterior => rgb(228, 226, 222),
            };
            let (x, y) = view.px(grid.node_position(i, j + 1));
            if let Some(rect) = Rect::from_xywh(x, y, side.max(1.0), side.max(1.0)) {
                pixmap.fill_rect(rect, &paint, Transform::identity(), None);
            }
        }
    }
    Ok(())
}

fn draw_cage(pixmap: &mut Pixmap, view: &View, pose: &[Vec2], selected: Option<usize>) {
    let mut paint = rgb(192, 57, 43);
    paint.anti_alias = true;
    let stroke = Stroke {
        width: 2.0,
        ..Stroke::default()
    };
    for k in 0..pose.len() {
        line(
            pixmap,
            view,
            pose[k],
            pose[(k + 1) % pose.len()],
            &paint,
            &stroke,
        );
    }
    for (k, p) in pose.iter().enumerate() {
        let (x, y) = view.px(p.as_dvec2());
        let (r, dot) = if Some(k) == selected {
            (6.0, rgb(255, 220, 0))
        } else {
            (3.5, paint.clone())
        };
        if let Some(circle) = PathBuilder::from_circle(x, y, r) {
            pixmap.fill_path(
                &circle,
                &dot,
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

/// The colour of group vertices in the `rigging` overlay.
pub const GROUP_COLOUR: (u8, u8, u8) = (40, 160, 60);
/// The colour of sockets in the `rigging` overlay.
pub const SOCKET_COLOUR: (u8, u8, u8) = (30, 90, 220);

/// The `rigging` overlay: every group's vertices on the posed cage, and every socket where the
/// pose takes it (its frame points' `rows`, deformed: the socket's frame, as the game places a
/// `CageSocket`), with a tick along its posed direction.
fn draw_rigging(
    pixmap: &mut Pixmap,
    view: &View,
    rig: &Rig,
    pose: &[Vec2],
    rows: &Binding,
) -> Result<(), String> {
    let dot = |pixmap: &mut Pixmap, p: Vec2, r: f32, (cr, cg, cb): (u8, u8, u8)| {
        let (x, y) = view.px(p.as_dvec2());
        if let Some(circle) = PathBuilder::from_circle(x, y, r) {
            pixmap.fill_path(
                &circle,
                &rgb(cr, cg, cb),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    };
    for vertices in rig.rigging.groups.values() {
        for &v in vertices {
            dot(pixmap, pose[v], 5.0, GROUP_COLOUR);
        }
    }
    if rig.rigging.sockets.is_empty() {
        return Ok(());
    }
    // The sockets' own frame points (their reach shrinks near the boundary, so all three are
    // inside the cage), bound and deformed as the game does, and each socket's frame from them.
    let sockets: Vec<_> = rig.rigging.sockets.values().collect();
    let posed = rows.deform(pose).map_err(|e| format!("sockets: {e}"))?;
    let (cr, cg, cb) = SOCKET_COLOUR;
    let mut paint = rgb(cr, cg, cb);
    paint.anti_alias = true;
    let stroke = Stroke {
        width: 2.5,
        ..Stroke::default()
    };
    for (socket, frame) in sockets.iter().zip(posed.chunks_exact(3)) {
        let frame = socket.frame([frame[0], frame[1], frame[2]]);
        let tick = frame.position + Vec2::from_angle(frame.rotation) * (18.0 / view.scale as f32);
        line(pixmap, view, frame.position, tick, &paint, &stroke);
        dot(pixmap, frame.position, 5.0, SOCKET_COLOUR);
    }
    Ok(())
}

/// Each vertex's index in small digits beside it, outward from the polygon's centre.
fn draw_indices(pixmap: &mut Pixmap, view: &View, pose: &[Vec2]) {
    let centre = pose.iter().copied().sum::<Vec2>() / pose.len().max(1) as f32;
    let ink = rgb(20, 20, 30);
    let mut halo = rgb(255, 255, 255);
    halo.set_color_rgba8(255, 255, 255, 210);
    for (k, &p) in pose.iter().enumerate() {
        let (x, y) = view.px(p.as_dvec2());
        let (cx, cy) = view.px(centre.as_dvec2());
        let out = Vec2::new(x - cx, y - cy).normalize_or_zero() * 12.0;
        let text = k.to_string();
        let width = text.len() as f32 * 8.0;
        let (left, top) = (x + out.x - width / 2.0, y + out.y - 6.0);
        if let Some(rect) = Rect::from_xywh(left - 2.0, top - 2.0, width + 2.0, 14.0) {
            pixmap.fill_rect(rect, &halo, Transform::identity(), None);
        }
        for (i, digit) in text.bytes().enumerate() {
            let rows = DIGITS[(digit - b'0') as usize];
            for (r, row) in rows.iter().enumerate() {
                for c in 0..3 {
                    if row & (0b100 >> c) != 0 {
                        let px = left + i as f32 * 8.0 + c as f32 * 2.0;
                        if let Some(rect) = Rect::from_xywh(px, top + r as f32 * 2.0, 2.0, 2.0) {
                            pixmap.fill_rect(rect, &ink, Transform::identity(), None);
                        }
                    }
                }
            }
        }
    }
}

/// A 3 x 5 pixel font of the digits, a row per entry, the high bit leftmost.
const DIGITS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
];
