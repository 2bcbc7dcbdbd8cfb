//! `harmonic-cage render`: the (deformed) mesh, its cage and overlays drawn to a PNG on the CPU
//! with tiny-skia; no GPU needed. The README's pictures and the image tests come from here.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use harmonic_cage::{PoseCheck, Problem};
use harmonic_cage_rig::{Character, Limits, PartRows, Rig, UvMap, check_png, quoted, sibling};
use tiny_skia::{Color, Pixmap};

use crate::input::InputError;
use draw::{
    View, draw_cage, draw_fault_words, draw_faults, draw_indices, draw_labels, draw_mesh,
    draw_rigging, draw_wireframe,
};

mod draw;
mod text;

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
    /// its sockets, where the pose takes them, with their direction, each named; `parts`, its
    /// old name, is read the same), `vertices` (each cage vertex's index beside it). Repeat the
    /// flag for several. A pose the per-frame check finds tangled is always marked: its faults
    /// in red and the check's words on the picture (and on stdout).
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
    /// With `--clip`: draw N frames spread over the clip, written as `OUT-000.png`,
    /// `OUT-001.png`, ..., all framed by the whole clip's bounds (so motion shows as motion).
    #[arg(long, value_name = "N", requires = "clip")]
    pub frames: Option<u32>,
    /// Show the attachments of this name (a skin: every part with an attachment so named shows
    /// it, unless the clip keys another picture).
    #[arg(long, value_name = "NAME")]
    pub skin: Option<String>,
    /// What is behind the character: `paper` or `transparent`.
    #[arg(long, value_enum, default_value = "paper")]
    pub background: Background,
}

/// `render --background`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Background {
    /// The pictures' warm grey.
    Paper,
    /// Nothing: alpha 0 where nothing is drawn.
    Transparent,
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
    let clip = args.clip.as_deref();
    if let Some(name) = clip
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
    let skin = args.skin.as_deref();
    if let Some(skin) = skin
        && !character
            .parts
            .iter()
            .any(|p| p.rig.attachments.contains_key(skin))
    {
        let mut names: Vec<&str> = character
            .parts
            .iter()
            .flat_map(|p| p.rig.attachments.keys().map(String::as_str))
            .collect();
        names.sort_unstable();
        names.dedup();
        return Err(format!(
            "{file}: no attachment {} for `--skin` (attachments: {})",
            quoted(skin),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        )
        .into());
    }
    let times = frame_times(&character, clip, args.time, args.frames)?;
    // Every frame's part cages and posed meshes, then one view framing them all.
    let mut scenes = Vec::with_capacity(times.len());
    for &t in &times {
        let own = character.own_poses(clip, t);
        let cages = character
            .compose(&own, &rows)
            .map_err(|e| format!("{file}: {e}"))?;
        let posed = rows
            .iter()
            .zip(&cages)
            .map(|(rows, cage)| rows.mesh.deform(cage))
            .collect::<Result<Vec<_>, _>>()?;
        scenes.push((t, cages, posed));
    }
    let all = character
        .parts
        .iter()
        .flat_map(|p| p.rig.cage.vertices().iter().copied())
        .chain(scenes.iter().flat_map(|(_, cages, posed)| {
            cages.iter().chain(posed).flatten().map(|p| p.as_dvec2())
        }));
    let (view, width, height) = View::fit(all, args.size.clamp(16, 8192));
    let pictures = character
        .parts
        .iter()
        .map(|p| Pictures::read(&p.rig, &file, &limits))
        .collect::<Result<Vec<_>, _>>()?;
    // Each part's pose check, as the game's per-frame check makes it (the rest mesh).
    let checks: Vec<PoseCheck> = character.parts.iter().map(|p| p.rig.pose_check()).collect();
    for (frame, (t, cages, posed)) in scenes.iter().enumerate() {
        let faults: Vec<Vec<Problem>> = checks
            .iter()
            .zip(cages.iter().zip(posed))
            .map(|(check, (cage, posed))| check.check(cage, posed))
            .collect();
        let mut pixmap = Pixmap::new(width, height).ok_or("image size out of range")?;
        if args.background == Background::Paper {
            pixmap.fill(Color::from_rgba8(244, 241, 234, 255));
        }
        if overlays.labels {
            draw_labels(&mut pixmap, &view, &character.parts[selected].rig)?;
        }
        for k in character.draw_order(clip, *t) {
            let weights = overlays.weights.filter(|_| k == selected);
            let rig = &character.parts[k].rig;
            let keyed = clip
                .and_then(|c| rig.clips.get(c))
                .and_then(|c| c.attachment_at(*t));
            let picture = pictures[k].shown(rig, rig.shown(keyed, skin));
            draw_mesh(
                &mut pixmap,
                &view,
                rig,
                &posed[k],
                &rows[k].mesh,
                weights,
                picture,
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
            draw_faults(
                &mut pixmap,
                &view,
                &part.rig,
                &cages[k],
                &posed[k],
                &faults[k],
            );
            if overlays.vertices {
                draw_indices(&mut pixmap, &view, &cages[k]);
            }
        }
        let words = fault_words(&character, &faults);
        draw_fault_words(&mut pixmap, &words);
        let out = match args.frames {
            Some(n) => frame_path(&args.out, frame, n),
            None => args.out.clone(),
        };
        pixmap
            .save_png(&out)
            .map_err(|e| format!("{}: {e}", out.display()))?;
        let mut stdout = std::io::stdout().lock();
        writeln!(stdout, "{}: {width}x{height} pixels", out.display())?;
        for line in &words {
            writeln!(stdout, "{}: {line}", out.display())?;
        }
    }
    Ok(())
}

