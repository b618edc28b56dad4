//! Event location inside an RK4 step (docs/semantics.md, "Switching instants"): the step's dense
//! output (the cubic Hermite interpolant of its two end states and derivatives) and a bracketing
//! root finder (Illinois), which together give the instant at which a condition of the
//! supervisor, or the level set's boundary, is crossed within the step. The run then splits the
//! step there, as DifferentialEquations.jl's ContinuousCallback and MPGOS do.

use crate::model::State;

/// When the supervisor may switch and when t_enter is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Switching {
    /// At the located instant inside the step where the conditions came to hold (the
    /// continuous-time supervisor of Theorem 1).
    Event,
    /// At the step's end, on the grid t_k (a sampled-data supervisor running every dt).
    Grid,
}

impl Switching {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "event" => Some(Self::Event),
            "grid" => Some(Self::Grid),
            _ => None,
        }
    }
}

/// The cubic Hermite interpolant of one step of length h: the states s0, s1 and their
/// derivatives f0, f1 at the two ends. Its error is O(h^4), below RK4's local O(h^5) only by a
/// factor h, so the instants it locates converge at the run's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hermite {
    pub s0: State,
    pub f0: State,
    pub s1: State,
    pub f1: State,
    pub h: f64,
}

impl Hermite {
    /// The interpolated state at tau in [0, h] (time from the step's start).
    pub fn at(&self, tau: f64) -> State {
        let u = tau / self.h;
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        self.s0 * h00 + self.f0 * (h10 * self.h) + self.s1 * h01 + self.f1 * (h11 * self.h)
    }
}

/// Relative width (to the step) at which a bracket counts as closed: a few ulp of the step, far
/// below the O(dt^4) error of the trajectory itself.
pub const TOLERANCE: f64 = 8.0 * f64::EPSILON;

/// The crossing of g from false (g > 0) at `a` to true (g <= 0) at `b`, by the Illinois variant
/// of regula falsi (superlinear, and never leaving the bracket). Returns the end of the final
/// bracket where g holds (g <= 0), so that a condition located here is true at the instant
/// returned. `width` is the bracket width at which to stop.
pub fn crossing(g: impl Fn(f64) -> f64, a: f64, b: f64, width: f64) -> f64 {
    let (mut a, mut b) = (a, b);
    let (mut ga, mut gb) = (g(a), g(b));
    if !(ga > 0.0) {
        return a; // holds already at the start
    }
    if !(gb <= 0.0) {
        return b; // the caller saw it hold at b; a NaN here leaves the instant at the step's end
    }
    // which end moved last: Illinois halves the stale end's value when one end sticks
    let mut side = 0i8;
    let mut slow = 0u8;
    for _ in 0..200 {
        if b - a <= width || gb == 0.0 {
            break;
        }
        let secant = b - gb * (b - a) / (gb - ga);
        // a secant step that rounds onto an end (or is not a number) bisects instead, and so
        // does every step after two that did not halve the bracket (a multiple root, where
        // Illinois is only linear): at most twice bisection's count of evaluations
        let c = if secant > a && secant < b && slow < 2 {
            secant
        } else {
            slow = 0;
            0.5 * (a + b)
        };
        let before = b - a;
        let gc = g(c);
        // a NaN counts as holding: the bracket still closes on a true end
        if !(gc > 0.0) {
            b = c;
            gb = if gc.is_nan() { 0.0 } else { gc };
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
        slow = if b - a > 0.5 * before { slow + 1 } else { 0 };
    }
    b
}

/// The first instant in [0, h] at which every condition holds, knowing that each holds at h
/// (`g_j(h) <= 0`): the latest of their crossings, each located on its own (a condition that
/// holds at 0 crosses at 0).
pub fn onset(conditions: &[&dyn Fn(f64) -> f64], h: f64) -> f64 {
    conditions
        .iter()
        .map(|g| crossing(g, 0.0, h, TOLERANCE * h))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth curve with known derivative: s_j(t) = sin((j + 1) t + j).
    fn curve(t: f64) -> (State, State) {
        (
            State::from_fn(|j, _| ((j + 1) as f64 * t + j as f64).sin()),
            State::from_fn(|j, _| (j + 1) as f64 * ((j + 1) as f64 * t + j as f64).cos()),
        )
    }

    fn interpolant(t0: f64, h: f64) -> Hermite {
        let ((s0, f0), (s1, f1)) = (curve(t0), curve(t0 + h));
        Hermite { s0, f0, s1, f1, h }
    }

    /// The Hermite interpolant reproduces its end data exactly and its error inside the step
    /// falls as h^4 (a ratio of 16 per halving of h).
    #[test]
    fn hermite_error_falls_as_h_to_the_fourth() {
        let error = |h: f64| {
            let p = interpolant(0.3, h);
            (1..10)
                .map(|i| {
                    let tau = h * i as f64 / 10.0;
                    (p.at(tau) - curve(0.3 + tau).0).amax()
                })
                .fold(0.0, f64::max)
        };
        let p = interpolant(0.3, 0.1);
        assert_eq!(p.at(0.0), p.s0);
        assert!((p.at(0.1) - p.s1).amax() < 1e-15);
        for h in [0.02, 0.01, 0.005] {
            let ratio = error(h) / error(h / 2.0);
            assert!((14.0..18.0).contains(&ratio), "h = {h}: ratio {ratio}");
        }
    }

    /// The root finder closes the bracket to the tolerance, returns the side where the
    /// condition holds, and does so in few evaluations where regula falsi alone sticks (a convex
    /// g), and in at most twice bisection's at a triple root.
    #[test]
    fn illinois_finds_the_crossing_from_the_true_side() {
        use std::cell::Cell;
        let root = 0.000_371_234_567;
        // (name, g, evaluations allowed): bisection needs 49 halvings to the tolerance
        let triple = 2 * 49 + 10;
        let cases: [(&str, Box<dyn Fn(f64) -> f64>, usize); 4] = [
            ("linear", Box::new(move |t| root - t), 10),
            (
                "convex",
                Box::new(move |t| (1e4 * (root - t)).exp() - 1.0),
                40,
            ),
            ("triple root", Box::new(move |t| (root - t).powi(3)), triple),
            (
                "flat triple root",
                Box::new(move |t| (1e3 * (root - t)).tanh().powi(3)),
                triple,
            ),
        ];
        let h = 1e-3;
        for (name, g, budget) in cases {
            let calls = Cell::new(0);
            let t = crossing(
                |t| {
                    calls.set(calls.get() + 1);
                    g(t)
                },
                0.0,
                h,
                TOLERANCE * h,
            );
            assert!(g(t) <= 0.0, "{name}: the condition must hold at {t}");
            assert!(
                (t - root).abs() <= 2.0 * TOLERANCE * h,
                "{name}: {t} vs {root}"
            );
            assert!(calls.get() <= budget, "{name}: {} evaluations", calls.get());
        }
    }

    /// A condition that holds at the start crosses at the start; a conjunction begins where its
    /// last condition comes to hold.
    #[test]
    fn a_conjunction_begins_at_its_last_crossing() {
        let h = 2e-3;
        let first = |t: f64| 5e-4 - t;
        let last = |t: f64| 1.5e-3 - t;
        let always = |_: f64| -1.0;
        let at = onset(&[&first, &last, &always], h);
        assert!((at - 1.5e-3).abs() <= 2.0 * TOLERANCE * h);
        assert_eq!(onset(&[&always], h), 0.0);
        assert_eq!(crossing(|_| f64::NAN, 0.0, h, 0.0), 0.0);
    }
}
