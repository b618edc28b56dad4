//! The team potentials: gradients against central differences, functions of p_e alone, the
//! constants a_hi and lambda as tight bounds, and T_sigma as the zero set of (16)'s position term.

use crate::team_common;

use passwmr_core::team::bounds::velocity_gain;
use passwmr_core::team::{Graph, Potentials, potentials};
use team_common::Stream;

const GRAPHS: [Graph; 2] = [Graph::Chain, Graph::Complete];

fn random(stream: &mut Stream, n: usize) -> Vec<f64> {
    (0..n).map(|_| stream.uniform(-2.0, 2.0)).collect()
}

fn bumped(q: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut q = q.to_vec();
    q[k] += h;
    q
}

#[test]
fn gradients_match_central_differences() {
    let mut stream = Stream(3);
    let h = 1e-5;
    for graph in GRAPHS {
        for n in [2, 3, 5, 8] {
            let p = Potentials {
                graph,
                k_v: stream.uniform(0.5, 3.0),
                k_theta: stream.uniform(0.5, 3.0),
            };
            let (x, y, theta) = (
                random(&mut stream, n),
                random(&mut stream, n),
                random(&mut stream, n),
            );
            for k in 0..n {
                let (gx, gy) = p.grad_v(&x, &y, k);
                let fx =
                    (p.phi_v(&bumped(&x, k, h), &y) - p.phi_v(&bumped(&x, k, -h), &y)) / (2.0 * h);
                let fy =
                    (p.phi_v(&x, &bumped(&y, k, h)) - p.phi_v(&x, &bumped(&y, k, -h))) / (2.0 * h);
                let fw =
                    (p.phi_w(&bumped(&theta, k, h)) - p.phi_w(&bumped(&theta, k, -h))) / (2.0 * h);
                let gw = p.grad_w(&theta, k);
                // phi is quadratic, so central differences are exact up to rounding.
                for (exact, approx) in [(gx, fx), (gy, fy), (gw, fw)] {
                    assert!(
                        (exact - approx).abs() < 1e-8 * (1.0 + exact.abs()),
                        "{graph:?} n={n} k={k}: {exact} vs {approx}"
                    );
                }
            }
        }
    }
}

#[test]
fn chain_potential_is_half_k_v_norm_of_p_e_squared_and_complete_counts_every_pair() {
    let mut stream = Stream(5);
    for n in [2, 4, 7] {
        let (x, y) = (random(&mut stream, n), random(&mut stream, n));
        let chain = Potentials {
            graph: Graph::Chain,
            k_v: 2.5,
            k_theta: 1.0,
        };
        let e = potentials::p_e_norm(&x, &y);
        assert!((chain.phi_v(&x, &y) - 1.25 * e * e).abs() < 1e-12);
        let complete = Potentials {
            graph: Graph::Complete,
            ..chain
        };
        let mut pairs = 0.0;
        for i in 0..n {
            for j in 0..i {
                pairs += (x[i] - x[j]).powi(2) + (y[i] - y[j]).powi(2);
            }
        }
        assert!((complete.phi_v(&x, &y) - 1.25 * pairs).abs() < 1e-12);
        if n == 2 {
            assert_eq!(complete.phi_v(&x, &y), chain.phi_v(&x, &y));
        }
    }
}

#[test]
fn potentials_depend_on_the_differences_only() {
    let mut stream = Stream(9);
    for graph in GRAPHS {
        let p = Potentials {
            graph,
            k_v: 1.7,
            k_theta: 0.8,
        };
        let (x, y, theta) = (
            random(&mut stream, 5),
            random(&mut stream, 5),
            random(&mut stream, 5),
        );
        let shift = |q: &[f64], c: f64| q.iter().map(|v| v + c).collect::<Vec<_>>();
        let (xs, ys, ts) = (shift(&x, 3.3), shift(&y, -1.2), shift(&theta, 0.7));
        assert!((p.phi_v(&x, &y) - p.phi_v(&xs, &ys)).abs() < 1e-12);
        assert!((p.phi_w(&theta) - p.phi_w(&ts)).abs() < 1e-12);
        for k in 0..5 {
            let (a, b) = (p.grad_v(&x, &y, k), p.grad_v(&xs, &ys, k));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
        }
    }
}

