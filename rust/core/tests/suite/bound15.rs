//! (15) => (13), tested against the geometry rather than against the formula typed again.
//!
//! (13): for (x, y) outside L = {phi_v <= delta_o^2} and in the strip of width delta_m about M_i,
//! dist((x, y), strip of M_j) >= c_m sqrt(phi_v(x, y)). The strip of M_old outside L is sampled
//! densely (a grid across the strip, geometric along it from L's boundary outwards), the smallest
//! ratio dist(p, strip of M_new)/sqrt(phi_v) found, and the bound (15) checked to be below it and
//! nearly equal to it: the worst point is the corner where the strip's edge leaves L, where (15)
//! is exact. A bound 12 % too large (sin psi_o for sin(psi_o - dpsi)) fails the first check; a
//! bound needlessly small fails the second. The same for the team bound of docs/team.md in p_e
//! space.

use crate::common;

use std::f64::consts::PI;

use passwmr_core::bounds::{cm_bound, psi_o};
use passwmr_core::team::bounds::cm_bound_team;
use passwmr_core::team::potentials::dist_to_t_sigma;
use passwmr_core::team::{Graph, Potentials};

/// The smallest dist(p, strip of M_new)/sqrt(phi_v) over the strip of M_old outside L, found by
/// sampling: points p = t u + s n_old about the goal, u along M_old, |s| <= delta_m, |p| >=
/// alpha delta_o (outside L, its boundary included).
fn sampled_minimum(k_v: f64, theta_old: f64, theta_new: f64, delta_o: f64, delta_m: f64) -> f64 {
    let alpha = (2.0 / k_v).sqrt();
    let (n_old, n_new) = (
        (theta_old.cos(), theta_old.sin()),
        (theta_new.cos(), theta_new.sin()),
    );
    let u = (-n_old.1, n_old.0); // along M_old
    let mut worst = f64::INFINITY;
    let across = 64;
    for a in 0..=across {
        let s = delta_m * (2.0 * a as f64 / across as f64 - 1.0);
        let t_min = ((alpha * delta_o).powi(2) - s * s).sqrt();
        for b in 0..400 {
            let t = t_min * 1.02f64.powi(b); // out to ~2700 times L's radius
            for sign in [1.0, -1.0] {
                let p = (sign * t * u.0 + s * n_old.0, sign * t * u.1 + s * n_old.1);
                let phi = k_v / 2.0 * (p.0 * p.0 + p.1 * p.1);
                assert!(phi >= delta_o * delta_o * (1.0 - 1e-12)); // outside L (or on its edge)
                let to_line = (p.0 * n_new.0 + p.1 * n_new.1).abs();
                let to_strip = (to_line - delta_m).max(0.0);
                worst = worst.min(to_strip / phi.sqrt());
            }
        }
    }
    worst
}

#[test]
fn the_bound_15_is_the_worst_ratio_of_13_over_the_strip_outside_the_level_set() {
    let mut stream = common::Stream(15);
    let mut checked = 0;
    for _ in 0..300 {
        let k_v = stream.uniform(0.2, 5.0);
        let theta1 = stream.uniform(-3.2, 3.2);
        let theta2 = theta1 + stream.uniform(0.2, 2.9) + if stream.next() < 0.3 { PI } else { 0.0 };
        let delta_o = stream.uniform(0.05, 0.5);
        let alpha = (2.0 / k_v).sqrt();
        let delta_m = alpha * delta_o * stream.uniform(0.005, 0.3);
        let bound = cm_bound(k_v, theta1, theta2, delta_o, delta_m);
        if bound.is_nan() || bound <= 0.0 {
            continue;
        }
        checked += 1;
        // Both ways: (13) is stated for (i, j) = (1, 2) and (2, 1).
        for (old, new) in [(theta1, theta2), (theta2, theta1)] {
            let min = sampled_minimum(k_v, old, new, delta_o, delta_m);
            assert!(
                min >= bound * (1.0 - 1e-9),
                "(13) fails: sampled min {min} < bound {bound} (k_v {k_v}, theta {theta1} {theta2}, \
                 delta_o {delta_o}, delta_m {delta_m})"
            );
            assert!(
                min <= bound * (1.0 + 1e-6),
                "(15) is not tight: sampled min {min}, bound {bound}"
            );
        }
    }
    assert!(checked > 150, "{checked} geometries with a positive bound");
}

#[test]
fn psi_o_is_the_angle_between_the_lines_folded_into_zero_to_a_right_angle() {
    let mut stream = common::Stream(16);
    for _ in 0..1000 {
        let (t1, t2) = (stream.uniform(-10.0, 10.0), stream.uniform(-10.0, 10.0));
        // the angle between the normals' lines, from their dot product
        let cos = (t1.cos() * t2.cos() + t1.sin() * t2.sin()).abs().min(1.0);
        let angle = cos.acos();
        assert!((psi_o(t1, t2) - angle).abs() < 1e-7, "{t1} {t2}");
    }
}

/// Positions of n robots whose consecutive differences are the columns of e (x row, y row).
fn positions(ex: &[f64], ey: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut y) = (vec![0.0], vec![0.0]);
    for (dx, dy) in ex.iter().zip(ey) {
        x.push(x[x.len() - 1] - dx);
        y.push(y[y.len() - 1] - dy);
    }
    (x, y)
}

