//! The energy decrease (10): under the decoupled law dV_v/dt = -b v^2 with
//! V_v = kappa_v + phi_v, whatever d, theta and sigma do.

use crate::common;

use nalgebra::SVector;
use passwmr_core::SupervisorKind;
use passwmr_core::integrator::rk4_step;
use passwmr_core::model::State;

type Augmented = SVector<f64, 6>; // (state, integral of b v^2)

fn dissipation_gap(decouple: bool) -> (f64, f64) {
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 10.0);
    let robot = common::robot(
        &[
            ("x0", 1.5),
            ("y0", 0.8),
            ("theta0", -0.4),
            ("v0", 0.5),
            ("w0", 2.0),
            ("d", 0.4),
            ("b", 0.7),
            ("k_v", 2.0),
            ("k_w", 3.0),
            ("b_w", 0.5),
        ],
        &settings,
    );
    let law = robot.control_law(decouple);
    let b = robot.gains.b;
    let theta_sigma = robot.theta_sigma(2);
    let field = |a: &Augmented| {
        let s = State::from_column_slice(&a.as_slice()[..5]);
        let ds = law.closed_loop(&s, theta_sigma);
        Augmented::from([ds[0], ds[1], ds[2], ds[3], ds[4], b * s[3] * s[3]])
    };
    let v_v = |a: &Augmented| robot.plant.kappa_v(a[3]) + robot.potential.phi_v(a[0], a[1]);
    let mut a = Augmented::from([1.5, 0.8, -0.4, 0.5, 2.0, 0.0]);
    let start = v_v(&a);
    let mut worst: f64 = 0.0;
    for _ in 0..10000 {
        a = rk4_step(field, &a, 1e-3);
        worst = worst.max((v_v(&a) - start + a[5]).abs());
    }
    (worst, a[5])
}

#[test]
fn decoupled_v_energy_falls_by_the_damping() {
    let (gap, dissipated) = dissipation_gap(true);
    assert!(gap < 1e-9, "V_v(t) - V_v(0) + int b v^2 = {gap}");
    assert!(dissipated > 0.1);
}

#[test]
fn without_decoupling_the_heading_spring_feeds_the_v_energy() {
    // The last paragraph of Sec. III: with d > 0 and no decoupling, (10) no longer holds.
    let (gap, _) = dissipation_gap(false);
    assert!(
        gap > 1e-3,
        "coupling should move energy into V_v, gap = {gap}"
    );
}
