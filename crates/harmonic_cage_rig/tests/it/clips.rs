//! Clip checks: every key as written, every stretch between keys exactly (a fold that lasts an
//! instant between samples is found, at the clip time it happens), the mesh too with a binding,
//! and agreement with dense sampling of [`Clip::sample`] on random clips.

use glam::Vec2;
use harmonic_cage::{Cage, MotionFault};
use harmonic_cage_rig::{Clip, ClipFault, Rig};
use proptest::prelude::*;

const SQUARE: &str = "cage: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]";
const MESH: &str =
    "mesh: (positions: [(0.5, 0.5), (1.5, 0.5), (1.0, 1.5)], triangles: [(0, 1, 2)])";
const REST: &str = "[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]";
/// The square mirrored about x = 1: a cage, but every vertex reaches x = 1 half way to it.
const MIRRORED: &str = "[(2.0, 0.0), (0.0, 0.0), (0.0, 2.0), (2.0, 2.0)]";

use crate::common::load;

fn clip(looping: bool, keys: &[(f32, &str)]) -> String {
    let keys: Vec<String> = keys
        .iter()
        .map(|(t, pose)| format!("(time: {t:?}, pose: {pose})"))
        .collect();
    format!("\"c\": (looping: {looping}, keys: [{}])", keys.join(", "))
}

/// The square rig with `settings` (each followed by a comma) and the clip `c`.
fn rig_with(settings: &str, clip: String) -> Rig {
    load(&format!("({SQUARE}, {MESH}, {settings}clips: {{{clip}}})")).unwrap()
}

#[test]
fn a_mirrored_key_is_refused_half_way_between_keys() {
    let rig = rig_with("", clip(false, &[(1.0, REST), (3.0, MIRRORED)]));
    // Both keys are cages, and every one of 8 evenly spaced samples between them is one too:
    // the old check passed this clip.
    let mut pose = Vec::new();
    for k in 1..=8 {
        rig.clips["c"].sample(1.0 + 2.0 * k as f32 / 9.0, &mut pose);
        assert!(Cage::from_vec2(&pose).is_ok());
    }
    let problems = rig.clip_problems();
    assert_eq!(problems.len(), 1, "{problems:?}");
    let p = &problems[0];
    assert_eq!((p.clip.as_str(), p.key), ("c", None));
    // Half way through the stretch from t = 1 to t = 3.
    assert!((p.time - 2.0).abs() < 1e-6, "{p:?}");
    assert!(
        matches!(
            p.problem,
            ClipFault::Between(MotionFault::VerticesMeet { .. })
        ),
        "{p:?}"
    );
    assert!(
        p.problem.to_string().starts_with("posed cage: "),
        "{}",
        p.problem
    );
}

#[test]
fn a_looping_clip_has_no_stretch_from_its_last_key_to_its_first() {
    // `Clip::sample` wraps the time into [0, duration): it holds the first key there and never
    // interpolates from the last key back to the first, so there is nothing to check between
    // them. Rest -> mirrored -> rest: one collapse in each stretch, at 0.5 and 1.5.
    let rig = rig_with("", clip(true, &[(0.0, REST), (1.0, MIRRORED), (2.0, REST)]));
    let times: Vec<f32> = rig.clip_problems().iter().map(|p| p.time).collect();
    assert_eq!(times.len(), 2, "{times:?}");
    assert!((times[0] - 0.5).abs() < 1e-6 && (times[1] - 1.5).abs() < 1e-6);
    // Rest -> mirrored, looping: the jump back is no stretch, so only the one collapse.
    let rig = rig_with("", clip(true, &[(0.0, REST), (1.0, MIRRORED)]));
    assert_eq!(rig.clip_problems().len(), 1);
    // Keys at the same time are a jump, not a stretch.
    let rig = rig_with("", clip(false, &[(0.0, REST), (0.0, MIRRORED)]));
    assert!(rig.clip_problems().is_empty());
}

#[test]
fn a_bad_key_is_reported_as_a_key_and_the_stretch_into_it_where_it_starts() {
    // Vertex 2 goes down through edge 0: the stretch crosses y = 0 two thirds of the way, and
    // the key is folded.
    let folded = "[(0.0, 0.0), (2.0, 0.0), (1.0, -1.0), (0.0, 2.0)]";
    let rig = rig_with("", clip(false, &[(0.0, REST), (3.0, folded), (4.0, REST)]));
    let problems = rig.clip_problems();
    let between: Vec<_> = problems.iter().filter(|p| p.key.is_none()).collect();
    assert!(problems.iter().any(|p| p.key == Some(1)), "{problems:?}");
    assert!(matches!(
        problems.iter().find(|p| p.key == Some(1)).unwrap().problem,
        ClipFault::Key(_)
    ));
    // Only the stretch into the key: the one out of it starts from no cage.
    assert_eq!(between.len(), 1, "{problems:?}");
    assert!((between[0].time - 2.0).abs() < 1e-5, "{problems:?}");
    // A key that merely touches is the key's report, not also the stretch's.
    let touching = "[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (0.0, 2.0)]";
    let rig = rig_with("", clip(false, &[(0.0, REST), (1.0, touching)]));
    let problems = rig.clip_problems();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].key, Some(1));
}

