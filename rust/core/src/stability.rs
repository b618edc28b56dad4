//! The step against RK4's stability region: a robot whose closed loop, linearized at rest, has
//! a mode lambda with |R(lambda dt)| > 1 is integrated as a growing oscillation that the plant
//! does not have (the fig4 preset at dt = 0.02 reached phi_v = 5.8e149 with status "ok"). Such
//! robots are refused before the run, naming the gain, the step and the largest stable step.

use nalgebra::Complex;

use crate::error::Error;
use crate::params::{Controller, Robot};

/// RK4's amplification of the mode lambda over one step: |R(z)|, z = lambda dt,
/// R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24.
pub fn rk4_gain(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// The roots of a s^2 + b s + k = 0 (a > 0, b > 0, k > 0): the modes of a damped oscillator.
fn oscillator(a: f64, b: f64, k: f64) -> [Complex<f64>; 2] {
    let centre = -b / (2.0 * a);
    let disc = centre * centre - k / a;
    if disc >= 0.0 {
        // real roots; the larger one as k / (a * smaller) to avoid cancellation
        let far = centre - disc.sqrt();
        [Complex::new(far, 0.0), Complex::new(k / (a * far), 0.0)]
    } else {
        let im = (-disc).sqrt();
        [Complex::new(centre, im), Complex::new(centre, -im)]
    }
}

/// A loop of the robot: the column that sets its speed, its equation, and its modes.
pub struct Mode {
    pub column: &'static str,
    pub equation: &'static str,
    pub lambda: Complex<f64>,
}

/// The modes of the robot's closed loop linearized at rest: under (6), the v-loop
/// m s^2 + b s + k_v (along the heading, from (8)) and the w-loop I s^2 + b_w s + k_w (9) (the
/// decoupling terms vanish at rest). The polar baseline's inner loops relax at k_inner m_hat/m
/// and k_inner I_hat/I; its kinematic law at about k_rho and k_alpha + k_rho.
pub fn modes(robot: &Robot, controller: Controller) -> Vec<Mode> {
    let p = robot.plant;
    match controller {
        Controller::Switching => {
            let g = robot.gains;
            let k_v = robot.potential.k_v;
            // name the gain that makes the loop fast: damping or stiffness
            let v = if g.b * g.b > 4.0 * p.m * k_v {
                "b"
            } else {
                "k_v"
            };
            let w = if g.b_w * g.b_w > 4.0 * p.inertia * g.k_w {
                "b_w"
            } else {
                "k_w"
            };
            let mut out = Vec::with_capacity(4);
            for lambda in oscillator(p.m, g.b, k_v) {
                out.push(Mode {
                    column: v,
                    equation: "m s^2 + b s + k_v = 0",
                    lambda,
                });
            }
            for lambda in oscillator(p.inertia, g.b_w, g.k_w) {
                out.push(Mode {
                    column: w,
                    equation: "inertia s^2 + b_w s + k_w = 0",
                    lambda,
                });
            }
            out
        }
        Controller::Polar => {
            let g = robot.polar;
            let e = robot.estimate;
            let real = |column, equation, rate: f64| Mode {
                column,
                equation,
                lambda: Complex::new(-rate, 0.0),
            };
            vec![
                real(
                    "k_inner",
                    "v' = k_inner m_hat/m (v_ref - v)",
                    g.k_inner * e.m / p.m,
                ),
                real(
                    "k_inner",
                    "w' = k_inner inertia_hat/inertia (w_ref - w)",
                    g.k_inner * e.inertia / p.inertia,
                ),
                real("k_rho", "rho' = -k_rho rho", g.k_rho),
                real(
                    "k_alpha",
                    "alpha' = -(k_alpha + k_rho) alpha",
                    g.k_alpha + g.k_rho,
                ),
            ]
        }
    }
}

/// The largest step h with |R(lambda h)| <= 1 (RK4's region is star-shaped about 0 along the
/// rays into the left half-plane; bisection to a relative 1e-12).
pub fn largest_stable_step(lambda: Complex<f64>) -> f64 {
    let (mut lo, mut hi) = (0.0, 3.0 / lambda.norm()); // |z| > 2.83 is outside the region
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rk4_gain(lambda * mid) <= 1.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

/// Refuse robot i if a mode of its loop is outside RK4's stability region at step dt. Sampled
/// control (n_c > 0) is exempt: RK4 then integrates the plant under a held input, and a loop
/// that the zero-order hold destabilizes is the physics under study, not an artefact.
pub fn check_step(robot: &Robot, controller: Controller, dt: f64, i: usize) -> Result<(), Error> {
    if robot.n_c > 0 {
        return Ok(());
    }
    let modes = modes(robot, controller);
    let worst = modes
        .iter()
        .max_by(|a, b| rk4_gain(a.lambda * dt).total_cmp(&rk4_gain(b.lambda * dt)));
    match worst {
        Some(mode) if rk4_gain(mode.lambda * dt) > 1.0 => Err(Error::InvalidValue {
            field: mode.column,
            robot: i,
            value: column_value(robot, mode.column),
            reason: format!(
                "with dt = {dt} the loop {} (|lambda| = {:.4} rad/s) is outside RK4's stability \
                 region (dt*|lambda| = {:.3}, |R| = {:.4} > 1); needs dt < {:.4e}",
                mode.equation,
                mode.lambda.norm(),
                dt * mode.lambda.norm(),
                rk4_gain(mode.lambda * dt),
                largest_stable_step(mode.lambda),
            ),
        }),
        _ => Ok(()),
    }
}

fn column_value(robot: &Robot, column: &str) -> f64 {
    match column {
        "b" => robot.gains.b,
        "k_v" => robot.potential.k_v,
        "b_w" => robot.gains.b_w,
        "k_w" => robot.gains.k_w,
        "k_inner" => robot.polar.k_inner,
        "k_rho" => robot.polar.k_rho,
        "k_alpha" => robot.polar.k_alpha,
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_region_meets_the_axes_where_rk4_theory_says() {
        // real axis: R(-2.7853) = 1; imaginary axis: |R(iy)| = 1 at y = 2 sqrt 2
        let real = largest_stable_step(Complex::new(-1.0, 0.0));
        assert!((real - 2.785_293_563).abs() < 1e-6, "{real}");
        let imag = largest_stable_step(Complex::new(0.0, 1.0));
        assert!((imag - 8f64.sqrt()).abs() < 1e-9, "{imag}");
    }

    #[test]
    fn oscillator_roots_solve_their_equation() {
        for (a, b, k) in [(1.0, 106.0, 2e4), (2.0, 300.0, 10.0), (1.0, 40.0, 400.0)] {
            for s in oscillator(a, b, k) {
                let r = s * s * a + s * b + Complex::new(k, 0.0);
                assert!(r.norm() < 1e-9 * (k + b * s.norm()), "{a} {b} {k}: {r}");
            }
        }
    }
}
