//! The energy balance on the run path (docs/semantics.md): kappa + phi_v + k_w/2 (theta -
//! theta_sigma)^2 plus the dissipation is constant between switches, so its drift is RK4's error.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Status, SupervisorKind, run_robot};

fn fig4(dt: f64, t_end: f64) -> passwmr_core::Outcome {
    let settings = common::settings(SupervisorKind::Dwell, dt, t_end);
    let robot = common::robot(&common::FIG4, &settings);
    run_robot(&robot, &settings, &AtomicBool::new(false))
        .unwrap()
        .outcome
}

#[test]
fn the_drift_is_rk4s_error_falling_as_dt_to_the_fourth() {
    let drift: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&dt| fig4(dt, 2.0).energy_drift)
        .collect();
    for pair in drift.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((12.0..20.0).contains(&ratio), "{drift:?}");
    }
}

#[test]
fn a_coarse_step_is_flagged_where_it_breaks_the_balance_and_a_fine_one_is_not() {
    let fine = fig4(1e-3, 25.0);
    assert_eq!(fine.status, Status::Ok);
    assert!(fine.t_inaccurate.is_nan() && fine.energy_drift < 1e-4);
    let coarse = fig4(0.019, 25.0);
    assert_eq!(coarse.status, Status::Inaccurate);
    assert!(coarse.energy_drift > 1.0 && coarse.t_inaccurate > 0.0);
    assert_ne!(
        coarse.n_switch, fine.n_switch,
        "the flagged run's count is wrong"
    );
}
