//! The level: the sky's hills, the ground with a hill the player walks over (so its feet are
//! planted by IK where the ground is not flat), and the flag's pole.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

/// World y of the flat ground's top.
pub const GROUND: f32 = -250.0;
/// How high the hill rises above the flat ground.
pub const HILL: f32 = 30.0;
/// Where the hill starts rising, is level on top (from the second to the third) and is back down.
const HILL_AT: [f32; 4] = [-305.0, -235.0, -110.0, -40.0];
const EARTH: Color = Color::srgb(0.45, 0.33, 0.22);
const GRASS: Color = Color::srgb(0.30, 0.62, 0.25);
/// The grass strip's depth.
const GRASS_DEPTH: f32 = 16.0;

/// The ground's height at world `x`: flat, with the hill (smooth slopes up and down).
pub fn ground_at(x: f32) -> f32 {
    let slope = |a: f32, b: f32| {
        let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    GROUND + HILL * (slope(HILL_AT[0], HILL_AT[1]) - slope(HILL_AT[2], HILL_AT[3]))
}

/// A strip under the ground's profile from `x0` to `x1`: from `depth` below it up to it, or
/// (negative `depth`) the band `depth` deep under it.
fn strip(x0: f32, x1: f32, bottom: impl Fn(f32) -> f32, top: impl Fn(f32) -> f32) -> Mesh {
    let steps = 64;
    let mut positions = Vec::new();
    for k in 0..=steps {
        let x = x0 + (x1 - x0) * k as f32 / steps as f32;
        positions.push([x, bottom(x), 0.0]);
        positions.push([x, top(x), 0.0]);
    }
    let mut indices = Vec::new();
    for k in 0..steps as u32 {
        let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
        indices.extend([a, c, b, b, c, d]);
    }
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_indices(Indices::U32(indices))
}

pub(super) fn spawn_level(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    commands.spawn(Camera2d);
    let mut block = |size: Vec2, at: Vec3, color: Color| {
        commands.spawn((
            Mesh2d(meshes.add(Rectangle::new(size.x, size.y))),
            MeshMaterial2d(materials.add(color)),
            Transform::from_translation(at),
        ));
    };
    // Hills far away, the ground, a strip of grass, the flag's pole.
    block(
        Vec2::new(900.0, 260.0),
        Vec3::new(-420.0, GROUND + 40.0, -5.0),
        Color::srgb(0.55, 0.74, 0.55),
    );
    block(
        Vec2::new(700.0, 200.0),
        Vec3::new(380.0, GROUND + 30.0, -5.0),
        Color::srgb(0.50, 0.70, 0.52),
    );
    block(
        Vec2::new(2400.0, 300.0),
        Vec3::new(0.0, GROUND - 150.0, -1.0),
        EARTH,
    );
    block(
        Vec2::new(2400.0, GRASS_DEPTH),
        Vec3::new(0.0, GROUND - GRASS_DEPTH / 2.0, -0.5),
        GRASS,
    );
    block(
        Vec2::new(8.0, 330.0),
        Vec3::new(430.0, GROUND + 165.0, -0.4),
        Color::srgb(0.35, 0.35, 0.38),
    );
    // The hill: earth up to a grass strip that follows the slope.
    let (x0, x1) = (HILL_AT[0], HILL_AT[3]);
    for (mesh, color, z) in [
        (
            strip(
                x0,
                x1,
                |_| GROUND - GRASS_DEPTH,
                |x| ground_at(x) - GRASS_DEPTH,
            ),
            EARTH,
            -0.45,
        ),
        (
            strip(x0, x1, |x| ground_at(x) - GRASS_DEPTH, ground_at),
            GRASS,
            -0.4,
        ),
    ] {
        commands.spawn((
            Mesh2d(meshes.add(mesh)),
            MeshMaterial2d(materials.add(color)),
            Transform::from_xyz(0.0, 0.0, z),
        ));
    }
}
