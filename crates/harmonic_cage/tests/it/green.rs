//! Green coordinates: they reproduce the rest pose, and follow similarities exactly.

use crate::common;

use glam::{DMat2, DVec2};
use harmonic_cage::GreenCoordinates;

#[test]
fn rest_pose_reproduces_every_point_and_phi_sums_to_one() {
    for cage in common::test_cages() {
        let green = GreenCoordinates::new(cage.clone());
        let diagonal = cage.diagonal();
        for p in common::sample_points(&cage, 500, 0.0)
            .into_iter()
            .filter(|p| cage.closest_boundary_point(*p).distance > 1e-3 * diagonal)
        {
            let w = green.evaluate(p);
            assert!(
                (w.phi.iter().sum::<f64>() - 1.0).abs() < 1e-9,
                "{p}: {}",
                w.phi.iter().sum::<f64>()
            );
            assert!(
                green.deform(&w, cage.vertices()).distance(p) < 1e-9 * diagonal,
                "{p}"
            );
        }
    }
}

#[test]
fn rotated_and_scaled_cage_moves_points_by_that_similarity() {
    for cage in [common::star(), common::humanoid(), common::u_shape()] {
        let green = GreenCoordinates::new(cage.clone());
        let similarity = DMat2::from_angle(0.7) * 1.8;
        let shift = DVec2::new(3.0, -2.0);
        let pose: Vec<DVec2> = cage
            .vertices()
            .iter()
            .map(|v| similarity * *v + shift)
            .collect();
        let diagonal = cage.diagonal();
        for p in common::sample_points(&cage, 500, 0.0)
            .into_iter()
            .filter(|p| cage.closest_boundary_point(*p).distance > 1e-3 * diagonal)
        {
            let moved = green.deform(&green.evaluate(p), &pose);
            assert!(
                moved.distance(similarity * p + shift) < 1e-9 * diagonal,
                "{p}"
            );
        }
    }
}

#[test]
fn clockwise_cages_work_too() {
    let ccw = common::star();
    let cw = harmonic_cage::Cage::new(ccw.vertices().iter().rev().copied()).unwrap();
    let green = GreenCoordinates::new(cw.clone());
    let p = DVec2::new(0.3, -0.2);
    assert!(green.deform(&green.evaluate(p), cw.vertices()).distance(p) < 1e-9);
}