#[test]
fn with_a_binding_the_mesh_is_checked_at_and_between_keys() {
    let rig = rig_with(
        "solver: (method: MeanValue), ",
        clip(false, &[(0.0, REST), (2.0, MIRRORED)]),
    );
    let binding = rig.bind().unwrap();
    let problems = rig.clip_problems_with_binding(&binding).unwrap();
    // The cage collapses at t = 1, and with it the mesh (mean value coordinates reproduce the
    // mirror, an affine map); at the mirrored key the triangle is flipped.
    let folds: Vec<_> = problems
        .iter()
        .filter(|p| {
            matches!(
                p.problem,
                ClipFault::Between(MotionFault::TriangleFolds { triangle: 0, .. })
            )
        })
        .collect();
    assert_eq!(folds.len(), 1, "{problems:?}");
    assert!((folds[0].time - 1.0).abs() < 1e-3, "{problems:?}");
    assert!(folds[0].problem.to_string().starts_with("posed mesh: "));
    assert!(
        problems.iter().any(|p| p.key == Some(1)
            && p.problem
                == ClipFault::Flipped {
                    triangle: 0,
                    more: 0
                }),
        "{problems:?}"
    );
    assert_eq!(
        problems
            .iter()
            .filter(|p| matches!(
                p.problem,
                ClipFault::Between(MotionFault::VerticesMeet { .. })
            ))
            .count(),
        1
    );
    // The cage-only check is the same minus the mesh's problems.
    let cage_only = rig.clip_problems();
    assert_eq!(
        cage_only,
        problems
            .iter()
            .filter(|p| !matches!(
                p.problem,
                ClipFault::Flipped { .. } | ClipFault::Between(MotionFault::TriangleFolds { .. })
            ))
            .cloned()
            .collect::<Vec<_>>()
    );
    // A clip that bends the cage gently folds nothing.
    let gentle = "[(0.0, 0.0), (2.0, 0.0), (2.4, 2.2), (0.0, 2.0)]";
    let rig = rig_with(
        "solver: (method: MeanValue), ",
        clip(true, &[(0.0, REST), (1.0, gentle), (2.0, REST)]),
    );
    assert!(rig.clip_problems_with_binding(&binding).unwrap().is_empty());
    // A binding for another mesh is refused.
    let other = load(&format!(
        "({SQUARE}, mesh: (positions: [(0.5, 0.5), (1.5, 0.5)], triangles: []), solver: (method: MeanValue))"
    ))
    .unwrap();
    assert!(
        rig.clip_problems_with_binding(&other.bind().unwrap())
            .is_err()
    );
}

/// A random clip of the square: each key the rest square or its mirror image, every corner
/// moved by up to `reach`.
fn random_clip() -> impl Strategy<Value = Clip> {
    (
        proptest::collection::vec(
            (
                0.1f32..2.0,
                any::<bool>(),
                proptest::collection::vec((-1.0f32..1.0, -1.0f32..1.0), 4),
            ),
            2..5,
        ),
        0.0f32..1.5,
        any::<bool>(),
    )
        .prop_map(|(keys, reach, looping)| {
            let rest = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
            let mut time = 0.0;
            let keys = keys
                .into_iter()
                .enumerate()
                .map(|(k, (gap, mirrored, moves))| {
                    if k > 0 {
                        time += gap;
                    }
                    let pose = rest
                        .iter()
                        .zip(moves)
                        .map(|(&(x, y), (dx, dy))| {
                            let x = if mirrored { 2.0 - x } else { x };
                            Vec2::new(x + dx * reach, y + dy * reach)
                        })
                        .collect();
                    (time, pose)
                })
                .collect();
            Clip {
                looping,
                keys,
                order: Vec::new(),
                attachment: Vec::new(),
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Random clips: every stretch from a valid key in which one of 2 000 samples of
    /// [`Clip::sample`] is not a cage is reported, no later than that sample (up to `1e-5`, for
    /// the `f32` rounding of times and samples); at most one report per stretch.
    #[test]
    fn stretch_reports_agree_with_dense_sampling(clip in random_clip()) {
        let mut rig = load(&format!("({SQUARE}, {MESH})")).unwrap();
        rig.clips.insert("c".into(), clip.clone());
        let problems = rig.clip_problems();
        let mut pose = Vec::new();
        for (k, pair) in clip.keys.windows(2).enumerate() {
            let ((t0, p0), (t1, _)) = (&pair[0], &pair[1]);
            let reported: Vec<f32> = problems
                .iter()
                .filter(|p| p.key.is_none() && p.time >= *t0 && p.time <= *t1)
                .map(|p| p.time)
                .collect();
            prop_assert!(reported.len() <= 1, "{problems:?}");
            if Cage::from_vec2(p0).is_err() {
                continue;
            }
            // Strictly inside: the end key is sampled as a key (a looping clip's last key
            // would wrap).
            let first_bad = (1..2000).map(|s| t0 + (t1 - t0) * s as f32 / 2000.0).find(|&t| {
                clip.sample(t, &mut pose);
                Cage::from_vec2(&pose).is_err()
            });
            if let Some(s) = first_bad {
                prop_assert!(
                    reported.first().is_some_and(|&r| r <= s + 1e-5),
                    "stretch {k}: sampled {s}, reported {reported:?}: {problems:?}"
                );
            }
        }
    }
}
