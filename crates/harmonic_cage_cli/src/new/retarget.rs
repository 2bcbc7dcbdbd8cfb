//! `new --clips-from REF.cage.ron`: a rig traced from a picture gets a reference rig's clips and
//! rigging, carried onto its own cage. Each traced cage vertex is bound in the reference's
//! rest cage with mean value coordinates, which are defined (and smooth) outside a cage too: a
//! traced cage, with its margin, may reach past the reference's. A key of the reference then
//! puts each traced vertex where the reference's deformation of the plane puts its rest place,
//! and since the coordinates reproduce linear functions a key at the reference's rest is the
//! traced rest. A group keeps the traced vertices that follow its vertices most (each traced
//! vertex goes with the reference vertex of its largest weight; a group left with none takes
//! the vertex that follows it most); sockets and springs are copied as they are.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, Vec2};
use harmonic_cage::{BindSettings, Method, Outside, bind};
use harmonic_cage_rig::{ClipSpec, KeySpec, Limits, PartSpec, Rig, quoted};

use crate::input::InputError;

/// Carries the clips, groups, sockets and springs of the rig at `reference` onto `body`'s cage;
/// the line saying what was carried.
pub fn retarget(body: &mut PartSpec, reference: &Path) -> Result<String, InputError> {
    let name = reference.display().to_string();
    let rig = Rig::load(reference, &Limits::default()).map_err(|e| e.to_string())?;
    let traced: Vec<DVec2> = body
        .cage
        .iter()
        .map(|&(x, y)| DVec2::new(f64::from(x), f64::from(y)))
        .collect();
    let settings = BindSettings {
        method: Method::MeanValue,
        outside: Outside::Extrapolate,
        ..BindSettings::default()
    };
    let binding = bind(&rig.cage, &traced, &settings).map_err(|e| format!("{name}: {e}"))?;
    let mut keys = 0;
    let mut clips = BTreeMap::new();
    for (clip_name, clip) in &rig.file.clips {
        let mut carried = Vec::with_capacity(clip.keys.len());
        for key in &clip.keys {
            let pose: Vec<Vec2> = key.pose.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let moved = binding
                .deform(&pose)
                .map_err(|e| format!("{name}: clip {}: {e}", quoted(clip_name)))?;
            carried.push(KeySpec {
                time: key.time,
                pose: moved.iter().map(|p| (p.x, p.y)).collect(),
            });
        }
        keys += carried.len();
        clips.insert(
            clip_name.clone(),
            ClipSpec {
                looping: clip.looping,
                keys: carried,
                order: clip.order.clone(),
                attachment: clip.attachment.clone(),
            },
        );
    }
    // Which reference vertex each traced vertex follows most.
    let follows: Vec<usize> = (0..traced.len())
        .map(|j| {
            let row = binding.row(j);
            (0..row.len())
                .max_by(|&a, &b| row[a].total_cmp(&row[b]))
                .unwrap_or(0)
        })
        .collect();
    let mut groups = BTreeMap::new();
    for (group, members) in &rig.file.groups {
        let mut kept: Vec<u32> = (0..traced.len())
            .filter(|&j| members.contains(&(follows[j] as u32)))
            .map(|j| j as u32)
            .collect();
        if kept.is_empty() {
            let pull =
                |j: usize| -> f32 { members.iter().map(|&v| binding.weight(j, v as usize)).sum() };
            let most = (0..traced.len()).max_by(|&a, &b| pull(a).total_cmp(&pull(b)));
            kept.extend(most.map(|j| j as u32));
        }
        groups.insert(group.clone(), kept);
    }
    body.clips = clips;
    body.groups = groups;
    body.sockets = rig.file.sockets.clone();
    body.springs = rig.file.springs.clone();
    Ok(format!(
        "{} clip{} ({keys} keys), {} group{}, {} socket{} and {} spring{} carried from {name}",
        body.clips.len(),
        super::plural(body.clips.len()),
        body.groups.len(),
        super::plural(body.groups.len()),
        body.sockets.len(),
        super::plural(body.sockets.len()),
        body.springs.len(),
        super::plural(body.springs.len()),
    ))
}
