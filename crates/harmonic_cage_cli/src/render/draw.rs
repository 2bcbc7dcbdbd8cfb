//! Drawing for `render`: the world-to-pixel view, the textured or heat-mapped mesh, the cage,
//! the overlays (grid labels, wireframe, rigging, vertex indices in a small built-in font).

use glam::{DVec2, Vec2};
use harmonic_cage::{Binding, Grid, Label, Labels, Problem};
use harmonic_cage_rig::{Rig, UvMap};
use tiny_skia::{
    FillRule, FilterQuality, Paint, PathBuilder, Pattern, Pixmap, Rect, SpreadMode, Stroke,
    Transform,
};

use super::text;
use crate::input::InputError;

/// World to pixel: y up in the world, down in the image.
pub(super) struct View {
    min: DVec2,
    scale: f64,
    height: f64,
}

impl View {
    pub(super) fn fit(points: impl Iterator<Item = DVec2>, size: u32) -> (Self, u32, u32) {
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

    pub(super) fn px(&self, p: DVec2) -> (f32, f32) {
        let q = (p - self.min) * self.scale;
        (q.x as f32, (self.height - q.y) as f32)
    }
}

pub(super) fn rgb(r: u8, g: u8, b: u8) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(r, g, b, 255);
    paint.anti_alias = false;
    paint
}

/// Heat map: 0 dark blue, 1 yellow; negative weights magenta, so they stand out.
pub(super) fn heat(w: f32) -> (u8, u8, u8) {
    if w < -1e-4 {
        return (220, 0, 200);
    }
    let t = w.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32| (a + (b - a) * t) as u8;
    (lerp(30.0, 255.0), lerp(40.0, 220.0), lerp(120.0, 40.0))
}

/// A part's posed mesh: textured where it has a texture and uvs (the picture shown: the
/// sprite's own, or an attachment's with its uvs mapped), as a heat map of cage vertex
/// `weights`' weight when asked, flat otherwise.
pub(super) fn draw_mesh(
    pixmap: &mut Pixmap,
    view: &View,
    rig: &Rig,
    posed: &[Vec2],
    binding: &Binding,
    weights: Option<usize>,
    texture: Option<(&Pixmap, UvMap)>,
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
            (None, Some((texture, map)), Some(uvs)) => {
                let uv = tri.map(|v| Vec2::from(map.apply(uvs[v as usize])));
                if let Some(paint) = textured(texture, view, uv, corners) {
                    fill_triangle(pixmap, view, corners, &paint);
                }
            }
            _ => fill_triangle(pixmap, view, corners, &rgb(157, 180, 216)),
        }
    }
}