/// The most lines of a pose check's findings written on one picture.
const FAULT_LINES: usize = 4;

/// What the pose checks found, a line each (the part named in a layered file), at most
/// [`FAULT_LINES`] and a count of the rest.
fn fault_words(character: &Character, faults: &[Vec<Problem>]) -> Vec<String> {
    let layered = character.parts.len() > 1;
    let mut lines: Vec<String> = character
        .parts
        .iter()
        .zip(faults)
        .flat_map(|(part, problems)| {
            problems.iter().map(move |p| {
                if layered {
                    format!("part {}: tangled: {p}", quoted(&part.name))
                } else {
                    format!("tangled: {p}")
                }
            })
        })
        .collect();
    let total = lines.len();
    if total > FAULT_LINES {
        lines.truncate(FAULT_LINES - 1);
        lines.push(format!("and {} more", total - (FAULT_LINES - 1)));
    }
    lines
}

/// The times to draw: `time`, or `frames` spread over the clip (the longest of the parts' clips
/// of that name): a looping clip's last frame stops one step short of its start again, a clip
/// that plays once ends on its last key.
fn frame_times(
    character: &Character,
    clip: Option<&str>,
    time: f32,
    frames: Option<u32>,
) -> Result<Vec<f32>, InputError> {
    let Some(n) = frames else {
        return Ok(vec![time]);
    };
    if !(1..=MAX_FRAMES).contains(&n) {
        return Err(format!("`--frames` must be from 1 to {MAX_FRAMES}, got {n}").into());
    }
    let clips = || {
        character
            .parts
            .iter()
            .filter_map(|p| p.rig.clips.get(clip?))
    };
    let duration = clips().map(|c| c.duration()).fold(0.0f32, f32::max);
    let looping = clips().any(|c| c.looping);
    let steps = if looping { n } else { (n - 1).max(1) };
    Ok((0..n).map(|k| duration * k as f32 / steps as f32).collect())
}

/// The most frames one `render` writes.
const MAX_FRAMES: u32 = 10_000;

/// Frame `k` of `n`'s file: `walk.png` -> `walk-007.png` (at least three digits, enough for `n`).
fn frame_path(out: &Path, k: usize, n: u32) -> PathBuf {
    let digits = (n.max(1) - 1).to_string().len().max(3);
    let stem = out
        .file_stem()
        .map_or("frame".into(), |s| s.to_string_lossy());
    let extension = out
        .extension()
        .map_or("png".into(), |e| e.to_string_lossy());
    out.with_file_name(format!("{stem}-{k:0digits$}.{extension}"))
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

/// The pictures a part's mesh may be drawn with: its own image and its attachments', decoded
/// (each header's size checked before tiny-skia allocates it).
struct Pictures {
    own: Option<Pixmap>,
    attachments: BTreeMap<String, Pixmap>,
}

impl Pictures {
    fn read(rig: &Rig, file: &str, limits: &Limits) -> Result<Self, InputError> {
        let decode = |image: &str| -> Result<Pixmap, InputError> {
            let path = sibling(file, image);
            let bytes = std::fs::read(&path).map_err(|e| format!("{path}: {e}"))?;
            check_png(&bytes, limits).map_err(|e| format!("{path}: {e}"))?;
            Ok(Pixmap::decode_png(&bytes).map_err(|e| format!("{path}: {e}"))?)
        };
        let own = rig.file.image().map(decode).transpose()?;
        let mut attachments = BTreeMap::new();
        for (name, spec) in &rig.file.attachments {
            if let Some(image) = &spec.image {
                attachments.insert(name.clone(), decode(image)?);
            }
        }
        Ok(Self { own, attachments })
    }

    /// The picture of attachment `shown` (`None`: the sprite's own) and its uv map.
    fn shown(&self, rig: &Rig, shown: Option<&str>) -> Option<(&Pixmap, UvMap)> {
        match shown.and_then(|name| rig.attachments.get(name).map(|a| (name, a))) {
            None => self.own.as_ref().map(|p| (p, UvMap::IDENTITY)),
            Some((name, attachment)) => self
                .attachments
                .get(name)
                .or(self.own.as_ref())
                .map(|p| (p, attachment.uv)),
        }
    }
}
