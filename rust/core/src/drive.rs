//! What the plant of a pack receives: the controller (the switching law (6) or the baseline) on
//! the measured state, through the wheels' torque limit, held by the sampler where the control
//! is sampled. Each option is skipped for a pack that does not use it, so a plain run computes
//! exactly what ControlLaw::closed_loop does.

use nalgebra::Vector2;

use crate::actuator::Wheels;
use crate::baseline::PolarLaw;
use crate::control::ControlLaw;
use crate::integrator::{HeadingField, rk4_step_by, rk4_step_from};
use crate::model::{Plant, State, THETA, V, W};
use crate::potential::Potential;
use crate::real::{Lanes, Real, turn};
use crate::rotating::Turn;

/// Which options some robot of the pack uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    pub noisy: bool,
    pub sampled: bool,
    pub saturating: bool,
}

/// The controller of a pack: only the chosen law is built (one arm per
/// [`crate::controller::Controller`]).
#[derive(Debug, Clone, Copy)]
pub enum Law<'a, const L: usize, P> {
    Switching(&'a ControlLaw<Lanes<L>, P>),
    Polar(&'a PolarLaw<Lanes<L>>),
}

impl<const L: usize, P: Potential<Lanes<L>>> Law<'_, L, P> {
    /// u = (u_v, u_w) at the measured state y, whose heading is `heading` = (sin, cos).
    #[inline(always)]
    fn u(
        &self,
        y: &State<Lanes<L>>,
        theta_sigma: Lanes<L>,
        heading: (Lanes<L>, Lanes<L>),
    ) -> Vector2<Lanes<L>> {
        match self {
            Law::Switching(law) => law.u_with(y, theta_sigma, heading),
            Law::Polar(law) => law.u(y),
        }
    }

    /// The dissipation rate of the law's damping, which the energy balance integrates; the
    /// baseline's lanes are not checked, so it has none to report.
    #[inline(always)]
    fn rate(&self, z: &State<Lanes<L>>) -> Lanes<L> {
        match self {
            Law::Switching(law) => {
                let g = &law.gains;
                g.b * z[V] * z[V] + g.b_w * z[W] * z[W]
            }
            Law::Polar(_) => Lanes::splat(0.0),
        }
    }
}

/// The closed loop of a pack over one RK4 step.
#[derive(Debug, Clone, Copy)]
pub struct Drive<'a, const L: usize, P> {
    pub plant: Plant<Lanes<L>>,
    pub law: Law<'a, L, P>,
    pub wheels: &'a Wheels<Lanes<L>>,
    pub options: Options,
    pub theta_sigma: Lanes<L>,
    /// The measurement error, held over the step.
    pub error: State<Lanes<L>>,
    /// Lanes whose control is sampled, and the input they hold.
    pub sampled: [bool; L],
    pub held: Vector2<Lanes<L>>,
}