/// phi_bar_v / (k_v/2 ||p_e||^2) never exceeds a_hi, and reaches it.
#[test]
fn level_stiffness_is_the_largest_rayleigh_quotient() {
    let mut stream = Stream(13);
    for graph in GRAPHS {
        for n in [2, 3, 4, 6, 9] {
            let p = Potentials {
                graph,
                k_v: 2.0,
                k_theta: 1.0,
            };
            let a_hi = graph.level_stiffness(n);
            let quotient =
                |x: &[f64], y: &[f64]| p.phi_v(x, y) / potentials::p_e_norm(x, y).powi(2);
            for _ in 0..200 {
                let (x, y) = (random(&mut stream, n), random(&mut stream, n));
                assert!(quotient(&x, &y) <= a_hi * (1.0 + 1e-12), "{graph:?} n={n}");
            }
            // The extreme direction: the smallest mode of E E^T, e_j = sin(pi j / n), as
            // differences x_j - x_{j+1} (j = 1..n-1); y = 0.
            let mut x = vec![0.0; n];
            for j in 1..n {
                x[j] = x[j - 1] - (std::f64::consts::PI * j as f64 / n as f64).sin();
            }
            let y = vec![0.0; n];
            let reached = quotient(&x, &y);
            assert!(
                (reached - a_hi).abs() < 1e-9 * a_hi,
                "{graph:?} n={n}: {reached} vs {a_hi}"
            );
        }
    }
}

/// ||v_e||^2 <= lambda sum v_k^2 with equality for alternating velocities along one direction.
#[test]
fn velocity_gain_bounds_the_chain_differences() {
    let mut stream = Stream(17);
    for n in [2, 3, 5, 10] {
        let lambda = velocity_gain(n);
        for _ in 0..200 {
            let (vx, vy) = (random(&mut stream, n), random(&mut stream, n));
            let e = potentials::p_e_norm(&vx, &vy).powi(2);
            let total: f64 = vx.iter().chain(&vy).map(|v| v * v).sum();
            assert!(e <= lambda * total * (1.0 + 1e-12));
        }
        // The top eigenvector of the path Laplacian: cos(pi (n-1) (k + 1/2) / n).
        let top: Vec<f64> = (0..n)
            .map(|k| (std::f64::consts::PI * (n as f64 - 1.0) * (k as f64 + 0.5) / n as f64).cos())
            .collect();
        let zeros = vec![0.0; n];
        let e = potentials::p_e_norm(&top, &zeros).powi(2);
        let total: f64 = top.iter().map(|v| v * v).sum();
        assert!((e / total - lambda).abs() < 1e-12, "n={n}");
    }
}

/// On T_sigma every robot's d phi/dx c + d phi/dy s vanishes, and conversely; the distance is
/// zero exactly there and scales with the projections.
#[test]
fn t_sigma_is_where_the_position_term_of_16_vanishes() {
    let mut stream = Stream(21);
    for graph in GRAPHS {
        let p = Potentials {
            graph,
            k_v: 1.3,
            k_theta: 1.0,
        };
        for _ in 0..20 {
            let n = 4;
            let theta_s = stream.uniform(-3.0, 3.0);
            let (sin, cos) = theta_s.sin_cos();
            // Robots on one line normal to (cos, sin): projections equal.
            let c = stream.uniform(-1.0, 1.0);
            let along: Vec<f64> = random(&mut stream, n);
            let x: Vec<f64> = along.iter().map(|a| c * cos - a * sin).collect();
            let y: Vec<f64> = along.iter().map(|a| c * sin + a * cos).collect();
            assert!(potentials::dist_to_t_sigma(&x, &y, theta_s) < 1e-12);
            for k in 0..n {
                let (gx, gy) = p.grad_v(&x, &y, k);
                assert!((gx * cos + gy * sin).abs() < 1e-12);
            }
            // Off T_sigma some robot's term is not zero.
            let xo = bumped(&x, 1, 0.3);
            assert!(potentials::dist_to_t_sigma(&xo, &y, theta_s) > 0.29 * cos.abs());
            let worst = (0..n)
                .map(|k| {
                    let (gx, gy) = p.grad_v(&xo, &y, k);
                    (gx * cos + gy * sin).abs()
                })
                .fold(0.0, f64::max);
            assert!(worst > 0.1 * 0.3 * cos.abs(), "{graph:?}");
        }
    }
}
