//! The tracing table: `harmonic-cage new`'s cage tracer on generated pictures up to 2048 x 2048,
//! what it made and how long it took.

use std::error::Error;
use std::io::{Write, stdout};
use std::time::Instant;

use harmonic_cage_rig::{AlphaMask, TraceSettings, trace};

use super::{Format, seconds_text};

/// A generated picture of `size x size`: `opaque(x, y)` with `x` and `y` from 0 to 1.
fn picture(size: u32, opaque: impl Fn(f64, f64) -> bool) -> AlphaMask {
    let s = size as f64;
    let alpha = (0..size)
        .flat_map(|y| (0..size).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (u, v) = ((x as f64 + 0.5) / s, (y as f64 + 0.5) / s);
            if opaque(u, v) { 255 } else { 0 }
        })
        .collect();
    AlphaMask::new(size, size, alpha).expect("the sizes match")
}

/// A figure: a head, a body, arms out, two legs apart (a tenth of the width), to the bottom edge.
fn figure(u: f64, v: f64) -> bool {
    let head = (u - 0.5).powi(2) + (v - 0.12).powi(2) < 0.008;
    let body = (u - 0.5).abs() < 0.15 && (0.2..0.6).contains(&v);
    let arms = (0.25..0.3).contains(&v) && (u - 0.5).abs() < 0.42;
    let legs = v >= 0.6 && ((u - 0.5).abs() >= 0.05 && (u - 0.5).abs() < 0.15);
    head || body || arms || legs
}

/// Scattered pieces: a grid of dots, some a pixel across.
fn pieces(u: f64, v: f64) -> bool {
    let (cu, cv) = ((u * 6.0).fract() - 0.5, (v * 6.0).fract() - 0.5);
    cu * cu + cv * cv < 0.02 || (u - 0.5).abs() < 0.3 && (v - 0.5).abs() < 0.3
}

pub fn trace_table(format: Format, quick: bool) -> Result<(), Box<dyn Error>> {
    format.heading(
        "Tracing a cage from a picture",
        "`harmonic-cage new`'s tracer (`harmonic_cage_rig::trace`, default settings: at most 24 \
         vertices, a 2-pixel margin widened where the budget needs it, gaps under 4 pixels \
         closed) on generated pictures: a disc, a figure whose legs are a tenth of the width \
         apart, and scattered pieces joined by bridges. *notches*: the narrowest gap kept as a \
         notch. The fastest of three runs. This table alone: `cargo run --release --locked -p \
         harmonic_cage_cli -- bench --trace-only --markdown`.",
    )?;
    if !format.json() {
        writeln!(
            stdout(),
            "| picture | pixels | opaque | cage vertices | margin | pieces | notches | area ratio | time |"
        )?;
        writeln!(stdout(), "|---|---|---|---|---|---|---|---|---|")?;
    }
    let sizes: &[u32] = if quick {
        &[256, 512]
    } else {
        &[512, 1024, 2048]
    };
    let kinds: [(&str, &dyn Fn(f64, f64) -> bool); 3] = [
        ("disc", &|u, v| (u - 0.5).powi(2) + (v - 0.5).powi(2) < 0.16),
        ("figure", &figure),
        ("pieces", &pieces),
    ];
    for &size in sizes {
        for (name, opaque) in kinds {
            let mask = picture(size, opaque);
            let settings = TraceSettings::default();
            let mut best = f64::INFINITY;
            let mut cage = None;
            for _ in 0..3 {
                let t = Instant::now();
                let traced = trace(&mask, &settings)?;
                best = best.min(t.elapsed().as_secs_f64());
                cage = Some(traced);
            }
            let cage = cage.ok_or("three runs")?;
            if format.json() {
                writeln!(
                    stdout(),
                    "{}",
                    serde_json::json!({"case": "trace", "picture": name, "size": size,
                        "opaque": cage.opaque_pixels, "vertices": cage.vertices.len(),
                        "margin": cage.margin, "pieces": cage.pieces,
                        "notch_width": cage.notch_width, "area_ratio": cage.area_ratio,
                        "seconds": best})
                )?;
            } else {
                writeln!(
                    stdout(),
                    "| {name} | {size} x {size} | {} | {} | {} px | {} | {:.0} px | {:.2} | {} |",
                    cage.opaque_pixels,
                    cage.vertices.len(),
                    cage.margin,
                    cage.pieces,
                    cage.notch_width,
                    cage.area_ratio,
                    seconds_text(best)
                )?;
            }
        }
    }
    Ok(())
}
