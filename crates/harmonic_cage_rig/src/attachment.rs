//! Attachments: other pictures a sprite shows in place of its own (a hand open or closed,
//! another hat), keyed by a clip or chosen by a game's skin. One mesh and one solve serve them
//! all: an attachment covers the same pixels as the sprite's picture, and its opaque pixels are
//! added to the picture's before the mesh is cut ([`united`]), so whichever is shown is drawn
//! whole. Showing one changes the texture and maps the mesh's uvs ([`UvMap`]), nothing else.

use std::collections::BTreeMap;

use glam::Vec2;

use crate::error::CageFileError;
use crate::file::CageFile;
use crate::names::quoted;
use crate::sprite::AlphaMask;

/// The alpha of the pictures a file's sprite names, decoded by the caller (a game's asset system,
/// or [`crate::Rig::load`] from disk): the sprite's image, and each attachment's with an `image`
/// of its own, by the attachment's name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Masks {
    /// The sprite's image.
    pub sprite: Option<AlphaMask>,
    /// The attachments' own images (an attachment that is a `rect` of the sprite's sheet has
    /// none).
    pub attachments: BTreeMap<String, AlphaMask>,
}

/// An attachment, validated: where its picture is and how the mesh's uvs reach it.
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    /// The image it is in, relative to the cage file (the sprite's own for a `rect` of its sheet).
    pub image: String,
    /// The mesh's uvs (into the sprite's image) mapped into this picture's image.
    pub uv: UvMap,
}

/// An affine map of texture coordinates, `uv * scale + offset`: a mesh's uvs into the sprite's
/// image taken to the same pixels of an attachment's picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMap {
    /// Multiplies each coordinate.
    pub scale: Vec2,
    /// Added after.
    pub offset: Vec2,
}

impl UvMap {
    /// The map that changes nothing.
    pub const IDENTITY: Self = Self {
        scale: Vec2::ONE,
        offset: Vec2::ZERO,
    };

    /// `uv` mapped.
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let p = Vec2::from(uv) * self.scale + self.offset;
        [p.x, p.y]
    }
}

/// The sprite's picture: its `rect` in its sheet, or the whole image.
fn picture(parsed: &CageFile, sheet: &AlphaMask) -> (u32, u32, u32, u32) {
    let rect = parsed.sprite.as_ref().and_then(|s| s.rect);
    rect.unwrap_or((0, 0, sheet.width(), sheet.height()))
}

/// Whether `rect` lies within a `width x height` image.
fn fits(rect: (u32, u32, u32, u32), width: u32, height: u32) -> bool {
    let inside = |at: u32, extent: u32, limit: u32| {
        extent > 0 && at.checked_add(extent).is_some_and(|end| end <= limit)
    };
    inside(rect.0, rect.2, width) && inside(rect.1, rect.3, height)
}

