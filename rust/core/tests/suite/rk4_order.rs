//! RK4 is fourth order: halving dt divides the global error by about 16.

use crate::common;

use passwmr_core::SupervisorKind;
use passwmr_core::control::ClosedLoop;
use passwmr_core::integrator::rk4_step;
use passwmr_core::model::State;

/// The closed loop with sigma held, from t = 0 to `t_end` with step `dt`.
fn solve(dt: f64, t_end: f64, decouple: bool) -> State {
    let settings = common::settings(SupervisorKind::Dwell, dt, t_end);
    let robot = common::robot(
        &[
            ("x0", 1.2),
            ("y0", -0.7),
            ("theta0", 2.0),
            ("v0", 0.3),
            ("w0", -0.5),
            ("d", 0.3),
        ],
        &settings,
    );
    let law = robot.control_law(decouple);
    let theta_sigma = robot.theta_sigma(2);
    let n = (t_end / dt).round() as usize;
    (0..n).fold(robot.initial, |s, _| {
        rk4_step(
            ClosedLoop {
                law: &law,
                theta_sigma,
            },
            &s,
            dt,
        )
    })
}

#[test]
fn global_error_falls_sixteen_fold_per_halving() {
    for decouple in [true, false] {
        let exact = solve(1e-4, 4.0, decouple);
        let errors: Vec<f64> = [0.04, 0.02, 0.01]
            .iter()
            .map(|&dt| (solve(dt, 4.0, decouple) - exact).norm())
            .collect();
        for pair in errors.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!(
                (13.0..19.0).contains(&ratio),
                "decouple={decouple}: error ratio {ratio} (errors {errors:?})"
            );
        }
    }
}
