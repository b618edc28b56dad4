//! The robustness options: off means bit-identical to a plain run, lanes stay independent
//! whatever options their pack mates use, and each option does what it says.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{
    Controller, Kernel, RobotRun, Settings, SupervisorKind, run_batch_with, run_robot,
};

fn bits(runs: &[RobotRun]) -> String {
    format!("{runs:?}")
}

fn run(rows: &[&[(&str, f64)]], settings: &Settings) -> Vec<RobotRun> {
    let robots = common::robots(rows, settings).unwrap();
    let cancel = AtomicBool::new(false);
    robots
        .iter()
        .map(|r| run_robot(r, settings, &cancel).unwrap())
        .collect()
}

const START: [(&str, f64); 6] = [
    ("x0", 1.3),
    ("y0", -0.8),
    ("theta0", 2.0),
    ("d", 0.2),
    ("tau_d", 0.4),
    ("b", 2.0),
];

fn with(extra: &[(&'static str, f64)]) -> Vec<(&'static str, f64)> {
    START.iter().copied().chain(extra.iter().copied()).collect()
}

#[test]
fn options_at_their_off_values_change_nothing() {
    let settings = common::settings(SupervisorKind::Theorem, 2e-3, 15.0);
    let plain = run(&[&START], &settings);
    let off = with(&[
        ("noise_seed", 99.0),
        ("t_c", 0.0),
        ("tau_max", f64::INFINITY),
        ("m_hat", 1.0),
        ("d_hat", 0.2),
    ]);
    assert_eq!(bits(&run(&[&off], &settings)), bits(&plain));
    // (6) never uses the inertia: its estimate cannot matter to the switching law.
    let inertia_hat = with(&[("inertia_hat", 7.0)]);
    assert_eq!(bits(&run(&[&inertia_hat], &settings)), bits(&plain));
    assert!(plain[0].outcome.n_switch > 0 && plain[0].outcome.effort > 0.0);
}

#[test]
fn a_robot_ignores_the_options_of_its_pack_mates() {
    let mut settings = common::settings(SupervisorKind::Dwell, 2e-3, 8.0);
    settings.record_every = Some(250);
    let rows: Vec<Vec<(&str, f64)>> = vec![
        with(&[]),
        with(&[
            ("noise_x", 0.01),
            ("noise_theta", 0.02),
            ("noise_seed", 3.0),
        ]),
        with(&[("t_c", 0.02)]),
        with(&[("tau_max", 0.05)]),
        with(&[("m_hat", 1.3), ("d_hat", 0.1)]),
        with(&[("x0", -0.4)]),
    ];
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    let alone = run(&refs, &settings);
    let robots = common::robots(&refs, &settings).unwrap();
    let cancel = AtomicBool::new(false);
    for kernel in Kernel::available() {
        let packed = run_batch_with(kernel, &robots, &settings, Some(1), &cancel).unwrap();
        assert_eq!(bits(&packed), bits(&alone), "kernel {}", kernel.name());
    }
    // and each option did change its robot's run
    for (i, run) in alone.iter().enumerate().skip(1).take(4) {
        assert_ne!(run.outcome.state, alone[0].outcome.state, "robot {i}");
    }
}

#[test]
fn noise_is_reproducible_from_its_seed() {
    let settings = common::settings(SupervisorKind::Theorem, 2e-3, 10.0);
    let noisy = |seed: f64| with(&[("noise_x", 0.002), ("noise_v", 0.01), ("noise_seed", seed)]);
    let a = run(&[&noisy(5.0)], &settings);
    assert_eq!(bits(&a), bits(&run(&[&noisy(5.0)], &settings)));
    assert_ne!(
        a[0].outcome.state,
        run(&[&noisy(6.0)], &settings)[0].outcome.state
    );
}

#[test]
fn a_tight_torque_limit_costs_effort_and_slows_the_robot() {
    let settings = common::settings(SupervisorKind::Dwell, 2e-3, 5.0);
    let free = run(&[&START], &settings)[0].outcome;
    let held = run(&[&with(&[("tau_max", 0.01)])], &settings)[0].outcome;
    // |u_v| <= 2 tau_max / r = 0.2 and |u_w| <= 2 c tau_max / r = 0.04: effort <= 0.04 t_end
    assert!(
        held.effort <= (0.2f64.powi(2) + 0.04f64.powi(2)) * 5.0 + 1e-12,
        "{}",
        held.effort
    );
    assert!(held.effort < free.effort);
}

#[test]
fn sampled_control_converges_to_continuous_control_at_first_order() {
    // No switching (sigma = 1 inside a wide level set), so only the hold differs.
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 3.0);
    let smooth = [
        ("x0", 0.6),
        ("y0", -0.4),
        ("theta0", 1.0),
        ("v0", 0.4),
        ("w0", 0.7),
        ("delta_o", 3.0),
    ];
    let final_state = |t_c: f64| {
        let mut row = smooth.to_vec();
        row.push(("t_c", t_c));
        run(&[&row], &settings)[0].outcome.state
    };
    let exact = final_state(0.0);
    let errors: Vec<f64> = [0.016, 0.008, 0.004]
        .iter()
        .map(|&t| (final_state(t) - exact).norm())
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (1.7..2.3).contains(&ratio),
            "ratio {ratio}, errors {errors:?}"
        );
    }
}

#[test]
fn the_polar_baseline_stabilizes_the_posture_without_switching() {
    let mut settings = common::settings(SupervisorKind::Theorem, 1e-3, 40.0);
    settings.controller = Controller::Polar;
    let mut stream = common::Stream(3);
    for _ in 0..6 {
        let row = [
            ("x0", stream.uniform(-2.0, 2.0)),
            ("y0", stream.uniform(-2.0, 2.0)),
            ("theta0", stream.uniform(-3.0, 3.0)),
            ("d", stream.uniform(0.0, 0.3)),
            ("theta1", stream.uniform(-1.0, 1.0)),
            ("theta2", 0.0), // the bound (15) is negative: only the switching law would need c_m
        ];
        let o = run(&[&row], &settings)[0].outcome;
        let theta1 = row[4].1;
        assert_eq!(o.n_switch, 0);
        assert!(
            o.state[0].hypot(o.state[1]) < 1e-3,
            "{row:?}: {:?}",
            o.state
        );
        // the polar law wraps its angles: the heading converges to theta1 modulo 2 pi
        let heading_error = (o.state[2] - theta1)
            .sin()
            .atan2((o.state[2] - theta1).cos());
        assert!(heading_error.abs() < 1e-3, "{row:?}: {:?}", o.state);
        assert!(o.t_enter.is_finite());
    }
}
