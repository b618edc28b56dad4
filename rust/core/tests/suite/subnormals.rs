//! Settling robots reach the subnormal range; runs flush it to zero (docs/semantics.md), the
//! same way in every kernel, pack width and thread count.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Kernel, Robot, Settings, SupervisorKind, run_batch_with, run_robot};

/// Stiff, well-damped robots over a long horizon: their state decays below 1e-308 long before
/// the end (the default sweep's robots at rest).
fn settling(n: usize, settings: &Settings) -> Vec<Robot> {
    let overrides: Vec<[(&str, f64); 9]> = (0..n)
        .map(|i| {
            let f = i as f64 / n as f64;
            [
                ("x0", 0.3 + f),
                ("y0", -0.2 + 0.5 * f),
                ("k_v", 2.0e4),
                ("b", 300.0 + 100.0 * f),
                ("k_w", 400.0),
                ("b_w", 40.0),
                ("delta_o", 10.0),
                ("delta_m", 0.005),
                ("tau_d", 0.5),
            ]
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = overrides.iter().map(|o| o.as_slice()).collect();
    common::robots(&refs, settings).unwrap()
}

#[test]
fn settled_states_hold_no_subnormal_and_agree_across_kernels_and_threads() {
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 60.0);
    let robots = settling(37, &settings);
    let cancel = AtomicBool::new(false);
    let alone: Vec<_> = robots
        .iter()
        .map(|r| run_robot(r, &settings, &cancel).unwrap())
        .collect();
    let mut zeros = 0;
    for run in &alone {
        for c in run.outcome.state.iter() {
            assert!(!c.is_subnormal(), "a subnormal survived: {c:e}");
            zeros += usize::from(*c == 0.0);
        }
    }
    // the run really reached the range the flush acts on
    assert!(
        zeros > 0,
        "no component decayed to zero: the test no longer tests the flush"
    );
    // on its way to zero a decaying state spends ~500 steps in the subnormal range unless it is
    // flushed: every recorded state of a few robots, step by step
    let recorded = passwmr_core::Settings {
        record_every: Some(1),
        ..settings.clone()
    };
    for robot in robots.iter().step_by(9) {
        let run = run_robot(robot, &recorded, &cancel).unwrap();
        let subnormal = run
            .trajectory
            .iter()
            .flat_map(|s| s.state.iter().chain([&s.phi, &s.kappa_v]))
            .filter(|c| c.is_subnormal())
            .count();
        assert_eq!(subnormal, 0);
    }
    for kernel in Kernel::available() {
        for threads in [Some(1), Some(2), Some(7)] {
            let runs = run_batch_with(kernel, &robots, &settings, threads, &cancel).unwrap();
            assert_eq!(
                format!("{runs:?}"),
                format!("{alone:?}"),
                "{kernel:?}, {threads:?}"
            );
        }
    }
}

#[test]
fn far_more_threads_than_work_give_the_same_results_at_once() {
    let settings = common::settings(SupervisorKind::Theorem, 1e-3, 0.5);
    let robots = settling(50, &settings);
    let cancel = AtomicBool::new(false);
    let kernel = Kernel::detect();
    let start = std::time::Instant::now();
    let many = run_batch_with(kernel, &robots, &settings, Some(10_000), &cancel).unwrap();
    // 10,000 OS threads took over a minute; capped at the work it is two. Generous for load.
    assert!(
        start.elapsed().as_secs_f64() < 20.0,
        "{:?}",
        start.elapsed()
    );
    let one = run_batch_with(kernel, &robots, &settings, Some(1), &cancel).unwrap();
    assert_eq!(format!("{many:?}"), format!("{one:?}"));
}
