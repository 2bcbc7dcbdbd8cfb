//! Loading a layered file (one with `parts`): the file is validated as a [`Character`], and each
//! part becomes a [`CageAsset`] of its own, the sub-asset `FILE#Part/NAME` (its image as
//! `FILE#Part/NAME/texture`, its clips as `FILE#Part/NAME/Clip/CLIP`, its baked weights
//! `hero.cage.NAME.weights` beside the file), which the plugin binds like any rig. The file's
//! own asset is the character: its clips (`FILE#Clip/CLIP`, in `FILE#Graph`) play every part's
//! clip of that name together, each part its own animation target. Names in labels are
//! [`escaped`] (letters, digits, `_` and `-` as they are, other bytes `%XX`).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use bevy::animation::AnimationClip;
use bevy::animation::graph::AnimationGraph;
use bevy::asset::{Handle, LoadContext};
use harmonic_cage_rig::{CageFile, CageFileError, Character, Masks, escaped};

use super::loader::{CageAssetLoader, CageLoaderSettings};
use super::{CageAsset, CageParts};
use crate::attachment::AttachmentCurve;
use crate::pose::{CagePoseCurve, OrderCurve, cage_pose_target_named};

/// Reads a parted file: each part's image, the character validated, a sub-asset per part.
pub(super) async fn load_character(
    loader: &CageAssetLoader,
    settings: &CageLoaderSettings,
    load_context: &mut LoadContext<'_>,
    mut parsed: CageFile,
) -> Result<CageAsset, CageFileError> {
    let file = load_context.path().to_string();
    let limits = settings.limits();
    for part in &mut parsed.parts {
        settings.apply(&mut part.solver);
    }
    let mut pictures = Vec::with_capacity(parsed.parts.len());
    for part in &parsed.parts {
        let prefix = format!("Part/{}/", escaped(&part.name));
        let one = part.to_file(parsed.version);
        pictures.push(
            loader
                .read_pictures(settings, load_context, &one, &prefix)
                .await?,
        );
    }
    let masks: Vec<Masks> = pictures
        .iter_mut()
        .map(|p| std::mem::take(&mut p.masks))
        .collect();
    let character = Character::from_file_with_masks(&file, parsed, &masks, &limits)?;
    let mut assets = Vec::with_capacity(character.parts.len());
    for (k, part) in character.parts.iter().enumerate() {
        let label = format!("Part/{}", escaped(&part.name));
        let mut asset = CageAsset::from_rig(part.rig.clone());
        if let Some(image) = pictures[k].image.take() {
            asset.texture = Some(image.texture);
            asset.image_path = Some(image.path);
        }
        asset.attachment_textures = std::mem::take(&mut pictures[k].attachments);
        asset.use_baked = settings.use_baked;
        let graph = asset.make_animation(|clip_label, clip| {
            load_context.add_labeled_asset(format!("{label}/{clip_label}"), clip)
        });
        asset.animation_graph =
            Some(load_context.add_labeled_asset(format!("{label}/Graph"), graph));
        let baked = character.baked_path(k);
        let baked = Path::new(&baked)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        loader
            .read_baked(settings, load_context, &baked, &mut asset)
            .await?;
        assets.push(load_context.add_labeled_asset(label, asset));
    }
    // The character's own asset: the parts' clips together, and the first part's rig (the
    // parts are in `parts`; see `CageAsset::parts`).
    let mut asset = CageAsset::from_rig(character.parts[0].rig.clone());
    asset.findings.clear();
    asset.use_baked = settings.use_baked;
    asset.animation_clips = character_clips(&character, |label, clip| {
        load_context.add_labeled_asset(label, clip)
    });
    let (graph, nodes) = AnimationGraph::from_clips(asset.animation_clips.values().cloned());
    asset.clip_nodes = asset.animation_clips.keys().cloned().zip(nodes).collect();
    asset.animation_graph = Some(load_context.add_labeled_asset("Graph".to_string(), graph));
    asset.parts = Some(CageParts {
        character: Arc::new(character),
        assets,
    });
    Ok(asset)
}

/// One [`AnimationClip`] per clip name any part has, holding each part's clip of that name as a
/// curve for the part's target, handed to `add_clip` with its label `Clip/NAME`.
fn character_clips(
    character: &Character,
    mut add_clip: impl FnMut(String, AnimationClip) -> Handle<AnimationClip>,
) -> BTreeMap<String, Handle<AnimationClip>> {
    character
        .clip_names()
        .into_iter()
        .map(|name| {
            let mut clip = AnimationClip::default();
            for (place, part) in character.parts.iter().enumerate() {
                let target = cage_pose_target_named(&part.name);
                if !part.rig.attachments.is_empty() {
                    let own = part.rig.clips.get(name).cloned();
                    clip.add_curve_to_target(target, AttachmentCurve::animating(own));
                }
                let own = part.rig.clips.get(name);
                if let Some(own) = own {
                    CagePoseCurve::new(own.clone()).add_to(&mut clip, target);
                }
                // Every clip sets the place in the draw order of every part some clip moves in
                // it (back to its place in the file where this clip keys nothing); a part no
                // clip moves keeps its place without a curve to evaluate each frame.
                let reordered = part.rig.clips.values().any(|c| !c.order.is_empty());
                if reordered {
                    let order = OrderCurve::new(own.cloned(), place).animating();
                    clip.add_curve_to_target(target, order);
                }
            }
            (name.to_string(), add_clip(format!("Clip/{name}"), clip))
        })
        .collect()
}
