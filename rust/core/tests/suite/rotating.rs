//! The rotating supervisor (the rotating submanifold of the end of Sec. IV, rotating.rs): RK4
//! stays fourth order with theta_ref(t) taken at every stage's time, a reference that stands
//! still is the switching run itself, the halt lands on theta_1 + 2 pi n with theta following,
//! and the runs are bit-identical across threads and kernels.

use crate::common;

use std::f64::consts::TAU;
use std::sync::atomic::AtomicBool;

use passwmr_core::supervisor::Reference;
use passwmr_core::{Robot, RobotRun, Settings, SupervisorKind, run_robot};

fn rotating(dt: f64, t_end: f64) -> Settings {
    let mut settings = common::settings(SupervisorKind::Dwell, dt, t_end);
    settings.reference = Reference::Rotating;
    settings
}

/// fig5's robot (docs/presets.md) with the rotating preset's rate, one turn per second.
const FIG5: [(&str, f64); 15] = [
    ("x0", 1.0),
    ("y0", 0.5),
    ("theta0", -std::f64::consts::FRAC_PI_2),
    ("theta1", -std::f64::consts::FRAC_PI_2),
    ("theta2", std::f64::consts::FRAC_PI_2),
    ("d", 0.05),
    ("b", 220.0),
    ("k_v", 2.0e4),
    ("k_w", 100.0),
    ("b_w", 20.0),
    ("delta_o", 10.0),
    ("delta_m", 0.01),
    ("tau_d", 1.0),
    ("c_m", 0.01),
    ("omega_r", TAU),
];

fn run(robot: &Robot, settings: &Settings) -> RobotRun {
    run_robot(robot, settings, &AtomicBool::new(false)).unwrap()
}

#[test]
fn rk4_stays_fourth_order_with_the_turning_reference_taken_at_every_stage() {
    // a slow, soft robot that stays outside L for the whole second: theta_ref turns throughout
    let robot = |settings: &Settings| {
        common::robot(
            &[
                ("x0", -0.9),
                ("y0", 1.1),
                ("theta0", 0.4),
                ("w0", 0.8),
                ("d", 0.2),
                ("delta_o", 0.01),
                ("omega_r", -3.0),
            ],
            settings,
        )
    };
    let end = |dt: f64| {
        let settings = rotating(dt, 4.0);
        let out = run(&robot(&settings), &settings).outcome;
        assert_eq!(out.n_stop, 0);
        (out.state, out.energy_drift)
    };
    let drifts: Vec<f64> = [0.02, 0.01].iter().map(|&dt| end(dt).1).collect();
    // the balance with the turning reference's work in its rate falls as dt^4 too
    assert!(
        drifts[0] / drifts[1] > 10.0,
        "drifts {drifts:?} at dt 0.02, 0.01"
    );
    let end = |dt: f64| end(dt).0;
    let exact = end(1e-4);
    let errors: Vec<f64> = [0.04, 0.02, 0.01]
        .iter()
        .map(|&dt| (end(dt) - exact).norm())
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} (errors {errors:?})"
        );
    }
}

#[test]
fn rk4_stays_fourth_order_across_the_halt_split_at_its_instant() {
    // fig5's robot at omega_r = 6 rad/s halts at t = 2 pi / 6 * 6 = 2 pi s, inside a step of
    // every dt below (unsplit, that step made the error fall as dt^2: ratios 3.7-4.4)
    let mut rows = vec![("omega_r", 6.0)];
    rows.extend(FIG5);
    let t_end = 6.304; // just after the halt, a multiple of every dt
    let end = |dt: f64| {
        let settings = rotating(dt, t_end);
        let out = run(&common::robot(&rows, &settings), &settings).outcome;
        assert_eq!(out.n_stop, 1);
        assert!((out.t_stop - TAU).abs() < 1e-9, "t_stop {}", out.t_stop);
        (out.state, out.energy_drift)
    };
    let exact = end(1e-5).0;
    let runs: Vec<_> = [4e-3, 2e-3, 1e-3, 5e-4].iter().map(|&dt| end(dt)).collect();
    let errors: Vec<f64> = runs.iter().map(|r| (r.0 - exact).norm()).collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (10.0..24.0).contains(&ratio),
            "error ratio {ratio} (errors {errors:?})"
        );
    }
    let drifts: Vec<f64> = runs.iter().map(|r| r.1).collect();
    // the balance too (unsplit: 7.3e-6 at 1e-3, 6.2e-6 at 5e-4)
    assert!(drifts[2] / drifts[3] > 10.0, "drifts {drifts:?}");
}

