//! Binding a mesh once and deforming it: a pure function of the pose.

use crate::common;

use glam::{DVec2, Vec2};
use harmonic_cage::{
    BindError, Binding, CholeskySolver, DeformError, Grid, LookupError, Outside, Resolution, Solver,
};

fn humanoid_binding() -> (harmonic_cage::Cage, Binding, Vec<DVec2>) {
    let case = common::SeedCase::load("seed_human_s6");
    let cage = case.cage();
    let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(128), u64::MAX).unwrap();
    let (coords, _) = CholeskySolver::default().solve(&cage, &grid).unwrap();
    let model: Vec<DVec2> = case.model.iter().map(|p| DVec2::from(*p)).collect();
    let binding = Binding::new(&coords, &model, Outside::Error).unwrap();
    (cage, binding, model)
}

fn rest_pose(cage: &harmonic_cage::Cage) -> Vec<Vec2> {
    cage.vertices().iter().map(|v| v.as_vec2()).collect()
}

#[test]
fn rest_pose_reproduces_the_rest_mesh() {
    let (cage, binding, model) = humanoid_binding();
    let out = binding.deform(&rest_pose(&cage)).unwrap();
    for (a, b) in out.iter().zip(&model) {
        assert!(a.as_dvec2().distance(*b) < 1e-5, "{a} vs {b}");
    }
}

#[test]
fn deformation_does_not_depend_on_the_order_of_key_presses() {
    // The prototype's failure: move vertex A four steps then B four steps, or B then A.
    let (cage, binding, _) = humanoid_binding();
    let (a, b) = (2, 16); // the two hands
    let step = Vec2::new(0.25, 0.5);
    let press = |pose: &mut Vec<Vec2>, vertex: usize, frames: &mut Vec<Vec<Vec2>>| {
        for _ in 0..4 {
            pose[vertex] += step;
            frames.push(binding.deform(pose).unwrap());
        }
    };
    let (mut first, mut second) = (rest_pose(&cage), rest_pose(&cage));
    let (mut frames_ab, mut frames_ba) = (Vec::new(), Vec::new());
    press(&mut first, a, &mut frames_ab);
    press(&mut first, b, &mut frames_ab);
    press(&mut second, b, &mut frames_ba);
    press(&mut second, a, &mut frames_ba);
    assert_eq!(first, second);
    let (last_ab, last_ba) = (frames_ab.last().unwrap(), frames_ba.last().unwrap());
    assert_eq!(last_ab, last_ba, "same pose, different positions");
    // And a fresh evaluation of the same pose agrees bit for bit, on one thread or several.
    assert_eq!(&binding.deform(&first).unwrap(), last_ab);
    let mut parallel = vec![Vec2::ZERO; binding.mesh_vertices()];
    binding.deform_into_parallel(&first, &mut parallel).unwrap();
    assert_eq!(&parallel, last_ab);
}

#[test]
fn truncation_keeps_a_partition_of_unity_and_reports_its_cost() {
    let (cage, binding, _) = humanoid_binding();
    let pose = rest_pose(&cage);
    let (four, error4) = binding.truncated(4, &pose).unwrap();
    let (all, error_all) = binding.truncated(cage.len(), &pose).unwrap();
    for v in 0..four.mesh_vertices() {
        let row = four.row(v);
        assert!(row.iter().filter(|w| **w != 0.0).count() <= 4);
        assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
    assert_eq!(error_all, 0.0);
    assert_eq!(all, binding);
    assert!(
        error4 > 0.0,
        "truncating a 19-vertex cage to 4 should cost something"
    );
}

#[test]
fn outside_vertices_are_reported_by_index() {
    let cage = common::convex();
    let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(32), u64::MAX).unwrap();
    let (coords, _) = CholeskySolver::default().solve(&cage, &grid).unwrap();
    let rest = [DVec2::new(2.0, 2.0), DVec2::new(20.0, 2.0)];
    let err = Binding::new(&coords, &rest, Outside::Error).unwrap_err();
    assert!(
        matches!(
            err,
            BindError {
                vertex: 1,
                source: LookupError::OutsideCage { .. }
            }
        ),
        "{err}"
    );
    assert!(Binding::new(&coords, &rest, Outside::Clamp).is_ok());
}

