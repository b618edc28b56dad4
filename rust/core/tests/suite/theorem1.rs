//! Theorem 1's claims recomputed from what a run logs, not read from the flags it reports.
//!
//! Each robot is run on the run path (`run_robot`) with its trajectory recorded at every step, so
//! that every logged switch can be checked against the state of its step: the logged `x, y` are
//! the trajectory's, `kappa_v = m v^2/2` from the trajectory's `v`, `phi`, `dist` and `ratio`
//! recomputed from `x, y` with the paper's formulas, and the premise (conditions 1) and 2)) from
//! those against `2 b^2 c_m^2 delta_o^2 / m` and `delta_m`. The summary's `phi_decreasing`,
//! `premise_all`, `n_switch_inside`, `ratio_min`, `t_last_switch` and `t_enter` are then recomputed
//! from the log and the trajectory and compared with what the run reported; and, for the robots
//! Theorem 1 applies to, its claims asserted: phi_v strictly decreasing from switch to switch
//! outside L, every switch with its premise, the robot in L at the end with at most one switch
//! inside it and theta -> theta_1.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::bounds::cm_bound;
use passwmr_core::{Robot, RobotRun, Settings, SupervisorKind, run_robot};

/// Random robots with well-separated submanifolds (psi_o >= 0.6), masses on both sides of 2 (so
/// that m v^2/2 and v^2 differ either way) and d > 0 for most.
fn random_robots(n: usize, seed: u64, settings: &Settings) -> Vec<Robot> {
    let mut stream = common::Stream(seed);
    let rows: Vec<Vec<(&str, f64)>> = (0..n)
        .map(|_| {
            let radius = stream.uniform(0.5, 2.5);
            let bearing = stream.uniform(-3.1, 3.1);
            vec![
                ("x0", radius * bearing.cos()),
                ("y0", radius * bearing.sin()),
                ("theta0", stream.uniform(-3.1, 3.1)),
                ("v0", stream.uniform(-0.5, 0.5)),
                ("w0", stream.uniform(-1.0, 1.0)),
                ("sigma0", if stream.next() < 0.5 { 1.0 } else { 2.0 }),
                ("m", stream.uniform(0.5, 4.0)),
                ("inertia", stream.uniform(0.5, 2.0)),
                ("d", stream.uniform(0.0, 0.3)),
                ("b", stream.uniform(1.0, 3.0)),
                ("k_v", stream.uniform(0.5, 3.0)),
                ("b_w", stream.uniform(1.0, 3.0)),
                ("k_w", stream.uniform(2.0, 6.0)),
                ("theta1", stream.uniform(-0.3, 0.3)),
                ("theta2", stream.uniform(1.0, 1.8)),
                ("delta_o", stream.uniform(0.1, 0.3)),
                ("delta_m", stream.uniform(0.005, 0.01)),
                ("tau_d", stream.uniform(0.0, 1.0)),
                ("x_d", stream.uniform(-0.5, 0.5)),
                ("y_d", stream.uniform(-0.5, 0.5)),
            ]
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    common::robots(&refs, settings).unwrap()
}

fn run(robot: &Robot, settings: &Settings) -> RobotRun {
    let mut settings = settings.clone();
    settings.record_every = Some(1);
    settings.log_switches = 100_000;
    // the log is recomputed from the trajectory at the switch's step: the grid's switches
    // (the events module checks the located ones)
    settings.switching = passwmr_core::Switching::Grid;
    run_robot(robot, &settings, &AtomicBool::new(false)).unwrap()
}

/// The paper's quantities of the quadratic potential, written out here.
fn phi_v(r: &Robot, x: f64, y: f64) -> f64 {
    let (ex, ey) = (x - r.potential.x_d, y - r.potential.y_d);
    r.potential.k_v / 2.0 * (ex * ex + ey * ey)
}

/// dist((x, y), M_sigma): M_sigma is the line through (x_d, y_d) with normal (cos, sin) theta_sigma.
fn dist(r: &Robot, x: f64, y: f64, sigma: u8) -> f64 {
    let theta = r.theta[usize::from(sigma - 1)];
    ((x - r.potential.x_d) * theta.cos() + (y - r.potential.y_d) * theta.sin()).abs()
}

/// Condition 1)'s threshold, 2 b^2 c_m^2 delta_o^2 / m.
fn kappa_max(r: &Robot) -> f64 {
    2.0 * r.gains.b.powi(2) * r.c_m.powi(2) * r.delta_o.powi(2) / r.plant.m
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

/// What the log and the trajectory say, recomputed; asserts that every logged number is what the
/// state of its step gives, and returns (premise at every switch, phi strictly decreasing at the
/// switches outside L, number of switches inside L, smallest ratio outside L, t_enter).
struct Recomputed {
    premises: Vec<bool>,
    phi_decreasing: bool,
    inside: u64,
    ratio_min: f64,
    t_enter: f64,
}

fn recompute(i: usize, r: &Robot, run: &RobotRun, dt: f64) -> Recomputed {
    let level = r.delta_o * r.delta_o;
    let tr = &run.trajectory;
    let mut sigma = r.sigma0;
    let (mut last_outside, mut phi_decreasing, mut inside) = (f64::INFINITY, true, 0);
    let mut ratio_min = f64::INFINITY;
    let mut premises = Vec::new();
    assert_eq!(run.switches.len() as u64, run.outcome.n_switch, "robot {i}");
    for (j, s) in run.switches.iter().enumerate() {
        let sample = &tr[s.k as usize];
        assert_eq!(sample.k, s.k, "robot {i}");
        assert_eq!(s.i, j as u64 + 1, "robot {i}: ordinals");
        assert_eq!(s.t, s.k as f64 * dt, "robot {i}: t = k dt");
        assert_eq!((s.x, s.y), (sample.state[0], sample.state[1]), "robot {i}");
        assert_eq!(s.sigma, 3 - sigma, "robot {i}: a switch flips sigma");
        assert_eq!(
            sample.sigma, s.sigma,
            "robot {i}: the trajectory shows the new sigma"
        );
        let kappa_v = r.plant.m * sample.state[3].powi(2) / 2.0;
        let phi = phi_v(r, s.x, s.y);
        let d_old = dist(r, s.x, s.y, sigma);
        let d_new = dist(r, s.x, s.y, s.sigma);
        assert!(
            close(s.kappa_v, kappa_v, 1e-12),
            "robot {i} switch {j}: {s:?}, m v^2/2 = {kappa_v}"
        );
        assert!(
            close(s.phi, phi, 1e-12),
            "robot {i} switch {j}: {s:?}, phi = {phi}"
        );
        assert!(
            close(s.dist, d_old, 1e-9) || (s.dist - d_old).abs() < 1e-15,
            "robot {i}: {s:?}"
        );
        let ratio = d_new / phi.sqrt();
        assert!(
            close(s.ratio, ratio, 1e-9),
            "robot {i} switch {j}: {s:?}, (13) ratio = {ratio}"
        );
        let premise = kappa_v <= kappa_max(r) && d_old <= r.delta_m;
        assert_eq!(s.premise, premise, "robot {i} switch {j}: {s:?}");
        premises.push(premise);
        if phi <= level {
            inside += 1;
        } else {
            phi_decreasing &= phi < last_outside;
            last_outside = phi;
            ratio_min = ratio_min.min(ratio);
        }
        sigma = s.sigma;
    }
    // t_enter: the first state of the final unbroken run of states in L.
    let mut t_enter = f64::NAN;
    for sample in tr.iter().rev() {
        if phi_v(r, sample.state[0], sample.state[1]) > level {
            break;
        }
        t_enter = sample.k as f64 * dt;
    }
    Recomputed {
        premises,
        phi_decreasing,
        inside,
        ratio_min: if ratio_min.is_finite() {
            ratio_min
        } else {
            f64::NAN
        },
        t_enter,
    }
}

/// The summary is what the log and the trajectory say.
fn assert_summary_is_the_log(i: usize, r: &Robot, run: &RobotRun, got: &Recomputed) {
    let o = &run.outcome;
    assert_eq!(o.premise_all, got.premises.iter().all(|&p| p), "robot {i}");
    assert_eq!(
        o.phi_decreasing, got.phi_decreasing,
        "robot {i}: {:?}",
        run.switches
    );
    assert_eq!(o.n_switch_inside, got.inside, "robot {i}");
    assert!(
        close(o.ratio_min, got.ratio_min, 1e-12)
            || (o.ratio_min.is_nan() && got.ratio_min.is_nan()),
        "robot {i}: ratio_min {} against {}",
        o.ratio_min,
        got.ratio_min
    );
    assert!(
        o.t_enter == got.t_enter || (o.t_enter.is_nan() && got.t_enter.is_nan()),
        "robot {i}: t_enter {} against the trajectory's {}",
        o.t_enter,
        got.t_enter
    );
    let last = run.switches.last().map_or(f64::NAN, |s| s.t);
    assert!(o.t_last_switch == last || (last.is_nan() && o.t_last_switch.is_nan()));
    assert!(
        close(o.kappa_max, kappa_max(r), 1e-14),
        "robot {i}: kappa_max {}",
        o.kappa_max
    );
    let final_state = run.trajectory.last().unwrap();
    assert_eq!(final_state.state, o.state, "robot {i}");
}

#[test]
fn theorem_1_holds_robot_by_robot_recomputed_from_the_log_and_the_trajectory() {
    let settings = common::settings(SupervisorKind::Theorem, 2e-3, 90.0);
    let robots = random_robots(24, 19, &settings);
    let (mut outside, mut entered_after_switching, mut settled) = (0, 0, 0);
    for (i, r) in robots.iter().enumerate() {
        // Theorem 1's hypothesis: c_m > 0 is the bound (15) (so (13) holds), the law decoupled.
        let bound = cm_bound(
            r.potential.k_v,
            r.theta[0],
            r.theta[1],
            r.delta_o,
            r.delta_m,
        );
        assert!(
            bound > 0.0 && r.c_m == bound,
            "robot {i}: c_m {} bound {bound}",
            r.c_m
        );
        let run = run(r, &settings);
        let got = recompute(i, r, &run, settings.dt);
        assert_summary_is_the_log(i, r, &run, &got);
        let o = &run.outcome;
        // The claims: each switch had its premise; phi_v fell from switch to switch outside L;
        // the robot is in L for good at the end, with at most one switch inside it, and its
        // heading converged to theta_1.
        assert!(
            got.premises.iter().all(|&p| p),
            "robot {i}: {:?}",
            run.switches
        );
        assert!(got.phi_decreasing, "robot {i}: {:?}", run.switches);
        assert!(got.inside <= 1, "robot {i}");
        assert!(got.t_enter.is_finite(), "robot {i} never entered L: {o:?}");
        assert!(
            run.switches.iter().filter(|s| s.t >= got.t_enter).count() <= 1,
            "robot {i}: more than one switch after entering L"
        );
        // theta -> theta_1: where sigma is still 2 at t_end, the switch inside L is yet to come
        assert!(o.sigma == 1 || got.inside == 0, "robot {i}: {o:?}");
        assert!(
            (o.state[2] - r.theta_sigma(o.sigma)).abs() < 2e-2,
            "robot {i}: {o:?}"
        );
        settled += u64::from(o.sigma == 1 && (o.state[2] - r.theta[0]).abs() < 1e-9);
        // (13) at the switches outside L, with c_m from (15).
        assert!(
            got.ratio_min.is_nan() || got.ratio_min >= r.c_m,
            "robot {i}"
        );
        outside += run.switches.len() as u64 - got.inside;
        entered_after_switching += u64::from(o.n_switch > 0 && got.t_enter > 0.0);
    }
    // The check is not vacuous: the robots switch outside L, and most enter L by switching.
    assert!(outside >= 30, "{outside} switches outside L");
    assert!(entered_after_switching >= 16, "{entered_after_switching}");
    assert!(
        settled >= 20,
        "{settled} robots with theta = theta_1 at t_end"
    );
}

#[test]
fn the_reported_flags_are_the_logs_where_they_can_be_false() {
    // Under the dwell supervisor with short dwells the premise fails and phi_v rises between
    // some switches: the flags must then say so, as recomputed from the log.
    let settings = common::settings(SupervisorKind::Dwell, 2e-3, 12.0);
    let mut robots = random_robots(24, 23, &settings);
    for r in &mut robots {
        r.tau_d = 0.1 + r.tau_d * 0.3;
    }
    let (mut not_decreasing, mut no_premise) = (0, 0);
    for (i, r) in robots.iter().enumerate() {
        let run = run(r, &settings);
        let got = recompute(i, r, &run, settings.dt);
        assert_summary_is_the_log(i, r, &run, &got);
        not_decreasing += u64::from(!got.phi_decreasing);
        no_premise += u64::from(!got.premises.iter().all(|&p| p));
        // The dwell: a switch comes at the first step >= k_last + n_d (and > k_last) where
        // condition 3) holds, and none after the last.
        let n_d = (r.tau_d / settings.dt).round() as u64;
        let needed = |k: u64, sigma: u8| {
            let p = &run.trajectory[k as usize].state;
            phi_v(r, p[0], p[1]) > r.delta_o * r.delta_o || sigma != 1
        };
        let (mut k_last, mut sigma) = (0, r.sigma0);
        let n_steps = run.trajectory.len() as u64 - 1;
        for s in &run.switches {
            let first = (k_last + n_d).max(k_last + 1);
            let expected = (first..=n_steps).find(|&k| needed(k, sigma));
            assert_eq!(Some(s.k), expected, "robot {i}: {s:?}");
            (k_last, sigma) = (s.k, s.sigma);
        }
        let first = (k_last + n_d).max(k_last + 1);
        assert!((first..=n_steps).all(|k| !needed(k, sigma)), "robot {i}");
    }
    assert!(
        not_decreasing >= 3,
        "{not_decreasing} robots with phi_v rising at a switch"
    );
    assert!(
        no_premise >= 3,
        "{no_premise} robots switching without the premise"
    );
}
