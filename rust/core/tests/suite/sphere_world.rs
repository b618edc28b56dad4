//! The sphere-world potential: its gradient, its agreement with the quadratic at the goal, the
//! free space it guards, and the bound (15) declared not applicable.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::potential::Potential;
use passwmr_core::sphere_world::{Obstacle, SphereWorld, World};
use passwmr_core::{Status, SupervisorKind, run_batch};

fn world() -> World {
    World {
        center: (0.0, 0.0),
        radius: 4.0,
        obstacles: vec![
            Obstacle {
                x: 0.8,
                y: 0.1,
                r: 0.25,
            },
            Obstacle {
                x: -0.6,
                y: 0.7,
                r: 0.3,
            },
        ],
        kappa: 4.0,
    }
}

#[test]
fn the_gradient_is_the_derivative_of_the_potential() {
    let world = world();
    let p = SphereWorld::new(&world, 1.5, 0.1, -0.2);
    let h = 1e-6;
    for &(x, y) in &[
        (1.5, 0.3),
        (-2.0, 1.1),
        (0.4, -1.7),
        (0.15, -0.25),
        (1.2, 0.1),
    ] {
        let g = p.gradient(x, y);
        let fx = (p.phi_v(x + h, y) - p.phi_v(x - h, y)) / (2.0 * h);
        let fy = (p.phi_v(x, y + h) - p.phi_v(x, y - h)) / (2.0 * h);
        assert!(
            (g[0] - fx).abs() < 1e-7 * (1.0 + fx.abs()),
            "({x}, {y}): {} vs {fx}",
            g[0]
        );
        assert!(
            (g[1] - fy).abs() < 1e-7 * (1.0 + fy.abs()),
            "({x}, {y}): {} vs {fy}",
            g[1]
        );
    }
}

#[test]
fn near_the_goal_it_is_the_quadratic_potential() {
    let world = world();
    let p = SphereWorld::new(&world, 2.0, 0.1, -0.2);
    for r in [1e-2, 1e-3, 1e-4] {
        let (x, y) = (0.1 + 0.6 * r, -0.2 - 0.8 * r);
        let quadratic = 0.5 * 2.0 * r * r;
        assert!(
            (p.phi_v(x, y) / quadratic - 1.0).abs() < 20.0 * r,
            "r = {r}"
        );
        // M_sigma is locally the line through the goal: dist is the line distance
        let normal = (0.6f64, -0.8f64); // along the displacement: the distance is r
        assert!(
            (p.dist_along(x, y, normal) - r).abs() < 20.0 * r * r,
            "r = {r}"
        );
    }
    assert!(
        p.clearance(0.8, 0.1) < 0.0 && p.clearance(5.0, 0.0) < 0.0 && p.clearance(2.0, 2.0) > 0.0
    );
}

#[test]
fn theorem_robots_stay_in_the_free_space() {
    let mut settings = common::settings(SupervisorKind::Theorem, 2e-3, 40.0);
    settings.world = Some(world());
    let mut stream = common::Stream(5);
    let rows: Vec<Vec<(&str, f64)>> = (0..24)
        .map(|_| {
            loop {
                let (r, a) = (stream.uniform(1.2, 2.5), stream.uniform(-3.1, 3.1));
                let (x, y) = (r * a.cos(), r * a.sin());
                if (x - 0.8).hypot(y - 0.1) > 0.4 && (x + 0.6).hypot(y - 0.7) > 0.45 {
                    break vec![
                        ("x0", x),
                        ("y0", y),
                        ("theta0", stream.uniform(-3.0, 3.0)),
                        ("b", 2.0),
                        ("c_m", 0.5),
                        ("tau_d", 1.0),
                    ];
                }
            }
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    let robots = common::robots(&refs, &settings).unwrap();
    let runs = run_batch(&robots, &settings, None, &AtomicBool::new(false)).unwrap();
    for (i, run) in runs.iter().enumerate() {
        assert_eq!(run.outcome.status, Status::Ok, "robot {i}: {:?}", rows[i]);
        assert!(run.outcome.premise_all, "robot {i}");
    }
    let entered = runs
        .iter()
        .filter(|r| r.outcome.t_enter.is_finite())
        .count();
    assert!(entered >= 12, "only {entered} of 24 entered the level set");
}

#[test]
fn the_bound_15_is_not_applicable_and_the_start_must_be_free() {
    let mut settings = common::settings(SupervisorKind::Theorem, 1e-3, 1.0);
    settings.world = Some(world());
    let err = common::robots(&[&[("x0", 2.0)]], &settings)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("quadratic potential only") && err.contains("pass c_m"),
        "{err}"
    );
    let err = common::robots(&[&[("x0", 0.8), ("y0", 0.1), ("c_m", 1.0)]], &settings).unwrap_err();
    assert!(
        err.to_string().starts_with("x0[0] = 0.8: the point"),
        "{err}"
    );
    settings.supervisor = SupervisorKind::Dwell;
    assert!(
        common::robots(&[&[("x0", 2.0)]], &settings).unwrap()[0]
            .c_m
            .is_nan()
    );
    let mut overlapping = world();
    overlapping.obstacles.push(Obstacle {
        x: 0.9,
        y: 0.1,
        r: 0.2,
    });
    settings.world = Some(overlapping);
    assert!(common::robots(&[&[("x0", 2.0)]], &settings).is_err());
}