#[test]
fn wrong_pose_length_is_an_error() {
    let (_, binding, _) = humanoid_binding();
    let err = binding.deform(&[Vec2::ZERO; 3]).unwrap_err();
    assert_eq!(
        err,
        DeformError::PoseLength {
            expected: 19,
            got: 3
        }
    );
}

mod methods {
    use super::*;
    use glam::DMat2;
    use harmonic_cage::{BindSettings, Method, bind};

    fn rest_model() -> (harmonic_cage::Cage, Vec<DVec2>) {
        let case = common::SeedCase::load("seed_human_s6");
        (
            case.cage(),
            case.model.iter().map(|p| DVec2::from(*p)).collect(),
        )
    }

    #[test]
    fn every_method_reproduces_the_rest_mesh() {
        let (cage, model) = rest_model();
        for method in [Method::Harmonic, Method::MeanValue, Method::Green] {
            let settings = BindSettings {
                method,
                ..BindSettings::default()
            };
            let binding = bind(&cage, &model, &settings).unwrap();
            assert_eq!(binding.is_green(), method == Method::Green);
            for (a, b) in binding
                .deform(&rest_pose(&cage))
                .unwrap()
                .iter()
                .zip(&model)
            {
                assert!(a.as_dvec2().distance(*b) < 1e-4, "{method:?}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_green_binding_follows_a_similarity_of_the_cage() {
        let (cage, model) = rest_model();
        let binding = bind(
            &cage,
            &model,
            &BindSettings {
                method: Method::Green,
                ..BindSettings::default()
            },
        )
        .unwrap();
        let (rotation, shift) = (DMat2::from_angle(-0.4) * 0.6, DVec2::new(1.0, 2.0));
        let pose: Vec<Vec2> = cage
            .vertices()
            .iter()
            .map(|v| (rotation * *v + shift).as_vec2())
            .collect();
        for (a, b) in binding.deform(&pose).unwrap().iter().zip(&model) {
            assert!(a.as_dvec2().distance(rotation * *b + shift) < 1e-4, "{a}");
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        let (cage, model) = rest_model();
        let settings = BindSettings {
            tolerance: -1.0,
            ..BindSettings::default()
        };
        assert!(matches!(
            bind(&cage, &model, &settings),
            Err(harmonic_cage::RigError::Solve(_))
        ));
    }
}

#[test]
fn progress_moves_forward_to_one_while_another_thread_watches() {
    let case = common::SeedCase::load("seed_human_s6");
    let cage = case.cage();
    let rest: Vec<DVec2> = common::sample_points(&cage, 20_000, 0.05);
    let settings = harmonic_cage::BindSettings {
        resolution: Resolution::CellsOnLongerSide(256),
        outside: Outside::Clamp,
        ..Default::default()
    };
    let progress = harmonic_cage::Progress::new();
    let (binding, seen) = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| {
            let mut seen = vec![progress.get()];
            while progress.get() < 1.0 {
                seen.push(progress.get());
                std::thread::yield_now();
            }
            seen
        });
        let binding = harmonic_cage::bind_with_progress(&cage, &rest, &settings, &progress);
        (binding, watcher.join().unwrap())
    });
    let (binding, report) = binding.unwrap();
    assert_eq!(binding.mesh_vertices(), rest.len());
    let solve = report.solve.expect("a harmonic bind solves");
    assert!(
        solve.residual <= settings.tolerance && solve.interior > 10_000,
        "{solve:?}"
    );
    assert!(report.seconds >= solve.seconds);
    assert_eq!(progress.get(), 1.0);
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "never backwards");
    // The watcher saw the solve part way (the grid stages, then the vertex chunks).
    assert!(
        seen.iter().any(|p| *p > 0.0 && *p < 1.0),
        "{:?}",
        &seen[..seen.len().min(10)]
    );
    // Binding in chunks gives the same rows as binding at once.
    let grid = settings.grid(&cage).unwrap();
    let solvers =
        harmonic_cage::HarmonicSolvers::new(settings.tolerance, settings.memory_budget, 1);
    let (coords, _, _) = settings
        .solver
        .solve(&solvers, &cage, &grid, &harmonic_cage::Progress::new())
        .unwrap();
    assert_eq!(
        binding,
        Binding::new(&coords, &rest, Outside::Clamp).unwrap()
    );
}

