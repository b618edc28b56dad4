//! The step against RK4's stability region: a robot whose closed loop, linearized at rest, has
//! a mode lambda with |R(lambda dt)| > 1 is integrated as a growing oscillation that the plant
//! does not have (the fig4 preset at dt = 0.02 reached phi_v = 5.8e149 with status "ok"). Such
//! robots are refused before the run (params.rs), naming the gain, the step and the largest
//! stable step.

use nalgebra::Complex;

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

/// A mode of the robot's closed loop: the column that sets its speed (and its value), the
/// loop's equation, and the root lambda.
pub struct Mode {
    pub column: &'static str,
    pub value: f64,
    pub equation: &'static str,
    pub lambda: Complex<f64>,
}

/// The gains and masses of the switching law's loops (6).
pub struct SwitchingLoop {
    pub m: f64,
    pub inertia: f64,
    pub b: f64,
    pub k_v: f64,
    pub b_w: f64,
    pub k_w: f64,
}

/// The loop of (6) linearized at rest: the v-loop m s^2 + b s + k_v (along the heading, from
/// (8)) and the w-loop I s^2 + b_w s + k_w (9); the decoupling terms vanish at rest.
pub fn switching_modes(l: &SwitchingLoop) -> [Mode; 4] {
    // name the gain that makes each loop fast: its damping or its stiffness
    let (v, v_value) = if l.b * l.b > 4.0 * l.m * l.k_v {
        ("b", l.b)
    } else {
        ("k_v", l.k_v)
    };
    let (w, w_value) = if l.b_w * l.b_w > 4.0 * l.inertia * l.k_w {
        ("b_w", l.b_w)
    } else {
        ("k_w", l.k_w)
    };
    let v_loop = oscillator(l.m, l.b, l.k_v).map(|lambda| Mode {
        column: v,
        value: v_value,
        equation: "m s^2 + b s + k_v = 0",
        lambda,
    });
    let w_loop = oscillator(l.inertia, l.b_w, l.k_w).map(|lambda| Mode {
        column: w,
        value: w_value,
        equation: "inertia s^2 + b_w s + k_w = 0",
        lambda,
    });
    let [v1, v2] = v_loop;
    let [w1, w2] = w_loop;
    [v1, v2, w1, w2] // an array: the guard runs for every robot, so no allocation
}

/// The polar baseline's rates: its inner loops relax at k_inner m_hat/m and
/// k_inner I_hat/I, its kinematic law at about k_rho and k_alpha + k_rho.
pub fn polar_modes(
    k_inner: f64,
    m_ratio: f64,
    inertia_ratio: f64,
    k_rho: f64,
    k_alpha: f64,
) -> [Mode; 4] {
    let real = |column, value, equation, rate: f64| Mode {
        column,
        value,
        equation,
        lambda: Complex::new(-rate, 0.0),
    };
    [
        real(
            "k_inner",
            k_inner,
            "v' = k_inner m_hat/m (v_ref - v)",
            k_inner * m_ratio,
        ),
        real(
            "k_inner",
            k_inner,
            "w' = k_inner inertia_hat/inertia (w_ref - w)",
            k_inner * inertia_ratio,
        ),
        real("k_rho", k_rho, "rho' = -k_rho rho", k_rho),
        real(
            "k_alpha",
            k_alpha,
            "alpha' = -(k_alpha + k_rho) alpha",
            k_alpha + k_rho,
        ),
    ]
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

/// The mode that RK4 at step dt amplifies (|R(lambda dt)| > 1), if any, as (column, value,
/// reason) for the refusal; the worst one where several are.
pub fn unstable(modes: &[Mode], dt: f64) -> Option<(&'static str, f64, String)> {
    let gain = |m: &Mode| rk4_gain(m.lambda * dt);
    let worst = modes.iter().max_by(|a, b| gain(a).total_cmp(&gain(b)))?;
    (gain(worst) > 1.0).then(|| {
        let reason = format!(
            "with dt = {dt} the loop {} (|lambda| = {:.4} rad/s) is outside RK4's stability region \
             (dt*|lambda| = {:.3}, |R| = {:.4} > 1); needs dt < {:.4e}",
            worst.equation,
            worst.lambda.norm(),
            dt * worst.lambda.norm(),
            gain(worst),
            largest_stable_step(worst.lambda),
        );
        (worst.column, worst.value, reason)
    })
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