/// The matrix A of phi_bar_v = k_v/2 p_e^T (A (x) I_2) p_e, from the potential itself.
fn quadratic_form(potentials: &Potentials, n: usize) -> Vec<Vec<f64>> {
    let q = |e: &[f64]| {
        let (x, y) = positions(e, &vec![0.0; e.len()]);
        2.0 * potentials.phi_v(&x, &y) / potentials.k_v
    };
    let unit = |i: usize| {
        (0..n - 1)
            .map(|j| f64::from(u8::from(i == j)))
            .collect::<Vec<_>>()
    };
    (0..n - 1)
        .map(|i| {
            (0..n - 1)
                .map(|j| {
                    let sum: Vec<f64> = (0..n - 1).map(|k| unit(i)[k] + unit(j)[k]).collect();
                    (q(&sum) - q(&unit(i)) - q(&unit(j))) / 2.0
                })
                .collect()
        })
        .collect()
}

/// The top eigenvector of a symmetric positive matrix, by power iteration.
fn top_eigenvector(a: &[Vec<f64>]) -> Vec<f64> {
    let mut w = vec![1.0; a.len()];
    w[0] = 1.3; // not orthogonal to the top eigenvector by symmetry
    for _ in 0..5000 {
        let next: Vec<f64> = a
            .iter()
            .map(|row| row.iter().zip(&w).map(|(r, v)| r * v).sum())
            .collect();
        let norm = next.iter().map(|v| v * v).sum::<f64>().sqrt();
        w = next.iter().map(|v| v / norm).collect();
    }
    w
}

#[test]
fn the_team_bound_holds_over_the_strip_of_t_old_in_p_e_space_and_is_attained() {
    let mut stream = common::Stream(17);
    let mut checked = 0;
    for trial in 0..120 {
        let n = 2 + trial % 4;
        let graph = if trial % 2 == 0 {
            Graph::Chain
        } else {
            Graph::Complete
        };
        let potentials = Potentials {
            graph,
            k_v: stream.uniform(0.3, 3.0),
            k_theta: 1.0,
        };
        let theta1 = stream.uniform(-0.5, 0.5);
        let theta2 = theta1 + stream.uniform(0.4, 2.7);
        let delta_o = stream.uniform(0.05, 0.4);
        let delta_m = delta_o * stream.uniform(0.005, 0.1);
        let bound = cm_bound_team(&potentials, n, [theta1, theta2], delta_o, delta_m);
        if bound.is_nan() || bound <= 0.0 {
            continue;
        }
        checked += 1;
        let ratio = |ex: &[f64], ey: &[f64], theta_new: f64| {
            let (x, y) = positions(ex, ey);
            let phi = potentials.phi_v(&x, &y);
            let to_strip = (dist_to_t_sigma(&x, &y, theta_new) - delta_m).max(0.0);
            (phi, dist_to_t_sigma(&x, &y, theta1), to_strip / phi.sqrt())
        };
        // Random points of the strip of T_1 outside L: (13) holds at every one.
        for _ in 0..2000 {
            let mut ex: Vec<f64> = (0..n - 1).map(|_| stream.uniform(-1.0, 1.0)).collect();
            let mut ey: Vec<f64> = (0..n - 1).map(|_| stream.uniform(-1.0, 1.0)).collect();
            // move the projections on T_1's normal into the strip, then scale out of L
            let (c, s) = (theta1.cos(), theta1.sin());
            let shrink = stream.uniform(0.0, 1.0);
            for k in 0..n - 1 {
                let along = ex[k] * c + ey[k] * s;
                ex[k] -= along * (1.0 - shrink * 1e-3) * c;
                ey[k] -= along * (1.0 - shrink * 1e-3) * s;
            }
            let (phi, _, _) = ratio(&ex, &ey, theta2);
            let scale = delta_o / phi.sqrt() * stream.uniform(1.0, 3.0);
            ex.iter_mut().chain(ey.iter_mut()).for_each(|v| *v *= scale);
            let (phi, d_old, r) = ratio(&ex, &ey, theta2);
            if phi <= delta_o * delta_o || d_old > delta_m {
                continue;
            }
            assert!(
                r >= bound * (1.0 - 1e-9),
                "team (13): {r} < {bound}, n {n} {graph:?}"
            );
        }
        // The worst point: the planar corner of (15) along the top eigenvector of A, where
        // phi_bar_v is stiffest; there the ratio equals the bound.
        let w = top_eigenvector(&quadratic_form(&potentials, n));
        let a_hi = potentials.graph.level_stiffness(n);
        let alpha = (2.0 / (potentials.k_v * a_hi)).sqrt();
        let dpsi = (delta_m / (alpha * delta_o)).asin();
        let (n1, u1) = ((theta1.cos(), theta1.sin()), (-theta1.sin(), theta1.cos()));
        let mut best = f64::INFINITY;
        for sign in [1.0, -1.0] {
            let t = (alpha * delta_o).powi(2) - delta_m * delta_m;
            let e = (
                sign * t.sqrt() * u1.0 + delta_m * n1.0,
                sign * t.sqrt() * u1.1 + delta_m * n1.1,
            );
            let ex: Vec<f64> = w.iter().map(|wk| e.0 * wk).collect();
            let ey: Vec<f64> = w.iter().map(|wk| e.1 * wk).collect();
            let (phi, d_old, r) = ratio(&ex, &ey, theta2);
            assert!(
                (phi / (delta_o * delta_o) - 1.0).abs() < 1e-9,
                "on L's boundary: {phi}"
            );
            assert!((d_old / delta_m - 1.0).abs() < 1e-9, "on the strip's edge");
            best = best.min(r);
        }
        assert!(
            (best / bound - 1.0).abs() < 1e-9,
            "the team bound is attained: {best} against {bound} (dpsi {dpsi}, n {n}, {graph:?})"
        );
    }
    assert!(checked > 60, "{checked}");
}