#[test]
fn the_weight_table_round_trips_and_deforms_as_its_sums() {
    // 13 mesh vertices (a block and a part of one) and 5 cage vertices (an odd count): every
    // edge of the block layout.
    let (vertices, n) = (13, 5);
    let table: Vec<f32> = (0..vertices * n)
        .map(|k| ((k * 37) % 11) as f32 / 10.0)
        .collect();
    let binding = Binding::from_weights(n, table.clone()).unwrap();
    assert_eq!(binding.mesh_vertices(), vertices);
    assert_eq!(binding.weights(), table);
    assert_eq!(binding.row(12), table[12 * n..].to_vec());
    assert_eq!(binding.weight(9, 3), table[9 * n + 3]);
    let pose: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(i as f32, 1.0 - i as f32))
        .collect();
    let posed = binding.deform(&pose).unwrap();
    for (v, p) in posed.iter().enumerate() {
        let row = &table[v * n..(v + 1) * n];
        let sum: Vec2 = row.iter().zip(&pose).map(|(w, c)| *w * *c).sum();
        assert!(p.distance(sum) < 1e-5, "vertex {v}: {p} against {sum}");
        // Bit for bit the documented order (even and odd cage vertices summed apart, then
        // added), whichever vector width this processor's code path uses.
        let (mut even, mut odd) = (Vec2::ZERO, Vec2::ZERO);
        for (i, (w, c)) in row.iter().zip(&pose).enumerate() {
            if i % 2 == 0 {
                even += *w * *c;
            } else {
                odd += *w * *c;
            }
        }
        assert_eq!(*p, even + odd, "vertex {v}");
    }
}

#[test]
fn a_split_binding_deforms_each_part_as_a_binding_of_that_part_alone() {
    // Harmonic, mean value and Green bindings of the seed model, split at every row count from
    // 0 to all (across the eight-row blocks): each part's rows and deformation are exactly those
    // of a binding made of its points alone.
    let (cage, _, model) = humanoid_binding();
    let mut pose = rest_pose(&cage);
    for (i, p) in pose.iter_mut().enumerate() {
        *p += Vec2::new(0.3 * (i as f32).sin(), 0.2 * (i as f32 * 0.7).cos());
    }
    for method in [
        harmonic_cage::Method::Harmonic,
        harmonic_cage::Method::MeanValue,
        harmonic_cage::Method::Green,
    ] {
        let settings = harmonic_cage::BindSettings {
            method,
            resolution: Resolution::CellsOnLongerSide(64),
            ..Default::default()
        };
        let whole = harmonic_cage::bind(&cage, &model, &settings).unwrap();
        for at in 0..=model.len() {
            let mut head = whole.clone();
            let tail = head.split_off(at);
            assert_eq!(
                (head.mesh_vertices(), tail.mesh_vertices()),
                (at, model.len() - at)
            );
            let alone_head = harmonic_cage::bind(&cage, &model[..at], &settings).unwrap();
            let alone_tail = harmonic_cage::bind(&cage, &model[at..], &settings).unwrap();
            assert_eq!(
                head.weights(),
                alone_head.weights(),
                "{method:?} split at {at}"
            );
            assert_eq!(
                tail.weights(),
                alone_tail.weights(),
                "{method:?} split at {at}"
            );
            assert_eq!(head.is_green(), method == harmonic_cage::Method::Green);
            assert_eq!(
                head.deform(&pose).unwrap(),
                alone_head.deform(&pose).unwrap()
            );
            assert_eq!(
                tail.deform(&pose).unwrap(),
                alone_tail.deform(&pose).unwrap()
            );
        }
    }
}
