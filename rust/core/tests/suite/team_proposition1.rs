//! Proposition 1 for teams (Sec. V): with sigma held fixed, every theta_k -> theta_sigma,
//! (v, w) -> 0 and p_e -> T_sigma; and the energy identity behind it, dV/dt = -sum (b v^2 + b_w w^2)
//! for V = kappa_bar + phi_bar_v + phi_bar_w + sum k_w/2 (theta_k - theta_sigma)^2.

use crate::team_common;

use std::sync::atomic::AtomicBool;

use nalgebra::DVector;
use passwmr_core::SupervisorKind;
use passwmr_core::team::control::blocks;
use passwmr_core::team::{Graph, Team, run_team};
use team_common::{Stream, random_team, settings, teams};

#[test]
fn fixed_sigma_converges_to_theta_sigma_and_t_sigma() {
    let s = settings(SupervisorKind::Dwell, 2e-3, 120.0);
    let mut stream = Stream(31);
    for graph in [Graph::Chain, Graph::Complete] {
        for sigma0 in [1.0, 2.0] {
            for n in [2, 3, 5] {
                let shared = [
                    ("sigma0", sigma0),
                    ("theta2", stream.uniform(0.3, 2.8)),
                    ("b", stream.uniform(0.5, 2.0)),
                    ("k_theta", stream.uniform(0.2, 2.0)),
                    ("tau_d", 1e3), // a dwell longer than the run: sigma never changes
                ];
                let rows = random_team(&mut stream, 0.0, n, &shared);
                let team = &teams(&rows, &s, graph).unwrap()[0];
                let run = run_team(team, &s, &AtomicBool::new(false)).unwrap();
                let o = &run.outcome;
                let [_, _, theta, v, w] = blocks(&o.state);
                let theta_sigma = team.theta_sigma(team.sigma0);
                assert_eq!(o.n_switch, 0);
                for k in 0..n {
                    assert!(
                        (theta[k] - theta_sigma).abs() < 1e-6,
                        "{graph:?} n={n}: {theta:?}"
                    );
                    assert!(
                        v[k].abs() < 1e-6 && w[k].abs() < 1e-6,
                        "{graph:?} n={n}: {v:?} {w:?}"
                    );
                }
                assert!(o.measures.theta_e_norm < 1e-6);
                assert!(
                    o.dist < 1e-5,
                    "{graph:?} n={n}: dist(p_e, T_sigma) = {}",
                    o.dist
                );
                // The motion is along the normal of T_sigma only when headings agree, so p_e
                // keeps a component along T_sigma: the limit is on T_sigma, not at 0.
                assert!(o.measures.p_e_norm > 10.0 * o.dist);
            }
        }
    }
}

fn energy(team: &Team, s: &DVector<f64>, theta_sigma: f64) -> f64 {
    let [x, y, theta, v, w] = blocks(s);
    let spring: f64 = theta
        .iter()
        .map(|t| 0.5 * team.gains.k_w * (t - theta_sigma).powi(2))
        .sum();
    let kinetic: f64 = team
        .members
        .iter()
        .zip(v.iter().zip(w))
        .map(|(r, (v, w))| 0.5 * r.plant.m * v * v + 0.5 * r.plant.inertia * w * w)
        .sum();
    kinetic + team.potentials.phi_v(x, y) + team.potentials.phi_w(theta) + spring
}

fn dissipation(team: &Team, s: &DVector<f64>) -> f64 {
    let [_, _, _, v, w] = blocks(s);
    v.iter()
        .zip(w)
        .map(|(v, w)| team.gains.b * v * v + team.gains.b_w * w * w)
        .sum()
}

#[test]
fn energy_falls_by_exactly_the_damping_when_sigma_is_held() {
    let dt = 1e-3;
    let mut s = settings(SupervisorKind::Dwell, dt, 8.0);
    s.record_every = Some(1);
    let mut stream = Stream(37);
    for graph in [Graph::Chain, Graph::Complete] {
        let shared = [("tau_d", 1e3), ("k_theta", 1.5), ("b", 0.7)];
        let rows = random_team(&mut stream, 0.0, 4, &shared);
        let team = &teams(&rows, &s, graph).unwrap()[0];
        let run = run_team(team, &s, &AtomicBool::new(false)).unwrap();
        let theta_sigma = team.theta_sigma(team.sigma0);
        let v: Vec<f64> = run
            .trajectory
            .iter()
            .map(|p| energy(team, &p.state, theta_sigma))
            .collect();
        let d: Vec<f64> = run
            .trajectory
            .iter()
            .map(|p| dissipation(team, &p.state))
            .collect();
        let mut integral = 0.0;
        for i in 1..v.len() {
            integral += 0.5 * dt * (d[i - 1] + d[i]);
            assert!(v[i] <= v[i - 1] + 1e-12, "{graph:?}: V rose at step {i}");
            // Trapezoid on the dissipation: O(dt^2) per unit time.
            assert!(
                (v[0] - v[i] - integral).abs() < 1e-5 * v[0],
                "{graph:?} step {i}"
            );
        }
        assert!(
            v[0] - v[v.len() - 1] > 0.1 * v[0],
            "{graph:?}: the check needs motion"
        );
    }
}
