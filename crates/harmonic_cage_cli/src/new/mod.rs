//! `harmonic-cage new`: a rig file from a picture (with another rig's clips and rigging carried
//! onto it: `retarget`), or a layered character from a folder of part pictures (`layers`).
//! Each cage is traced from its picture's alpha ([`harmonic_cage_rig::trace`]), the file written with the sprites' settings, then checked as
//! `validate` checks it, with a preview of the art, the cages and their vertex indices.

use std::io::Write;
use std::path::{Component, Path, PathBuf};

use clap::Args;
use harmonic_cage_rig::{
    AlphaMask, Attach, Limits, PartSpec, SPRITE_INSET, SolverSpec, SpriteSpec, TraceSettings,
    quoted, trace,
};

use crate::input::InputError;
use crate::render::{self, RenderArgs};
use crate::validate;

mod layers;
mod psd;
mod retarget;

/// `new` arguments.
#[derive(Debug, Args)]
pub struct NewArgs {
    /// The picture (a PNG with an alpha channel); or layered art: a PSD (each visible layer a
    /// part, in the stack's order, its pixels written beside the rig file), or a folder of one
    /// PNG per part and a `layers.ron` listing them back to front (docs/file-format.md).
    pub art: PathBuf,
    /// The rig file to write (`hero.cage.ron`).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Most cage vertices.
    #[arg(long, default_value_t = 24)]
    pub vertices: usize,
    /// How far the cage keeps outside the opaque pixels, in pixels.
    #[arg(long, default_value_t = 2.0)]
    pub margin: f64,
    /// Gaps narrower than this many pixels are closed over; wider ones may become notches.
    #[arg(long, default_value_t = 4.0)]
    pub gap: f64,
    /// Alpha (0 to 1) from which a pixel counts as opaque.
    #[arg(long, default_value_t = 0.5)]
    pub threshold: f32,
    /// World units per pixel (the image is centred on the origin, `y` up).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f32,
    /// The preview to write (default: the rig file's name with `.preview.png`).
    #[arg(long)]
    pub preview: Option<PathBuf>,
    /// Overwrite the rig file if it exists.
    #[arg(long)]
    pub force: bool,
    /// A rig whose clips, groups, sockets and springs the traced rig takes, carried onto its
    /// cage (a one-part picture and rig; the picture placed as the rig's sprite is, so give
    /// the `--scale` that makes them match).
    #[arg(long, value_name = "RIG")]
    pub clips_from: Option<PathBuf>,
}

pub fn run(args: NewArgs) -> Result<(), InputError> {
    let out = args.out.display().to_string();
    if !out.ends_with(".cage.ron") {
        return Err(format!("{out}: a rig file's name ends in `.cage.ron`").into());
    }
    if args.out.exists() && !args.force {
        return Err(format!("{out}: exists; `--force` overwrites it").into());
    }
    if !(args.scale.is_finite() && args.scale > 0.0) {
        return Err(format!("`--scale` must be a positive number, got {}", args.scale).into());
    }
    let settings = TraceSettings {
        threshold: args.threshold,
        max_vertices: args.vertices,
        margin: args.margin,
        gap: args.gap,
    };
    let mut stdout = std::io::stdout().lock();
    let is_psd = args
        .art
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("psd"));
    let layered = args.art.is_dir() || is_psd;
    if layered && args.clips_from.is_some() {
        return Err(format!(
            "{}: `--clips-from` carries a one-part rig's clips onto a one-part picture's cage; \
             this art is layered",
            args.art.display()
        )
        .into());
    }
    let file = if layered {
        let layers = if is_psd {
            psd::import(&args.art, &args.out)?
        } else {
            layers::read(&args.art)?
        };
        let mut parts = Vec::with_capacity(layers.layers.len());
        for layer in &layers.layers {
            // A PSD's layers are written beside the rig file; a folder's are in the folder.
            let path = if is_psd {
                PathBuf::from(&layer.image)
            } else {
                args.art.join(&layer.image)
            };
            let label = format!("{out}: part {}", quoted(&layer.name));
            let (body, report) = traced_body(&path, &args, &settings, layer.at, layers.canvas)?;
            writeln!(stdout, "{label}: {report}")?;
            parts.push((layer, body));
        }
        layers::parted(&layers, parts, args.scale)?
    } else {
        let (mut body, report) = traced_body(&args.art, &args, &settings, (0, 0), None)?;
        writeln!(stdout, "{out}: {report}")?;
        if let Some(reference) = &args.clips_from {
            let carried = retarget::retarget(&mut body, reference)?;
            writeln!(stdout, "{out}: {carried}")?;
        }
        body.to_file(harmonic_cage_rig::FORMAT_VERSION)
    };
    std::fs::write(&args.out, file.to_ron()).map_err(|e| format!("{out}: {e}"))?;
    let (verdict, lines) = validate::check(&args.out, harmonic_cage::DEFAULT_MEMORY_BUDGET);
    for line in &lines {
        writeln!(stdout, "{line}")?;
    }
    if verdict != validate::Verdict::Clean {
        return Err(format!("{out}: the traced rig does not validate (above)").into());
    }
    let preview = args.preview.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.preview.png",
            out.strip_suffix(".cage.ron").unwrap_or(&out)
        ))
    });
    drop(stdout);
    render::run(RenderArgs {
        rig: args.out.clone(),
        clip: None,
        time: 0.0,
        overlay: vec!["vertices".into()],
        out: preview,
        memory_budget: None,
        size: 800,
        part: None,
        frames: None,
        skin: None,
        background: render::Background::Paper,
    })
}

