//! Switches located inside the step (docs/semantics.md, "Switching instants"): a robot's located
//! instants are the same bits alone, in any pack and under any kernel, they converge with dt at
//! RK4's order, and switching on the grid is still the sampled-data supervisor.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Kernel, SupervisorKind, Switching, run_batch_with, run_robot};

#[test]
fn located_switches_do_not_depend_on_pack_mates_threads_or_kernel() {
    for supervisor in [
        SupervisorKind::Theorem,
        SupervisorKind::Dwell,
        SupervisorKind::Strict,
    ] {
        let mut settings = common::settings(supervisor, 2e-3, 12.0);
        settings.record_every = Some(100);
        let robots = common::random_robots(37, &settings, 11); // not a multiple of any pack width
        let cancel = AtomicBool::new(false);
        let alone: Vec<_> = robots
            .iter()
            .map(|r| run_robot(r, &settings, &cancel).unwrap())
            .collect();
        let off_grid = alone
            .iter()
            .flat_map(|r| &r.switches)
            .filter(|s| (s.t / 2e-3 - (s.t / 2e-3).round()).abs() > 1e-6)
            .count();
        assert!(off_grid > 10, "{supervisor:?}: {off_grid} located switches");
        let bits = |runs: &[passwmr_core::RobotRun]| format!("{runs:?}");
        for kernel in Kernel::available() {
            for threads in [1, 3] {
                let packed =
                    run_batch_with(kernel, &robots, &settings, Some(threads), &cancel).unwrap();
                assert_eq!(bits(&packed), bits(&alone), "kernel {}", kernel.name());
            }
        }
    }
}

#[test]
fn first_switch_instant_converges_at_rk4_order() {
    // the error of t_1 against dt = 2.5e-4 falls by ~16 per halving of dt; 12 is asked
    let errors = |dt: f64| -> Vec<f64> {
        let cancel = AtomicBool::new(false);
        let first = |dt: f64| -> Vec<Option<f64>> {
            let settings = common::settings(SupervisorKind::Theorem, dt, 8.0);
            common::random_robots(48, &settings, 5)
                .iter()
                .map(|r| {
                    run_robot(r, &settings, &cancel)
                        .unwrap()
                        .switches
                        .first()
                        .map(|s| s.t)
                })
                .collect()
        };
        first(dt)
            .into_iter()
            .zip(first(2.5e-4))
            .map(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs(),
                _ => f64::NAN,
            })
            .collect()
    };
    let (e1, e2, e3) = (errors(1.6e-2), errors(8e-3), errors(4e-3));
    let mut ratios: Vec<(f64, f64)> = (0..e1.len())
        .filter(|&i| e3[i].is_finite() && e1[i].is_finite() && e3[i] > 1e-12)
        .map(|i| (e1[i] / e2[i], e2[i] / e3[i]))
        .collect();
    assert!(ratios.len() >= 8, "{} robots compared", ratios.len());
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut first: Vec<f64> = ratios.iter().map(|r| r.0).collect();
    let mut second: Vec<f64> = ratios.drain(..).map(|r| r.1).collect();
    let (m1, m2) = (median(&mut first), median(&mut second));
    assert!(
        m1 >= 12.0 && m2 >= 12.0,
        "error ratios per halving {m1}, {m2}"
    );
}

#[test]
fn grid_switching_keeps_switches_on_the_step_grid() {
    let mut settings = common::settings(SupervisorKind::Dwell, 1e-3, 6.0);
    settings.switching = Switching::Grid;
    let cancel = AtomicBool::new(false);
    let robots = common::random_robots(8, &settings, 3);
    let mut n = 0;
    for r in &robots {
        for s in run_robot(r, &settings, &cancel).unwrap().switches {
            assert_eq!(s.t, s.k as f64 * 1e-3);
            n += 1;
        }
    }
    assert!(n > 20);
}
