//! [`ClipPlayer`]: a convenience over Bevy's animation for a rig that plays one clip at a time
//! of its own file, with speed, looping, crossfades, pausing and seeking (an editor's timeline).
//! It keeps the clips' times itself and each frame sets the rig's `AnimationPlayer` to them (the
//! clips' nodes in the file's `#Graph`, paused at those times, weighted by the crossfade); Bevy's
//! animation systems then write the pose. So the pose is a pure function of the player's state:
//! pausing, seeking and replaying give the same poses.
//!
//! A game that blends, layers or transitions clips, or wants the clips' events, drives the
//! `AnimationPlayer` itself, with the file's graph and `AnimationTransitions` (the example game
//! does). (Events do not fire under a `ClipPlayer`: its clips are held paused at its times.)
//!
//! The player runs in [`CageSystems::Animate`], before Bevy's `AnimationSystems`; what they write
//! is there for [`CageSystems::Pose`] to adjust.
//!
//! ## From a `ClipPlayer` to an `AnimationPlayer`
//! - `ClipPlayer::new("walk")` becomes an `AnimationPlayer` and
//!   `AnimationGraphHandle(server.load("hero.cage.ron#Graph"))` on the rig, and
//!   `player.play(asset.clip_nodes["walk"]).repeat()` once the file has loaded.
//! - `crossfade("jump", 0.2)` becomes `AnimationTransitions::play(&mut player, node, 0.2 s)`.
//! - `speed`, `time` and `playing` become `ActiveAnimation::set_speed`, `seek_to` and
//!   `pause` / `resume`.
//! - Posing a rig by hand while its clip is held (an editor): with a `ClipPlayer`, pause it; with
//!   an `AnimationPlayer`, remove the rig's `AnimatedBy` (a paused Bevy animation still writes its
//!   pose every frame) and insert `AnimatedBy(rig)` again to resume.
//! - Either way the app needs Bevy's `AnimationPlugin` (in `DefaultPlugins`), and an asset made in
//!   code gets its clips and graph from [`CageAsset::add_animation`].

use bevy::prelude::*;

use bevy::animation::graph::{AnimationGraphHandle, AnimationNodeIndex};
use bevy::platform::collections::HashSet;

use crate::asset::CageAsset;
use crate::messages::{RigWarning, WarningKind};
use crate::rig::{CageRig, RigStatus};
use crate::schedule::{self, CageSystems};

/// Plays clips of the rig's cage file into its [`CagePose`](crate::CagePose), through the rig's
/// `AnimationPlayer` (added with it) and the file's graph (set by the player).
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(AnimationPlayer)]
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

    /// What the rig's `AnimationPlayer` plays for this state: each clip's node in the file's
    /// graph, its time and its weight (the crossfade's `f` for the new clip, `1 - f` for the old).
    /// `None` if the clip is not in the file.
    fn nodes(&self, asset: &CageAsset) -> Option<Vec<(AnimationNodeIndex, f32, f32)>> {
        let node = *asset.clip_nodes.get(&self.clip)?;
        let mut nodes = vec![(node, self.time, 1.0)];
        if let Some((from, time)) = &self.fading_from
            && let Some(&old) = asset.clip_nodes.get(from)
            && self.fade_duration > 0.0
            && old != node
        {
            let f = (self.fade_elapsed / self.fade_duration).clamp(0.0, 1.0);
            if f < 1.0 {
                nodes[0].2 = f;
                nodes.push((old, *time, 1.0 - f));
            }
        }
        Some(nodes)
    }

    /// The pose for the player's current state, computed here rather than by Bevy (an editor
    /// showing a frame): a pure function of clips and times, the same Bevy's animation writes.
    /// `None` if the clip does not exist.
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

/// Registers [`ClipPlayer`] and drives players in `PostUpdate`, in [`CageSystems::Animate`]
/// (ordered before Bevy's `AnimationSystems`).
pub struct CageClipPlugin;