/// A part's mesh edges, as posed.
pub(super) fn draw_wireframe(pixmap: &mut Pixmap, view: &View, rig: &Rig, posed: &[Vec2]) {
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
pub(super) fn textured<'a>(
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

pub(super) fn fill_triangle(pixmap: &mut Pixmap, view: &View, [a, b, c]: [Vec2; 3], paint: &Paint) {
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

pub(super) fn line(
    pixmap: &mut Pixmap,
    view: &View,
    a: Vec2,
    b: Vec2,
    paint: &Paint,
    stroke: &Stroke,
) {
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
pub(super) fn draw_labels(pixmap: &mut Pixmap, view: &View, rig: &Rig) -> Result<(), InputError> {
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

pub(super) fn draw_cage(pixmap: &mut Pixmap, view: &View, pose: &[Vec2], selected: Option<usize>) {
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

/// The `rigging` overlay: every group's vertices on the posed cage with its name, and every
/// socket where the pose takes it (its frame points' `rows`, deformed: the socket's frame, as the
/// game places a `CageSocket`), with a tick along its posed direction and its name.
pub(super) fn draw_rigging(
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
    let (gr, gg, gb) = GROUP_COLOUR;
    let group_ink = rgb(gr / 2, gg / 2, gb / 2);
    for (name, vertices) in &rig.rigging.groups {
        for &v in vertices {
            dot(pixmap, pose[v], 5.0, GROUP_COLOUR);
        }
        // The name at the group's centre, a line above it so the dots stay visible.
        let centre = vertices.iter().map(|&v| pose[v]).sum::<Vec2>() / vertices.len().max(1) as f32;
        let (x, y) = view.px(centre.as_dvec2());
        text::draw_centred(pixmap, (x, y - 14.0), name, &group_ink);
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
    let names = rig.rigging.sockets.keys();
    for ((socket, frame), name) in sockets.iter().zip(posed.chunks_exact(3)).zip(names) {
        let frame = socket.frame([frame[0], frame[1], frame[2]]);
        let tick = frame.position + Vec2::from_angle(frame.rotation) * (18.0 / view.scale as f32);
        line(pixmap, view, frame.position, tick, &paint, &stroke);
        dot(pixmap, frame.position, 5.0, SOCKET_COLOUR);
        // The name under the socket, away from its tick.
        let (x, y) = view.px(frame.position.as_dvec2());
        text::draw_centred(pixmap, (x, y + 14.0), name, &paint);
    }
    Ok(())
}

/// Each vertex's index beside it, outward from the polygon's centre.
pub(super) fn draw_indices(pixmap: &mut Pixmap, view: &View, pose: &[Vec2]) {
    let centre = pose.iter().copied().sum::<Vec2>() / pose.len().max(1) as f32;
    let (cx, cy) = view.px(centre.as_dvec2());
    let ink = rgb(20, 20, 30);
    for (k, &p) in pose.iter().enumerate() {
        let (x, y) = view.px(p.as_dvec2());
        let out = Vec2::new(x - cx, y - cy).normalize_or_zero() * 12.0;
        text::draw_centred(pixmap, (x + out.x, y + out.y), &k.to_string(), &ink);
    }
}

/// The colour a tangled pose's faults are drawn in.
pub const FAULT_COLOUR: (u8, u8, u8) = (230, 0, 20);

/// Marks what a pose check found on a part's posed mesh and cage: flipped triangles filled,
/// crossing mesh edges and tangled cage edges drawn thick, vertices outside ringed, all in
/// [`FAULT_COLOUR`].
pub(super) fn draw_faults(
    pixmap: &mut Pixmap,
    view: &View,
    rig: &Rig,
    cage: &[Vec2],
    posed: &[Vec2],
    problems: &[Problem],
) {
    let (r, g, b) = FAULT_COLOUR;
    let mut paint = rgb(r, g, b);
    paint.anti_alias = true;
    let thick = Stroke {
        width: 4.0,
        ..Stroke::default()
    };
    let at = |v: u32| posed.get(v as usize).copied();
    let cage_edge = |k: usize| (cage[k % cage.len()], cage[(k + 1) % cage.len()]);
    for problem in problems {
        match problem {
            Problem::FlippedTriangle { triangle } => {
                let Some(t) = rig.triangles.get(*triangle as usize) else {
                    continue;
                };
                let [Some(a), Some(b), Some(c)] = t.map(at) else {
                    continue;
                };
                let mut path = PathBuilder::new();
                let [a, b, c] = [a, b, c].map(|p| view.px(p.as_dvec2()));
                path.move_to(a.0, a.1);
                path.line_to(b.0, b.1);
                path.line_to(c.0, c.1);
                path.close();
                if let Some(path) = path.finish() {
                    pixmap.fill_path(
                        &path,
                        &paint,
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                }
            }
            Problem::EdgeCrossesCage { edge, cage_edge: k } => {
                if let (Some(p), Some(q)) = (at(edge[0]), at(edge[1])) {
                    line(pixmap, view, p, q, &paint, &thick);
                }
                let (a, b) = cage_edge(*k);
                line(pixmap, view, a, b, &paint, &thick);
            }
            Problem::VertexOutside { vertex, .. } => {
                if let Some(p) = at(*vertex) {
                    let (x, y) = view.px(p.as_dvec2());
                    if let Some(ring) = PathBuilder::from_circle(x, y, 6.0) {
                        pixmap.stroke_path(&ring, &paint, &thick, Transform::identity(), None);
                    }
                }
            }
            Problem::CageSelfIntersection { first, second } => {
                for k in [*first, *second] {
                    let (a, b) = cage_edge(k);
                    line(pixmap, view, a, b, &paint, &thick);
                }
            }
            Problem::CageDegenerate { .. } | Problem::BadTriangle { .. } => {
                for k in 0..cage.len() {
                    let (a, b) = cage_edge(k);
                    line(pixmap, view, a, b, &paint, &thick);
                }
            }
        }
    }
}

/// Writes `lines` (the check's words) at the picture's top-left, in [`FAULT_COLOUR`].
pub(super) fn draw_fault_words(pixmap: &mut Pixmap, lines: &[String]) {
    let (r, g, b) = FAULT_COLOUR;
    let ink = rgb(r, g, b);
    for (k, words) in lines.iter().enumerate() {
        text::draw(
            pixmap,
            (6.0, 6.0 + k as f32 * (text::LINE + 6.0)),
            words,
            &ink,
        );
    }
}
