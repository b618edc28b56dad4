//! The batch: bit-identical results whatever the thread count, cancellation, and the
//! measured claims of Theorem 1 on random robots.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Error, Kernel, SupervisorKind, run_batch, run_batch_with, run_robot};

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let settings = common::settings(SupervisorKind::Theorem, 2e-3, 20.0);
    let robots = common::random_robots(64, &settings, 11);
    let cancel = AtomicBool::new(false);
    let one = run_batch(&robots, &settings, Some(1), &cancel).unwrap();
    let three = run_batch(&robots, &settings, Some(3), &cancel).unwrap();
    let global = run_batch(&robots, &settings, None, &cancel).unwrap();
    // Debug prints every float's shortest round-trip form (NaN included, which == would not
    // equate), so equal strings mean bit-identical results.
    let bits = |runs: &[passwmr_core::RobotRun]| format!("{runs:?}");
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(bits(&one), bits(&global));
}

#[test]
fn every_kernel_and_pack_width_gives_the_single_robot_result_bit_for_bit() {
    // Packs of 4, 8 or 16 lanes, baseline or AVX: a robot's arithmetic is the same.
    let mut settings = common::settings(SupervisorKind::Dwell, 2e-3, 12.0);
    settings.record_every = Some(100);
    let robots = common::random_robots(37, &settings, 11); // not a multiple of any pack width
    let cancel = AtomicBool::new(false);
    let alone: Vec<_> = robots
        .iter()
        .map(|r| run_robot(r, &settings, &cancel).unwrap())
        .collect();
    let bits = |runs: &[passwmr_core::RobotRun]| format!("{runs:?}");
    for kernel in Kernel::available() {
        let packed = run_batch_with(kernel, &robots, &settings, Some(2), &cancel).unwrap();
        assert_eq!(bits(&packed), bits(&alone), "kernel {}", kernel.name());
    }
}

#[test]
fn a_raised_cancel_flag_interrupts_the_batch() {
    let settings = common::settings(SupervisorKind::Theorem, 1e-3, 30.0);
    let robots = common::random_robots(4, &settings, 11);
    let cancel = AtomicBool::new(true);
    assert_eq!(
        run_batch(&robots, &settings, Some(1), &cancel),
        Err(Error::Interrupted)
    );
}

#[test]
fn theorem_supervisor_keeps_the_claims_of_theorem_1_as_its_log_shows() {
    // Random robots with well-separated submanifolds, through the batch runner. Every claim is
    // recomputed from the switch log (theorem1.rs goes further, with the trajectory): each
    // switch's premise from the logged kappa_v against 2 b^2 c_m^2 delta_o^2 / m and from the
    // distance to M_old recomputed from the logged x, y; phi_v strictly falling from switch to
    // switch outside L; at most one switch inside L. The reported flags must be the log's.
    let settings = common::settings(SupervisorKind::Theorem, 2e-3, 60.0);
    let robots = common::random_robots(48, &settings, 11);
    let runs = run_batch(&robots, &settings, None, &AtomicBool::new(false)).unwrap();
    let mut outside = 0;
    for (i, (run, r)) in runs.iter().zip(&robots).enumerate() {
        let o = &run.outcome;
        let kappa_max = 2.0 * r.gains.b.powi(2) * r.c_m.powi(2) * r.delta_o.powi(2) / r.plant.m;
        let level = r.delta_o * r.delta_o;
        let (mut sigma, mut last, mut decreasing, mut inside) = (r.sigma0, f64::INFINITY, true, 0);
        for s in &run.switches {
            let theta_old = r.theta_sigma(sigma);
            let (ex, ey) = (s.x - r.potential.x_d, s.y - r.potential.y_d);
            let dist_old = (ex * theta_old.cos() + ey * theta_old.sin()).abs();
            let phi = r.potential.k_v / 2.0 * (ex * ex + ey * ey);
            assert!((s.phi - phi).abs() <= 1e-12 * phi, "robot {i}: {s:?}");
            // the log holds the state at the located instant, which agrees with the dense
            // output the supervisor judged to O(dt^5): a binding condition holds to rounding
            let slack = 1.0 + 1e-9;
            assert!(
                s.kappa_v <= kappa_max * slack && dist_old <= r.delta_m * slack,
                "robot {i}: {s:?}"
            );
            if phi > level {
                decreasing &= phi < last;
                last = phi;
                outside += 1;
            } else {
                inside += 1;
            }
            sigma = s.sigma;
        }
        assert!(
            decreasing && o.phi_decreasing,
            "robot {i}: {:?}",
            run.switches
        );
        assert!(inside <= 1 && o.n_switch_inside == inside, "robot {i}");
        assert_eq!(o.n_switch, run.switches.len() as u64, "robot {i}");
        assert!(
            (o.kappa_max / kappa_max - 1.0).abs() < 1e-14,
            "robot {i}: {o:?}"
        );
        for pair in run.switches.windows(2) {
            assert_ne!(pair[0].sigma, pair[1].sigma);
            assert!(pair[1].t - pair[0].t >= r.tau_d - 1e-12); // the dwell, in time
        }
    }
    assert!(
        outside > 100,
        "{outside} switches outside L: the check needs them"
    );
}

#[test]
fn dwell_supervisor_switches_every_n_d_steps_outside_the_level_set() {
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 3.0);
    let robots =
        common::robots(&[&[("x0", 30.0), ("y0", 20.0), ("tau_d", 0.25)]], &settings).unwrap();
    let run = &run_batch(&robots, &settings, None, &AtomicBool::new(false)).unwrap()[0];
    let steps: Vec<u64> = run.switches.iter().map(|s| s.k).collect();
    assert_eq!(steps, (1..=12).map(|j| 250 * j).collect::<Vec<_>>());
    assert_eq!(run.outcome.n_switch, 12);
}

/// Zero threads is refused for any batch, even one small enough to run on the calling thread.
#[test]
fn zero_threads_are_refused_whatever_the_batch_size() {
    let settings = common::settings(SupervisorKind::Theorem, 1e-3, 0.01);
    for n in [1, 100] {
        let robots = common::random_robots(n, &settings, 11);
        let got = run_batch(&robots, &settings, Some(0), &AtomicBool::new(false));
        assert!(
            matches!(
                got,
                Err(Error::InvalidSetting {
                    name: "threads",
                    ..
                })
            ),
            "{n} robots"
        );
    }
}