/// The attachments of `parsed` validated against the sprite's decoded `sheet` (`None` until it
/// is, for a caller checking the text only): each has a sprite to show in, exactly one of
/// `image` and `rect`, and a picture as many pixels wide and high as the sprite's.
pub(crate) fn attachments(
    file: &str,
    parsed: &CageFile,
    sheet: Option<&AlphaMask>,
    masks: &Masks,
) -> Result<BTreeMap<String, Attachment>, CageFileError> {
    let mut out = BTreeMap::new();
    for (name, spec) in &parsed.attachments {
        let fail = |problem: String| CageFileError::Attachment {
            file: file.to_string(),
            attachment: name.clone(),
            problem,
        };
        let Some(sprite) = &parsed.sprite else {
            return Err(fail(
                "attachments are other pictures of a `sprite`, and this file has none".into(),
            ));
        };
        let Some(sheet) = sheet else {
            // The sprite's image is not decoded (a file checked without its images).
            continue;
        };
        let own = picture(parsed, sheet);
        let uv = match (&spec.image, spec.rect) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(fail(
                    "give exactly one of `image` (a picture of its own) and `rect` (a picture \
                     in the sprite's image)"
                        .into(),
                ));
            }
            (Some(image), None) => {
                let Some(mask) = masks.attachments.get(name) else {
                    return Err(fail(format!(
                        "its image {} was not read (a caller that decodes the images itself \
                         gives it in `Masks::attachments`)",
                        quoted(image)
                    )));
                };
                if (mask.width(), mask.height()) != (own.2, own.3) {
                    return Err(fail(format!(
                        "its image {} is {} x {} pixels, the sprite's picture {} x {}: an \
                         attachment covers the same pixels as the picture it replaces",
                        quoted(image),
                        mask.width(),
                        mask.height(),
                        own.2,
                        own.3
                    )));
                }
                // The whole image stands for the picture's rect of the sheet.
                let sheet_size = Vec2::new(sheet.width() as f32, sheet.height() as f32);
                let size = Vec2::new(own.2 as f32, own.3 as f32);
                let corner = Vec2::new(own.0 as f32, own.1 as f32);
                UvMap {
                    scale: sheet_size / size,
                    offset: -corner / size,
                }
            }
            (None, Some(rect)) => {
                if !fits(rect, sheet.width(), sheet.height()) {
                    return Err(fail(format!(
                        "`rect` {rect:?} (x, y, width, height) does not fit in the sprite's {} \
                         x {} pixel image",
                        sheet.width(),
                        sheet.height()
                    )));
                }
                if (rect.2, rect.3) != (own.2, own.3) {
                    return Err(fail(format!(
                        "`rect` is {} x {} pixels, the sprite's picture {} x {}: an attachment \
                         covers the same pixels as the picture it replaces",
                        rect.2, rect.3, own.2, own.3
                    )));
                }
                let sheet_size = Vec2::new(sheet.width() as f32, sheet.height() as f32);
                UvMap {
                    scale: Vec2::ONE,
                    offset: Vec2::new(rect.0 as f32 - own.0 as f32, rect.1 as f32 - own.1 as f32)
                        / sheet_size,
                }
            }
        };
        let image = spec.image.clone().unwrap_or_else(|| sprite.image.clone());
        out.insert(name.clone(), Attachment { image, uv });
    }
    Ok(out)
}

/// The sprite's alpha with every attachment's opaque pixels added to its picture's (the largest
/// alpha of each pixel): what the mesh is cut from, so every attachment is drawn whole. Call
/// after [`attachments`] has checked the sizes.
pub(crate) fn united(parsed: &CageFile, sheet: &AlphaMask, masks: &Masks) -> AlphaMask {
    if parsed.attachments.is_empty() {
        return sheet.clone();
    }
    let own = picture(parsed, sheet);
    let mut alpha = sheet.clone();
    for (name, spec) in &parsed.attachments {
        let (source, at) = match (&spec.image, spec.rect) {
            (None, Some(rect)) => (sheet, (rect.0, rect.1)),
            _ => match masks.attachments.get(name) {
                Some(mask) => (mask, (0, 0)),
                None => continue,
            },
        };
        for y in 0..own.3 {
            for x in 0..own.2 {
                let a = source.alpha(at.0 + x, at.1 + y);
                alpha.raise(own.0 + x, own.1 + y, a);
            }
        }
    }
    alpha
}

/// Checks a clip's attachment keys name attachments of the file: `Err` names the first that
/// does not, with the names there are.
pub(crate) fn check_names<'a>(
    parsed: &CageFile,
    names: impl IntoIterator<Item = (usize, &'a str)>,
) -> Result<(), String> {
    for (k, name) in names {
        if !parsed.attachments.contains_key(name) {
            let known: Vec<String> = parsed.attachments.keys().map(|n| quoted(n)).collect();
            return Err(format!(
                "attachment key {k} names {}, which is no attachment of the file (its \
                 attachments: {})",
                quoted(name),
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ));
        }
    }
    Ok(())
}

impl crate::Rig {
    /// The attachment the sprite shows, by name (`None`: its own picture): what a clip keys
    /// (`keyed`, from [`crate::Clip::attachment_at`]) when it keys one, else the game's `skin`
    /// when the rig has an attachment of that name, else its own picture. The plugin and
    /// `harmonic-cage render` both choose with this.
    pub fn shown<'a>(
        &'a self,
        keyed: Option<Option<&'a str>>,
        skin: Option<&str>,
    ) -> Option<&'a str> {
        match keyed {
            Some(keyed) => keyed,
            None => skin.and_then(|s| self.attachments.get_key_value(s).map(|(k, _)| k.as_str())),
        }
    }
}