impl<const L: usize, P: Potential<Lanes<L>>> Drive<'_, L, P> {
    /// The controller's output at state z (as measured), through the wheels, ignoring the hold;
    /// `heading` is (sin, cos) of z's theta.
    #[inline(always)]
    pub fn control(&self, z: &State<Lanes<L>>, heading: (Lanes<L>, Lanes<L>)) -> Vector2<Lanes<L>> {
        self.control_to(z, heading, self.theta_sigma)
    }

    /// [`Drive::control`] with the heading pulled to `theta_sigma`.
    #[inline(always)]
    fn control_to(
        &self,
        z: &State<Lanes<L>>,
        heading: (Lanes<L>, Lanes<L>),
        theta_sigma: Lanes<L>,
    ) -> Vector2<Lanes<L>> {
        let (measured, seen) = if self.options.noisy {
            // the measured heading is z's turned through its error: a noiseless lane of a noisy
            // pack sees exactly what it would alone
            let y = z + self.error;
            (y, turn(heading, self.error[THETA], y[THETA]))
        } else {
            (*z, heading)
        };
        let u = self.law.u(&measured, theta_sigma, seen);
        if self.options.saturating {
            self.wheels.saturate(u)
        } else {
            u
        }
    }

    /// The input the plant receives at state z, whose heading is `heading` = (sin, cos).
    #[inline(always)]
    pub fn input(&self, z: &State<Lanes<L>>, heading: (Lanes<L>, Lanes<L>)) -> Vector2<Lanes<L>> {
        self.input_to(z, heading, self.theta_sigma)
    }

    /// [`Drive::input`] with the heading pulled to `theta_sigma`.
    #[inline(always)]
    pub fn input_to(
        &self,
        z: &State<Lanes<L>>,
        heading: (Lanes<L>, Lanes<L>),
        theta_sigma: Lanes<L>,
    ) -> Vector2<Lanes<L>> {
        let u = self.control_to(z, heading, theta_sigma);
        if self.options.sampled {
            let pick = |j: usize| Lanes::select(self.sampled, self.held[j], u[j]);
            Vector2::new(pick(0), pick(1))
        } else {
            u
        }
    }

    /// Sampled lanes (of the first n) at their instants take the controller's output at s as
    /// their new held input.
    #[inline(always)]
    pub fn resample(&mut self, s: &State<Lanes<L>>, instant: &[bool; L], n: usize) {
        let due = |i: usize| self.sampled[i] && instant[i];
        if !(0..n).any(due) {
            return;
        }
        let u = self.control(s, s[THETA].sin_cos());
        for i in (0..n).filter(|&i| due(i)) {
            self.held[0].0[i] = u[0].0[i];
            self.held[1].0[i] = u[1].0[i];
        }
    }

    /// The first RK4 stage, the input behind it (for the effort) and (sin, cos) of s's heading.
    #[inline(always)]
    pub fn first_stage(&self, s: &State<Lanes<L>>) -> FirstStage<L> {
        let heading = s[THETA].sin_cos();
        let u = self.input(s, heading);
        (self.plant.derivative_with(s, u, heading), u, heading)
    }
}

/// What [`Drive::first_stage`] returns: k1, u and (sin, cos) of theta.
pub type FirstStage<const L: usize> = (State<Lanes<L>>, Vector2<Lanes<L>>, (Lanes<L>, Lanes<L>));

impl<const L: usize, P: Potential<Lanes<L>>> HeadingField<Lanes<L>> for Drive<'_, L, P> {
    #[inline(always)]
    fn eval_with(&self, z: &State<Lanes<L>>, heading: (Lanes<L>, Lanes<L>)) -> State<Lanes<L>> {
        let u = self.input(z, heading);
        self.plant.derivative_with(z, u, heading)
    }

    /// The dissipation b v^2 + b_w w^2 of (6)'s damping: what (10) and its w twin lose.
    #[inline(always)]
    fn rate(&self, z: &State<Lanes<L>>) -> Lanes<L> {
        self.law.rate(z)
    }
}

/// A pack's drive over one step in which theta_sigma turns (the rotating supervisor,
/// rotating.rs): every RK4 stage pulls the heading to theta_ref at the stage's own time. A
/// wrapper of its own, so that the held reference of the switching supervisors runs the very
/// code it ran before.
pub struct Turning<'a, 'b, const L: usize, P> {
    pub drive: &'a Drive<'b, L, P>,
    pub turn: Turn<L>,
    /// The spring k_w of (6), on which the turning reference does work.
    pub k_w: Lanes<L>,
}

impl<const L: usize, P: Potential<Lanes<L>>> Turning<'_, '_, L, P> {
    /// The first RK4 stage (at the step's start), as [`Drive::first_stage`].
    #[inline(always)]
    pub fn first_stage(&self, s: &State<Lanes<L>>) -> FirstStage<L> {
        let heading = s[THETA].sin_cos();
        let u = self
            .drive
            .input_to(s, heading, self.turn.at(Lanes::splat(0.0)));
        (self.drive.plant.derivative_with(s, u, heading), u, heading)
    }

