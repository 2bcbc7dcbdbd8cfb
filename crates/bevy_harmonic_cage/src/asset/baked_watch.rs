//! Baked weights saved after their cage file was loaded (`harmonic-cage bake` run while the game
//! runs). Bevy watches the files a loader read; a baked file that did not exist when the cage
//! file loaded was not read, so Bevy would never notice it appear. While the asset server
//! watches for changes, this looks for it instead, once every
//! [`CageSettings::baked_poll_seconds`](crate::CageSettings::baked_poll_seconds), through the
//! cage file's own asset source, and reloads the cage file when it appears. From then on the
//! baked file is one the loader read, and Bevy's watcher sees its changes (a stale one is still
//! refused, with a warning).

use bevy::platform::collections::HashMap;

use bevy::asset::AssetPath;
use bevy::prelude::*;
use bevy::tasks::{IoTaskPool, Task, futures::check_ready};
use harmonic_cage_rig::baked_path;

use super::CageAsset;
use crate::schedule::CageSettings;

/// The looks under way, one per cage asset without a baked file, and when the last round began.
#[derive(Resource, Default)]
pub(super) struct BakedWatch {
    looking: HashMap<AssetId<CageAsset>, Task<bool>>,
    last_round: Option<f64>,
}

/// Where the baked weights of the cage file at `path` would be.
fn baked_beside(path: &AssetPath<'_>) -> Option<AssetPath<'static>> {
    let name = path.path().file_name()?.to_string_lossy().into_owned();
    path.resolve_embed_str(&baked_path(&name)).ok()
}

pub(super) fn watch_baked(
    mut watch: ResMut<BakedWatch>,
    assets: Res<Assets<CageAsset>>,
    server: Res<AssetServer>,
    settings: Res<CageSettings>,
    time: Res<Time<Real>>,
) {
    if !server.watching_for_changes() {
        return;
    }
    // Finished looks: reload the cage file whose baked file has appeared.
    watch.looking.retain(|id, task| match check_ready(task) {
        Some(found) => {
            if found && let Some(path) = server.get_path(*id) {
                server.reload(path.into_owned());
            }
            false
        }
        None => true,
    });
    let now = time.elapsed_secs_f64();
    if watch
        .last_round
        .is_some_and(|last| now - last < f64::from(settings.baked_poll_seconds))
    {
        return;
    }
    watch.last_round = Some(now);
    for (id, asset) in assets.iter() {
        // A baked file the loader read (used or refused) is watched by Bevy already.
        if !asset.use_baked
            || asset.baked.is_some()
            || asset.baked_refused.is_some()
            || watch.looking.contains_key(&id)
        {
            continue;
        }
        let Some(baked) = server.get_path(id).as_ref().and_then(baked_beside) else {
            continue;
        };
        let server = server.clone();
        let task = IoTaskPool::get().spawn(async move {
            let Ok(source) = server.get_source(baked.source()) else {
                return false;
            };
            source.reader().read(baked.path()).await.is_ok()
        });
        watch.looking.insert(id, task);
    }
}
