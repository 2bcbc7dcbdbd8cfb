//! `harmonic-cage new`: a rig file from a picture. The cage is traced from the picture's alpha
//! ([`harmonic_cage_rig::trace`]), the file written with the sprite's settings, then checked as
//! `validate` checks it, with a preview of the art, the cage and its vertex indices.

use std::io::Write;
use std::path::{Component, Path, PathBuf};

use clap::Args;
use harmonic_cage_rig::{
    AlphaMask, CageFile, Limits, SolverSpec, SpriteSpec, TraceSettings, trace,
};

use crate::input::InputError;
use crate::render::{self, RenderArgs};
use crate::validate;

/// `new` arguments.
#[derive(Debug, Args)]
pub struct NewArgs {
    /// The picture (a PNG with an alpha channel).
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
}

pub fn run(args: NewArgs) -> Result<(), InputError> {
    let art = args.art.display().to_string();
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
    let bytes = std::fs::read(&args.art).map_err(|e| format!("{art}: {e}"))?;
    let mask =
        AlphaMask::from_png(&bytes, &Limits::default()).map_err(|e| format!("{art}: {e}"))?;
    let settings = TraceSettings {
        threshold: args.threshold,
        max_vertices: args.vertices,
        margin: args.margin,
        gap: args.gap,
    };
    let traced = trace(&mask, &settings).map_err(|e| format!("{art}: {e}"))?;
    // Pixel corners to world units: the image centred on the origin, y up.
    let (w, h) = (mask.width() as f32, mask.height() as f32);
    let s = args.scale;
    let cage: Vec<(f32, f32)> = traced
        .vertices
        .iter()
        .map(|p| ((p.x as f32 - w / 2.0) * s, (h / 2.0 - p.y as f32) * s))
        .collect();
    let image = relative_to(&args.art, &args.out)?;
    // About 48 mesh cells along the image's longer side.
    let spacing = (w.max(h) / 48.0).max(1.0) * s;
    let file = CageFile {
        version: harmonic_cage_rig::FORMAT_VERSION,
        cage,
        mesh: None,
        sprite: Some(SpriteSpec {
            image,
            size: (w * s, h * s),
            center: (0.0, 0.0),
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
        parts: Vec::new(),
    };
    std::fs::write(&args.out, file.to_ron()).map_err(|e| format!("{out}: {e}"))?;
    let mut stdout = std::io::stdout().lock();
    let notches = if traced.notch_width.is_finite() {
        format!(
            "gaps {:.0} px and wider kept as notches",
            traced.notch_width
        )
    } else {
        "no notches: the vertex budget allows only the box around the art".into()
    };
    writeln!(
        stdout,
        "{out}: {} cage vertices around {} opaque pixels of {art} ({} piece{}, {} bridge{}, {} hole{} \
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
    )?;
    let (verdict, lines) = validate::check(&args.out, harmonic_cage::DEFAULT_MEMORY_BUDGET);
    for line in &lines {
        writeln!(stdout, "{line}")?;
    }
    if verdict != validate::Verdict::Clean {
        return Err(format!("{out}: the traced rig does not validate (above)").into());
    }
    let preview = args.preview.unwrap_or_else(|| {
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
        background: render::Background::Paper,
    })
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