    /// One step of length dt: the state at its end, the dissipation less the reference's work
    /// over it, and the effort's increment. A lane whose reference halts strictly inside the
    /// step takes it in two RK4 pieces split at the halt, which is known in closed form, so that
    /// no stage straddles theta_ref's kink (docs/semantics.md, "The rotating supervisor").
    #[inline(always)]
    pub fn step(&self, s: &State<Lanes<L>>, dt: f64) -> (State<Lanes<L>>, Lanes<L>, Lanes<L>) {
        let (h, halting) = self.turn.halt_within(dt);
        let mut any = false;
        for &a in &halting {
            any |= a; // a plain loop: no closure on the rotating lanes' step
        }
        if !any {
            let (k1, u1, heading) = self.first_stage(s);
            let (next, lost) = rk4_step_from(self, s, heading, k1, dt);
            return (next, lost, (u1[0] * u1[0] + u1[1] * u1[1]) * dt);
        }
        let up = Turning {
            turn: self.turn.until_halt(halting),
            ..*self
        };
        let (k1, u1, heading) = up.first_stage(s);
        let h1 = Lanes(h);
        let (mid, lost1) = rk4_step_by(&up, s, heading, k1, h1);
        let on = Turning {
            turn: self.turn.from_halt(h, dt),
            ..*self
        };
        let (k2, u2, heading2) = on.first_stage(&mid);
        let h2 = Lanes::splat(dt) - h1;
        let (end, lost2) = rk4_step_by(&on, &mid, heading2, k2, h2);
        // the unsplit lanes keep their one step of dt (h1 = dt there: the same operations)
        let cut: [bool; L] = std::array::from_fn(|i| h[i] < dt);
        let next = State::from_fn(|j, _| Lanes::select(cut, end[j], mid[j]));
        let lost = Lanes::select(cut, lost1 + lost2, lost1);
        let effort1 = (u1[0] * u1[0] + u1[1] * u1[1]) * h1;
        let effort2 = (u2[0] * u2[0] + u2[1] * u2[1]) * h2;
        (next, lost, Lanes::select(cut, effort1 + effort2, effort1))
    }
}

impl<const L: usize, P: Potential<Lanes<L>>> HeadingField<Lanes<L>> for Turning<'_, '_, L, P> {
    /// The field at the step's start.
    #[inline(always)]
    fn eval_with(&self, z: &State<Lanes<L>>, heading: (Lanes<L>, Lanes<L>)) -> State<Lanes<L>> {
        self.eval_at(z, heading, Lanes::splat(0.0))
    }

    #[inline(always)]
    fn eval_at(
        &self,
        z: &State<Lanes<L>>,
        heading: (Lanes<L>, Lanes<L>),
        tau: Lanes<L>,
    ) -> State<Lanes<L>> {
        let u = self.drive.input_to(z, heading, self.turn.at(tau));
        self.drive.plant.derivative_with(z, u, heading)
    }

    #[inline(always)]
    fn rate(&self, z: &State<Lanes<L>>) -> Lanes<L> {
        self.rate_at(z, Lanes::splat(0.0))
    }

    /// The dissipation less the work of the turning reference on the spring:
    /// d/dt k_w/2 (theta - theta_ref)^2 = -k_w (theta - theta_ref) theta_ref' at fixed theta, so
    /// E + the integral of this rate stays constant (docs/semantics.md, "Energy balance").
    #[inline(always)]
    fn rate_at(&self, z: &State<Lanes<L>>, tau: Lanes<L>) -> Lanes<L> {
        let error = z[THETA] - self.turn.at(tau);
        self.drive.rate(z) + self.k_w * error * self.turn.slope(tau)
    }
}
