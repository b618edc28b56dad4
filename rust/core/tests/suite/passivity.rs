//! The passivity (3) of the open-loop plant: kappa(t) - kappa(0) = integral of u^T nu, for any
//! input, with or without the centre-of-mass offset d.

use nalgebra::{SVector, Vector2};
use passwmr_core::integrator::rk4_step;
use passwmr_core::model::{Plant, State};

/// (state, time, supplied energy) integrated together.
type Augmented = SVector<f64, 7>;

fn input(t: f64) -> Vector2<f64> {
    Vector2::new((1.3 * t).sin() + 0.2, 0.7 * (2.1 * t).cos() - 0.1 * t)
}

#[test]
fn kinetic_energy_changes_by_the_supplied_energy() {
    for d in [0.0, 0.25, 0.8] {
        let plant = Plant {
            m: 1.7,
            inertia: 0.6 + 1.7 * d * d,
            d,
        };
        let field = |a: &Augmented| {
            let s = State::from_column_slice(&a.as_slice()[..5]);
            let u = input(a[5]);
            let ds = plant.derivative(&s, u);
            let supply = u[0] * s[3] + u[1] * s[4]; // u^T nu
            Augmented::from([ds[0], ds[1], ds[2], ds[3], ds[4], 1.0, supply])
        };
        let start = Augmented::from([0.3, -0.2, 0.5, 0.4, -1.1, 0.0, 0.0]);
        let end = (0..8000).fold(start, |a, _| rk4_step(field, &a, 1e-3));
        let kappa = |a: &Augmented| plant.kappa(&State::from_column_slice(&a.as_slice()[..5]));
        let gap = kappa(&end) - kappa(&start) - end[6];
        assert!(
            gap.abs() < 1e-9,
            "d = {d}: kappa change minus supply = {gap}"
        );
        assert!(end[6].abs() > 0.1, "the test input must supply energy");
    }
}

#[test]
fn the_coupling_alone_conserves_energy() {
    // (4)-(5): with u = 0 the Coriolis terms only shuffle energy between v and w.
    let plant = Plant {
        m: 2.0,
        inertia: 1.5,
        d: 0.6,
    };
    let start = State::from([0.0, 0.0, 0.0, 0.8, 1.4]);
    let end = (0..10000).fold(start, |s, _| {
        rk4_step(|z: &State| plant.derivative(z, Vector2::zeros()), &s, 1e-3)
    });
    assert!((plant.kappa(&end) - plant.kappa(&start)).abs() < 1e-10);
    assert!(
        (end[3] - start[3]).abs() > 1e-2,
        "energy must move between v and w"
    );
}