#[test]
fn a_reference_that_stands_still_is_the_switching_run_bit_for_bit() {
    // starts in L heading theta_1 with sigma = 1: the halt is armed on theta_1 itself at t = 0,
    // and the dwell supervisor never switches there (condition 3) fails)
    // the first override of a column wins (common::robots): the start before fig5's
    let mut rows = vec![("x0", 0.05), ("y0", 0.03), ("theta0", -1.0), ("w0", 0.5)];
    rows.extend(FIG5);
    let mut rot = rotating(1e-3, 2.0);
    rot.record_every = Some(20);
    let mut dwell = rot.clone();
    dwell.reference = Reference::Switched;
    let (a, b) = (
        run(&common::robot(&rows, &rot), &rot),
        run(&common::robot(&rows, &dwell), &dwell),
    );
    assert_eq!(b.outcome.n_switch, 0);
    assert_eq!((a.outcome.n_stop, a.outcome.t_stop), (1, 0.0));
    assert_eq!(format!("{:?}", a.trajectory), format!("{:?}", b.trajectory));
    assert_eq!(a.outcome.state, b.outcome.state);
    assert!(a.switches.is_empty());
    // a reference that stands still does no work: the balance is the switching run's
    assert_eq!(a.outcome.energy_drift, b.outcome.energy_drift);
    assert!(a.outcome.energy_drift.is_finite());
}

#[test]
fn the_reference_halts_on_the_next_theta_1_and_theta_follows_it() {
    let settings = rotating(1e-3, 15.0);
    let robot = common::robot(&FIG5, &settings);
    let out = run(&robot, &settings).outcome;
    let theta_1 = robot.theta[0];
    let turns = (out.theta_ref - theta_1) / TAU;
    assert_eq!(out.n_stop, 1);
    assert!(
        (turns - turns.round()).abs() < 1e-12 && turns.round() >= 1.0,
        "{turns}"
    );
    // it halted after entering L, within the one turn the halt may take
    assert!(
        out.t_enter < out.t_stop && out.t_stop < out.t_enter + 1.0,
        "{out:?}"
    );
    assert!(
        (out.state[2] - out.theta_ref).abs() < 1e-6,
        "theta {}",
        out.state[2]
    );
    assert_eq!((out.n_switch, out.sigma), (0, 1));
    assert!(out.phi <= 100.0);
    // the balance holds with the reference's work in it, across the unsplit halting step too
    assert!(out.energy_drift < 1e-3, "drift {}", out.energy_drift);
    assert_eq!(out.status, passwmr_core::Status::Ok);
}

#[test]
fn a_rotating_batch_is_bit_identical_across_threads_and_kernels() {
    let mut settings = rotating(2e-3, 6.0);
    settings.record_every = Some(50);
    let mut stream = common::Stream(5);
    let rows: Vec<Vec<(&str, f64)>> = (0..37) // not a multiple of any pack width
        .map(|_| {
            let sign = if stream.next() < 0.5 { -1.0 } else { 1.0 };
            let mut row = vec![
                ("x0", stream.uniform(-1.0, 1.0)),
                ("y0", stream.uniform(-1.0, 1.0)),
                ("b", stream.uniform(150.0, 300.0)),
                ("omega_r", stream.uniform(2.0, 12.0) * sign),
            ];
            row.extend(FIG5); // after: the first override of a column wins
            row
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    let robots = common::robots(&refs, &settings).unwrap();
    let cancel = AtomicBool::new(false);
    let runs = passwmr_core::run_batch(&robots, &settings, Some(1), &cancel).unwrap();
    let halts: u64 = runs.iter().map(|r| r.outcome.n_stop).sum();
    assert!(halts >= 20, "the check needs lanes that halt: {halts}");
    common::assert_bit_identical_across_threads_and_kernels(&robots, &settings);
}

#[test]
fn the_rotating_supervisor_refuses_a_missing_or_zero_rate_by_name() {
    let settings = rotating(1e-3, 1.0);
    for bad in [f64::NAN, 0.0] {
        let err = common::robots(&[&[("omega_r", bad)]], &settings).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("omega_r[0] = "), "{text}");
        assert!(text.contains("rotating supervisor"), "{text}");
    }
    // the switching supervisors do not read it
    let dwell = common::settings(SupervisorKind::Dwell, 1e-3, 1.0);
    assert!(common::robots(&[&[("omega_r", f64::NAN)]], &dwell).is_ok());
}
