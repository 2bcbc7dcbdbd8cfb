//! A textured rig in one component, behind the `material` feature (it needs Bevy's 2D
//! renderer, which the rest of the plugin does not): [`RigTexture`] on a rig gives it a
//! `MeshMaterial2d<ColorMaterial>` of its cage file's texture; on a layered character, each part
//! gets its own part's texture. The picture shown is the sprite's own or the attachment its
//! clips key or its skin chooses (the attachment's texture, its uvs mapped by the material's
//! `uv_transform`). The rigs of one file, tint and picture share one material; a rig whose file
//! is swapped gets the new file's.

use bevy::platform::collections::HashMap;

use bevy::color::ColorToPacked;
use bevy::math::Affine2;
use bevy::prelude::*;
use bevy::sprite_render::{ColorMaterial, MeshMaterial2d};

use crate::asset::CageAsset;
use crate::attachment::{CageSkin, KeyedAttachment};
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

/// What a rig's material is made for: its file, its tint, and the attachment it shows (`None`:
/// the sprite's own picture).
type MaterialKey = (AssetId<CageAsset>, [u8; 4], Option<String>);

/// The material a rig was given, and for what.
#[derive(Component)]
struct Textured(MaterialKey);

/// One material per file, tint and picture, while rigs use it (only ids: a material no rig
/// holds is freed by Bevy, and made again when wanted).
#[derive(Resource, Default)]
struct Materials(HashMap<MaterialKey, AssetId<ColorMaterial>>);

/// Gives rigs with a [`RigTexture`] their file's texture as a material, showing the attachment
/// their clips key or their skin chooses ([`KeyedAttachment`], [`CageSkin`]).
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
    rigs: Query<
        (
            Entity,
            &CageRig,
            Option<&RigTexture>,
            Option<&CagePart>,
            &KeyedAttachment,
            Option<&CageSkin>,
            Option<&Textured>,
        ),
        Or<(With<RigTexture>, With<CagePart>)>,
    >,
    characters: Query<(Option<&RigTexture>, Option<&CageSkin>)>,
    assets: Res<Assets<CageAsset>>,
    materials: Option<ResMut<Assets<ColorMaterial>>>,
    mut made: ResMut<Materials>,
) {
    // No 2D renderer in this app (a headless server): nothing to draw with.
    let Some(mut materials) = materials else {
        return;
    };
    for (entity, rig, own, part, keyed, skin, textured) in &rigs {
        // A layered character's parts are drawn with the character's `RigTexture` (each with its
        // own part's texture) and skin unless a part has its own.
        let character = part.and_then(|p| characters.get(p.character).ok());
        let Some(texture) = own.or_else(|| character.and_then(|c| c.0)) else {
            continue;
        };
        let skin = skin.or_else(|| character.and_then(|c| c.1));
        let Some(asset) = assets.get(rig.asset.id()) else {
            continue;
        };
        let shown = asset
            .rig
            .shown(keyed.keyed(), skin.map(|s| s.0.as_str()))
            .map(str::to_string);
        let key = (
            rig.asset.id(),
            texture.color.to_srgba().to_u8_array(),
            shown,
        );
        if textured.is_some_and(|t| t.0 == key) {
            continue;
        }
        let material = match made
            .0
            .get(&key)
            .and_then(|id| materials.get_strong_handle(*id))
        {
            Some(material) => material,
            None => {
                let (image, uv_transform) = match &key.2 {
                    None => (asset.texture.clone(), Affine2::IDENTITY),
                    Some(name) => {
                        let uv = asset.rig.attachments.get(name).map(|a| a.uv);
                        let uv = uv.unwrap_or(harmonic_cage_rig::UvMap::IDENTITY);
                        (
                            asset.attachment_textures.get(name).cloned(),
                            Affine2::from_scale_angle_translation(uv.scale, 0.0, uv.offset),
                        )
                    }
                };
                let handle = materials.add(ColorMaterial {
                    color: texture.color,
                    texture: image,
                    uv_transform,
                    ..default()
                });
                made.0.insert(key.clone(), handle.id());
                handle
            }
        };
        made.0.retain(|_, id| materials.contains(*id));
        commands
            .entity(entity)
            .insert((MeshMaterial2d(material), Textured(key)));
    }
}