/// A part (or a one-part file's body) traced from the picture at `path`, placed with its
/// top-left at pixel `at` of a canvas of `canvas` pixels (the picture's own size when `None`),
/// the canvas centred on the origin with y up and `--scale` world units a pixel; and the line
/// saying what the tracing found.
fn traced_body(
    path: &Path,
    args: &NewArgs,
    settings: &TraceSettings,
    at: (u32, u32),
    canvas: Option<(u32, u32)>,
) -> Result<(PartSpec, String), InputError> {
    let art = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{art}: {e}"))?;
    let mask =
        AlphaMask::from_png(&bytes, &Limits::default()).map_err(|e| format!("{art}: {e}"))?;
    let (w, h) = (mask.width() as f32, mask.height() as f32);
    let (cw, ch) = canvas.map_or((w, h), |(cw, ch)| (cw as f32, ch as f32));
    // About 48 mesh cells along the canvas's longer side: one density for every part.
    let spacing_pixels = (cw.max(ch) / 48.0).max(1.0);
    let mut traced = trace(&mask, settings).map_err(|e| format!("{art}: {e}"))?;
    // The sprite's mesh stops `SPRITE_INSET` spacings inside the cage: grown by that, the cage
    // lets it reach every opaque pixel (a cage that would cross itself grown is kept as it is,
    // and `validate` below counts what its mesh leaves out).
    traced.grow(SPRITE_INSET * f64::from(spacing_pixels));
    let (ax, ay) = (at.0 as f32, at.1 as f32);
    let s = args.scale;
    // Pixel corners of the picture to world units through the canvas.
    let cage: Vec<(f32, f32)> = traced
        .vertices
        .iter()
        .map(|p| {
            (
                (ax + p.x as f32 - cw / 2.0) * s,
                (ch / 2.0 - ay - p.y as f32) * s,
            )
        })
        .collect();
    let image = relative_to(path, &args.out)?;
    let spacing = spacing_pixels * s;
    let body = PartSpec {
        name: String::new(),
        parent: None,
        attach: Attach::Field,
        cage,
        mesh: None,
        sprite: Some(SpriteSpec {
            image,
            size: (w * s, h * s),
            center: ((ax + w / 2.0 - cw / 2.0) * s, (ch / 2.0 - ay - h / 2.0) * s),
            spacing,
            threshold: args.threshold,
            rect: None,
        }),
        texture: None,
        solver: SolverSpec::default(),
        outside: Default::default(),
        clips: Default::default(),
        groups: Default::default(),
        sockets: Default::default(),
        springs: Default::default(),
        attachments: Default::default(),
    };
    let notches = if traced.notch_width.is_finite() {
        format!(
            "gaps {:.0} px and wider kept as notches",
            traced.notch_width
        )
    } else {
        "no notches: the vertex budget allows only the box around the art".into()
    };
    let report = format!(
        "{} cage vertices around {} opaque pixels of {art} ({} piece{}, {} bridge{}, {} hole{} \
         filled); cage area {:.2} x the opaque area; {notches}",
        traced.vertices.len(),
        traced.opaque_pixels,
        traced.pieces,
        plural(traced.pieces),
        traced.bridges,
        plural(traced.bridges),
        traced.holes,
        plural(traced.holes),
        traced.area_ratio,
    );
    Ok((body, report))
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// `art` as a path relative to the folder of `rig` (what a rig file names its image by).
fn relative_to(art: &Path, rig: &Path) -> Result<String, InputError> {
    let absolute = |p: &Path| -> Result<PathBuf, InputError> {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir()?.join(p)
        };
        Ok(p.components().fold(PathBuf::new(), |mut out, c| {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::CurDir => {}
                other => out.push(other),
            }
            out
        }))
    };
    let art = absolute(art)?;
    let dir = absolute(rig)?
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let (a, d): (Vec<_>, Vec<_>) = (art.components().collect(), dir.components().collect());
    let common = a.iter().zip(&d).take_while(|(x, y)| x == y).count();
    let mut relative = PathBuf::new();
    for _ in common..d.len() {
        relative.push("..");
    }
    for c in &a[common..] {
        relative.push(c);
    }
    Ok(relative.to_string_lossy().replace('\\', "/"))
}
