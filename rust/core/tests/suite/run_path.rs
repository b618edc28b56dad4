//! RK4's order and the energy identities (9)-(10) measured on the run path itself: `run_robot`
//! and the batch runner (the turned-heading RK4 step, the supervisor, the bookkeeping), not the
//! model functions stepped by hand (rk4_order.rs, energy.rs do that). Proposition 1 on the run
//! path is proposition1.rs.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Robot, RobotRun, Settings, SupervisorKind, run_batch, run_robot};

fn settings(dt: f64, t_end: f64) -> Settings {
    let mut s = common::settings(SupervisorKind::Dwell, dt, t_end);
    s.record_every = Some(1);
    s
}

const ROBOT: [(&str, f64); 14] = [
    ("x0", 1.2),
    ("y0", -0.7),
    ("theta0", 2.0),
    ("v0", 0.3),
    ("w0", -0.5),
    ("m", 1.3),
    ("inertia", 0.8),
    ("d", 0.3),
    ("b", 0.9),
    ("k_v", 1.7),
    ("b_w", 0.7),
    ("k_w", 4.0),
    ("theta2", 1.1),
    ("delta_o", 0.05),
];

fn run(robot: &Robot, settings: &Settings) -> RobotRun {
    run_robot(robot, settings, &AtomicBool::new(false)).unwrap()
}

#[test]
fn the_run_is_fourth_order_in_dt() {
    // sigma held (a dwell longer than the run), so the run is one smooth flow: successive
    // differences of the final state at dt, dt/2, dt/4, dt/8 fall 16-fold.
    let mut overrides = ROBOT.to_vec();
    overrides.push(("tau_d", 1e3));
    let finals: Vec<_> = [0.04, 0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| {
            let s = common::settings(SupervisorKind::Dwell, dt, 4.0);
            let r = common::robot(&overrides, &s);
            run(&r, &s).outcome.state
        })
        .collect();
    let diffs: Vec<f64> = finals.windows(2).map(|w| (w[0] - w[1]).norm()).collect();
    for pair in diffs.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (14.0..18.5).contains(&ratio),
            "ratio {ratio}, differences {diffs:?}"
        );
    }
    // and the batch runner (packs of lanes) takes the same steps
    let s = common::settings(SupervisorKind::Dwell, 0.01, 4.0);
    let r = common::robot(&overrides, &s);
    let batch = run_batch(&[r, r, r], &s, Some(1), &AtomicBool::new(false)).unwrap();
    assert_eq!(batch[2].outcome.state, finals[2]);
}

/// The integral of samples f_0..f_n spaced dt apart: Simpson's rule (3/8 rule on the last three
/// intervals when n is odd), fourth order like RK4.
fn integral(f: &[f64], dt: f64) -> f64 {
    let n = f.len() - 1;
    let simpson = |g: &[f64]| {
        let m = g.len() - 1;
        (g[0]
            + g[m]
            + (1..m)
                .map(|i| g[i] * if i % 2 == 1 { 4.0 } else { 2.0 })
                .sum::<f64>())
            * dt
            / 3.0
    };
    match n {
        0 => 0.0,
        1 => (f[0] + f[1]) * dt / 2.0,
        _ if n % 2 == 0 => simpson(f),
        3 => 3.0 * dt / 8.0 * (f[0] + 3.0 * f[1] + 3.0 * f[2] + f[3]),
        _ => simpson(&f[..n - 2]) + integral(&f[n - 3..], dt),
    }
}

#[test]
fn along_a_switching_run_v_energy_falls_by_the_damping_10_and_w_energy_by_its_own_9() {
    // (10): V_v = m v^2/2 + phi_v, dV_v/dt = -b v^2 whatever sigma does (decoupled law, d > 0);
    // (9): between switches E_w = I w^2/2 + k_w/2 (theta - theta_sigma)^2, dE_w/dt = -b_w w^2.
    let mut overrides = ROBOT.to_vec();
    overrides.push(("tau_d", 0.7));
    // on the grid: the check of (9) takes sigma as left at a step to hold over the next steps
    let mut s = settings(1e-3, 12.0);
    s.switching = passwmr_core::Switching::Grid;
    let r = common::robot(&overrides, &s);
    let out = run(&r, &s);
    assert!(
        out.switches.len() >= 5,
        "the run must switch: {}",
        out.switches.len()
    );
    let tr = &out.trajectory;
    let (m, b) = (r.plant.m, r.gains.b);
    let v_v: Vec<f64> = tr
        .iter()
        .map(|p| m * p.state[3].powi(2) / 2.0 + r.potential.phi_v(p.state[0], p.state[1]))
        .collect();
    let damping: Vec<f64> = tr.iter().map(|p| b * p.state[3].powi(2)).collect();
    let dissipated = integral(&damping, s.dt);
    let gap = v_v[v_v.len() - 1] - v_v[0] + dissipated;
    assert!(dissipated > 0.3, "{dissipated}");
    assert!(
        gap.abs() < 1e-8 * dissipated,
        "(10): gap {gap}, dissipated {dissipated}"
    );

    // (9), switch interval by switch interval: sigma as left at a step holds over the next.
    let mut bounds: Vec<usize> = vec![0];
    bounds.extend(out.switches.iter().map(|sw| sw.k as usize));
    bounds.push(tr.len() - 1);
    let (inertia, b_w, k_w) = (r.plant.inertia, r.gains.b_w, r.gains.k_w);
    let mut worst: f64 = 0.0;
    for w in bounds.windows(2) {
        let (start, end) = (w[0], w[1]);
        if end - start < 2 {
            continue;
        }
        let theta_sigma = r.theta_sigma(tr[start].sigma);
        let e_w = |p: &passwmr_core::Sample| {
            inertia * p.state[4].powi(2) / 2.0 + k_w / 2.0 * (p.state[2] - theta_sigma).powi(2)
        };
        let damping: Vec<f64> = tr[start..=end]
            .iter()
            .map(|p| b_w * p.state[4].powi(2))
            .collect();
        let lost = integral(&damping, s.dt);
        let gap = e_w(&tr[end]) - e_w(&tr[start]) + lost;
        worst = worst.max(gap.abs() / lost.max(1e-3));
    }
    assert!(worst < 1e-7, "(9): worst relative gap {worst}");
}

#[test]
fn a_robot_without_decoupling_breaks_10_on_the_run_path() {
    // The control's first term cancels the Coriolis coupling: without it (d > 0), V_v gains
    // energy from the heading loop and (10) fails by far more than the integration error.
    let mut overrides = ROBOT.to_vec();
    overrides.push(("tau_d", 0.7));
    let mut s = settings(1e-3, 12.0);
    s.decouple = false;
    let r = common::robot(&overrides, &s);
    let tr = run(&r, &s).trajectory;
    let v_v = |p: &passwmr_core::Sample| {
        r.plant.m * p.state[3].powi(2) / 2.0 + r.potential.phi_v(p.state[0], p.state[1])
    };
    let damping: Vec<f64> = tr.iter().map(|p| r.gains.b * p.state[3].powi(2)).collect();
    let gap = v_v(&tr[tr.len() - 1]) - v_v(&tr[0]) + integral(&damping, s.dt);
    assert!(gap.abs() > 1e-3, "gap {gap}");
}