impl Plugin for CageClipPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_type::<ClipPlayer>()
            .add_systems(PostUpdate, play_clips.in_set(CageSystems::Animate));
    }

    fn finish(&self, app: &mut App) {
        // Without Bevy's animation nothing plays the clips: said once, not silently.
        if !app.is_plugin_added::<bevy::animation::AnimationPlugin>() {
            warn!(
                "bevy_harmonic_cage: Bevy's AnimationPlugin is not in the app, so cage clips \
                 (ClipPlayer, the files' AnimationClips) do not play; add it (it is in \
                 DefaultPlugins)"
            );
        }
    }
}

fn play_clips(
    mut commands: Commands,
    time: Res<Time>,
    assets: Res<Assets<CageAsset>>,
    mut players: Query<(
        Entity,
        &CageRig,
        &RigStatus,
        &mut ClipPlayer,
        &mut AnimationPlayer,
        Option<&AnimationGraphHandle>,
    )>,
    // Paused players changed before their cage file loaded: their pose is still to be written.
    mut unshown: Local<HashSet<Entity>>,
    // What rigs were told (no animation graph, no such clip): each once.
    mut told: Local<HashSet<(Entity, String)>>,
    mut warnings: MessageWriter<RigWarning>,
    // Graphs Bevy has prepared for playing: it prepares a graph in `AnimationSystems` of the frame
    // after the graph's asset message, which this system reads in that frame too.
    mut graph_events: MessageReader<AssetEvent<AnimationGraph>>,
    mut prepared: Local<HashSet<AssetId<AnimationGraph>>>,
) {
    for event in graph_events.read() {
        match event {
            AssetEvent::Added { id } | AssetEvent::Modified { id } => {
                prepared.insert(*id);
            }
            AssetEvent::Removed { id } | AssetEvent::Unused { id } => {
                prepared.remove(id);
            }
            _ => {}
        }
    }
    let dt = time.delta_secs();
    for (entity, rig, status, mut player, mut animation, graph) in &mut players {
        // Time starts when the rig does: a clip is at its beginning the frame its rig first
        // follows its pose, however long the file took to load and bind.
        if player.playing && status.is_bound() {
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
        let asset = assets.get(&rig.asset);
        let nodes = asset.and_then(|asset| player.nodes(asset));
        let show = player.playing || unshown.contains(&entity);
        let wanted =
            |node: &AnimationNodeIndex| show && nodes.iter().flatten().any(|(n, _, _)| n == node);
        // Clips no longer wanted stop (checked first: a still player is not marked changed).
        let stale: Vec<_> = animation
            .playing_animations()
            .map(|(node, _)| *node)
            .filter(|node| !wanted(node))
            .collect();
        for node in stale {
            animation.stop(node);
        }
        let Some(asset) = asset else {
            continue;
        };
        let mut tell = |kind: WarningKind, message: String| {
            if told.insert((entity, message.clone())) {
                warn!("cage rig {entity}: {message}");
                warnings.write(RigWarning {
                    entity,
                    kind,
                    message,
                });
            }
        };
        let Some(handle) = &asset.animation_graph else {
            tell(
                WarningKind::NoAnimationGraph,
                format!(
                    "{}: a ClipPlayer needs the asset's animation graph, which an asset made in \
                 code has only after `CageAsset::add_animation`",
                    asset.name
                ),
            );
            continue;
        };
        if nodes.is_none() {
            tell(
                WarningKind::UnknownClip {
                    clip: player.clip.clone(),
                },
                format!(
                    "{}: the ClipPlayer plays clip {}, which the file does not have",
                    asset.name,
                    harmonic_cage_rig::quoted(&player.clip)
                ),
            );
        }
        if !show {
            continue;
        }
        // A paused player's pose is shown once Bevy can play the graph this frame.
        if prepared.contains(&handle.id()) {
            unshown.remove(&entity);
        }
        if graph.map(|g| &g.0) != Some(handle) {
            commands
                .entity(entity)
                .insert(AnimationGraphHandle(handle.clone()));
        }
        for (node, t, weight) in nodes.into_iter().flatten() {
            let active = animation.play(node);
            if !active.is_paused() || active.seek_time() != t || active.weight() != weight {
                active.pause().set_weight(weight).seek_to(t);
            }
        }
    }
}
