//! Clip playback: a component that plays a cage file's named clips, with looping, speed and
//! crossfades. The pose is a pure function of the clips' times, so pausing, seeking and replaying
//! give the same poses.
//!
//! Playback runs in [`CageSystems::Animate`], first of the plugin's sets in `PostUpdate`, so that
//! game code can order itself after it (in [`CageSystems::Pose`], to adjust a clip's pose) and
//! the pose is deformed the frame it is played.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig};
use crate::rig::CageSystems;

/// Plays clips of the rig's cage file into its [`CagePose`].
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct ClipPlayer {
    /// The clip playing.
    pub clip: String,
    /// Seconds into it.
    pub time: f32,
    /// Playback speed (1 = real time).
    pub speed: f32,
    /// Whether time advances. A paused player stops writing the pose (so an editor can pose the
    /// cage by hand) until it is changed again (seeking a paused clip shows that time's pose).
    pub playing: bool,
    /// A clip being faded out: `(name, its time)`.
    pub fading_from: Option<(String, f32)>,
    /// Crossfade length in seconds.
    pub fade_duration: f32,
    /// Seconds since the crossfade began.
    pub fade_elapsed: f32,
}

impl ClipPlayer {
    /// Plays `clip` from its start.
    pub fn new(clip: impl Into<String>) -> Self {
        Self {
            clip: clip.into(),
            time: 0.0,
            speed: 1.0,
            playing: true,
            fading_from: None,
            fade_duration: 0.0,
            fade_elapsed: 0.0,
        }
    }

    /// Switches to `clip`, blending from the current one over `seconds`.
    pub fn crossfade(&mut self, clip: impl Into<String>, seconds: f32) {
        let clip = clip.into();
        if clip == self.clip {
            return;
        }
        self.fading_from = Some((std::mem::replace(&mut self.clip, clip), self.time));
        self.time = 0.0;
        self.fade_duration = seconds.max(0.0);
        self.fade_elapsed = 0.0;
    }

    /// The pose for the player's current state: a pure function of clips and times. `None` if the
    /// clip does not exist.
    pub fn pose(&self, asset: &CageAsset) -> Option<Vec<Vec2>> {
        let mut pose = Vec::new();
        asset.clips.get(&self.clip)?.sample(self.time, &mut pose);
        if let Some((from, time)) = &self.fading_from
            && let Some(clip) = asset.clips.get(from)
            && self.fade_duration > 0.0
        {
            let mut old = Vec::new();
            clip.sample(*time, &mut old);
            let f = (self.fade_elapsed / self.fade_duration).clamp(0.0, 1.0);
            for (p, q) in pose.iter_mut().zip(old) {
                *p = q.lerp(*p, f);
            }
        }
        Some(pose)
    }
}

/// Registers [`ClipPlayer`] and advances players in `PostUpdate`, in [`CageSystems::Animate`]
/// (which [`CageRigPlugin`](crate::CageRigPlugin) orders before the other stages).
pub struct CageClipPlugin;

impl Plugin for CageClipPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<ClipPlayer>()
            .add_systems(PostUpdate, play_clips.in_set(CageSystems::Animate));
    }
}

fn play_clips(
    time: Res<Time>,
    assets: Res<Assets<CageAsset>>,
    mut players: Query<(Entity, &CageRig, &mut ClipPlayer, &mut CagePose)>,
    // Paused players changed before their cage file loaded: their pose is still to be written.
    mut unshown: Local<bevy::platform::collections::HashSet<Entity>>,
) {
    let dt = time.delta_secs();
    for (entity, rig, mut player, mut pose) in &mut players {
        if player.playing {
            let step = dt * player.speed;
            player.time += step;
            if let Some((_, t)) = player.fading_from.as_mut() {
                *t += step;
            }
            player.fade_elapsed += dt;
            if player.fade_elapsed >= player.fade_duration {
                player.fading_from = None;
            }
        }
        // A paused player leaves the pose to others (an editor posing by hand), unless it was
        // just changed (seeking a paused clip shows that time's pose).
        if player.is_changed() {
            unshown.insert(entity);
        }
        if !(player.playing || unshown.contains(&entity)) {
            continue;
        }
        let Some(asset) = assets.get(&rig.asset) else {
            continue;
        };
        unshown.remove(&entity);
        if let Some(new) = player.pose(asset)
            && new.len() == asset.cage.len()
        {
            // Writing only on change keeps `Changed<CagePose>` meaningful for the deform stage.
            pose.set_if_neq(CagePose(new));
        }
    }
}
