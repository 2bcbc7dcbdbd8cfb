//! A textured rig in one component, behind the `material` feature (it needs Bevy's 2D
//! renderer, which the rest of the plugin does not): [`RigTexture`] on a rig gives it a
//! `MeshMaterial2d<ColorMaterial>` of its cage file's texture; on a layered character, each part
//! gets its own part's texture. The rigs of one file and tint share one material; a rig whose
//! file is swapped gets the new file's.

use std::collections::HashMap;

use bevy::color::ColorToPacked;
use bevy::prelude::*;
use bevy::sprite_render::{ColorMaterial, MeshMaterial2d};

use crate::asset::CageAsset;
use crate::parts::CagePart;
use crate::rig::CageRig;
use crate::schedule::{self, CageSystems};

/// Draw this rig with its cage file's texture (`FILE#texture`), tinted by `color`. On a layered
/// character's entity, its parts are drawn each with its own texture (`FILE#Part/NAME/texture`).
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct RigTexture {
    /// Multiplies the texture (white: as it is).
    pub color: Color,
}

impl Default for RigTexture {
    fn default() -> Self {
        Self {
            color: Color::WHITE,
        }
    }
}

/// The material a rig was given, and for which file and tint.
#[derive(Component)]
struct Textured(AssetId<CageAsset>, [u8; 4]);

/// One material per file and tint, while rigs use it (only ids: a material no rig holds is freed
/// by Bevy, and made again when wanted).
#[derive(Resource, Default)]
struct Materials(HashMap<(AssetId<CageAsset>, [u8; 4]), AssetId<ColorMaterial>>);

/// Gives rigs with a [`RigTexture`] their file's texture as a material.
pub struct CageMaterialPlugin;

impl Plugin for CageMaterialPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_type::<RigTexture>()
            .init_resource::<Materials>()
            .add_systems(PostUpdate, texture_rigs.in_set(CageSystems::Prepare));
    }
}

fn texture_rigs(
    mut commands: Commands,
    rigs: Query<(
        Entity,
        &CageRig,
        Option<&RigTexture>,
        Option<&CagePart>,
        Option<&Textured>,
    )>,
    textures: Query<&RigTexture>,
    assets: Res<Assets<CageAsset>>,
    materials: Option<ResMut<Assets<ColorMaterial>>>,
    mut made: ResMut<Materials>,
) {
    // No 2D renderer in this app (a headless server): nothing to draw with.
    let Some(mut materials) = materials else {
        return;
    };
    for (entity, rig, own, part, textured) in &rigs {
        // A layered character's parts are drawn with the character's `RigTexture` (each with its
        // own part's texture) unless a part has one of its own.
        let Some(texture) = own.or_else(|| part.and_then(|p| textures.get(p.character).ok()))
        else {
            continue;
        };
        let key = (rig.asset.id(), texture.color.to_srgba().to_u8_array());
        if textured.is_some_and(|t| (t.0, t.1) == key) {
            continue;
        }
        let Some(asset) = assets.get(key.0) else {
            continue;
        };
        let material = made
            .0
            .get(&key)
            .and_then(|id| materials.get_strong_handle(*id))
            .unwrap_or_else(|| {
                let handle = materials.add(ColorMaterial {
                    color: texture.color,
                    texture: asset.texture.clone(),
                    ..default()
                });
                made.0.insert(key, handle.id());
                handle
            });
        made.0.retain(|_, id| materials.contains(*id));
        commands
            .entity(entity)
            .insert((MeshMaterial2d(material), Textured(key.0, key.1)));
    }
}
