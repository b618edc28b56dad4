//! Proposition 1: with sigma held fixed, (v, w, theta - theta_sigma) -> 0 and (x, y) -> M_sigma.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{SupervisorKind, run_robot};

#[test]
fn fixed_sigma_converges_to_its_submanifold() {
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 80.0);
    let mut stream = common::Stream(7);
    for sigma0 in [1.0, 2.0] {
        for _ in 0..8 {
            let overrides = [
                ("x0", stream.uniform(-3.0, 3.0)),
                ("y0", stream.uniform(-3.0, 3.0)),
                ("theta0", stream.uniform(-3.0, 3.0)),
                ("v0", stream.uniform(-1.0, 1.0)),
                ("theta2", stream.uniform(0.2, 3.0)),
                ("d", stream.uniform(0.0, 0.5)),
                ("sigma0", sigma0),
                ("tau_d", 1e3), // a dwell longer than the run: sigma never changes
            ];
            let robot = common::robot(&overrides, &settings);
            let run = run_robot(&robot, &settings, &AtomicBool::new(false)).unwrap();
            let o = run.outcome;
            let theta_sigma = robot.theta_sigma(robot.sigma0);
            let dist = robot
                .potential
                .dist_to_submanifold(o.state[0], o.state[1], theta_sigma);
            assert_eq!(o.n_switch, 0);
            assert!(
                (o.state[2] - theta_sigma).abs() < 1e-6,
                "theta {:?}",
                o.state
            );
            assert!(
                o.state[3].abs() < 1e-6 && o.state[4].abs() < 1e-6,
                "{:?}",
                o.state
            );
            assert!(
                dist < 1e-4,
                "dist to M_sigma = {dist}, overrides {overrides:?}"
            );
        }
    }
}
