//! The energy balance of a pack's run, lane by lane (docs/semantics.md, "Energy balance"):
//! between switches kappa + phi_v + k_w/2 (theta - theta_sigma)^2 plus what the damping
//! dissipated is constant (passivity (3) under (6), with or without the decoupling term and with
//! any estimates in it), so its drift measures the integration error. Noise, saturation, sampled
//! control and the baseline change the input, so their lanes are not checked.

use crate::model::{State, THETA, W};
use crate::real::{Lanes, Real};

/// The energy balance's tolerance, relative to the energy at the start of the segment between
/// switches. Measured drifts (they fall as dt^4): the cross-check robots below 1e-11 at
/// dt = 1e-3 and 2e-10 at 2e-3; the fig4 preset 2.5e-6 at 1e-3, 3.7e-5 at 2e-3, 1.1e-3 at
/// 5e-3 (flagged) and 8.4 at 0.019 (34 switches instead of 36); the default sweep's stiffer
/// robots up to 4.9e-5 at 1e-3.
pub const ENERGY_TOLERANCE: f64 = 1e-3;

/// The balance of L lanes: its value at the start of each lane's segment, what was dissipated
/// since t = 0, and the largest drift seen.
#[derive(Debug, Clone, Copy)]
pub struct Balance<const L: usize> {
    inertia: Lanes<L>,
    k_w: Lanes<L>,
    checked: [bool; L],
    /// The integral of the dissipation rate b v^2 + b_w w^2 since t = 0.
    pub dissipated: Lanes<L>,
    start: Lanes<L>,
    /// 1 / the energy at the start of the segment (0 where it is not positive).
    per_energy: [f64; L],
    drift_max: [f64; L],
    t_broken: [f64; L],
}

#[inline(always)]
fn inverse(e: f64) -> f64 {
    if e > 0.0 { 1.0 / e } else { 0.0 }
}

impl<const L: usize> Balance<L> {
    /// The balance of a run, before its first segment begins ([`Balance::rebase`] at t = 0).
    pub fn new(inertia: Lanes<L>, k_w: Lanes<L>, checked: [bool; L]) -> Self {
        Self {
            inertia,
            k_w,
            checked,
            dissipated: Lanes::splat(0.0),
            start: Lanes::splat(0.0),
            per_energy: [0.0; L],
            drift_max: [0.0; L],
            t_broken: [f64::NAN; L],
        }
    }

    /// E = kappa + phi_v + k_w/2 (theta - theta_sigma)^2, from the kappa_v and phi_v the step
    /// computes anyway.
    #[inline(always)]
    pub fn energy(
        &self,
        s: &State<Lanes<L>>,
        kappa_v: Lanes<L>,
        phi: Lanes<L>,
        theta_sigma: Lanes<L>,
    ) -> Lanes<L> {
        let e = s[THETA] - theta_sigma;
        kappa_v + self.inertia * s[W] * s[W] * 0.5 + phi + self.k_w * e * e * 0.5
    }

    /// Each lane's drift of the balance since its segment began, relative to the energy then.
    #[inline(always)]
    pub fn drift(&self, energy: Lanes<L>) -> [f64; L] {
        let drift = energy + self.dissipated - self.start;
        std::array::from_fn(|i| drift.0[i].abs() * self.per_energy[i])
    }

    /// Lane i's drift after a step it is still running: kept if the largest, and whether it
    /// breaks the tolerance for the first time (then [`Balance::breaks`] records when).
    #[inline(always)]
    pub fn track(&mut self, i: usize, counted: bool, drift: f64) -> bool {
        // a plain select, not f64::max (whose NaN rule costs a compare and a blend more)
        self.drift_max[i] = if counted & (drift > self.drift_max[i]) {
            drift
        } else {
            self.drift_max[i]
        };
        counted & self.breaking(i, drift)
    }

    /// Lane i's drift after a step that was redone (split at a switch): the largest drift is
    /// again `before` (what it was before the step) and then tracks `drift`, the redone step's.
    #[inline(always)]
    pub fn retrack(&mut self, i: usize, before: f64, counted: bool, drift: f64) {
        self.drift_max[i] = before;
        self.track(i, counted, drift);
    }

    /// Each lane's largest drift so far.
    #[inline(always)]
    pub fn drift_max(&self) -> [f64; L] {
        self.drift_max
    }

    /// Whether lane i's drift breaks the tolerance for the first time.
    #[inline(always)]
    pub fn breaking(&self, i: usize, drift: f64) -> bool {
        self.checked[i] & !self.broken(i) & (drift > ENERGY_TOLERANCE)
    }

    /// Lane i broke the tolerance at t.
    #[inline(always)]
    pub fn breaks(&mut self, i: usize, t: f64) {
        self.t_broken[i] = t;
    }

    #[inline(always)]
    fn broken(&self, i: usize) -> bool {
        !self.t_broken[i].is_nan()
    }

    /// A segment of lane i begins (at t = 0, and at each switch), with energy `energy` (with
    /// the new signal's theta_sigma).
    #[inline(always)]
    pub fn rebase(&mut self, i: usize, energy: f64) {
        self.start.0[i] = energy + self.dissipated.0[i];
        self.per_energy[i] = inverse(energy);
    }

    /// Lane i's summary: the largest drift (NaN where not checked), and the time of the first
    /// step that broke the tolerance (NaN if none did).
    #[inline(always)]
    pub fn summary(&self, i: usize) -> (f64, f64) {
        let drift = if self.checked[i] {
            self.drift_max[i]
        } else {
            f64::NAN
        };
        (drift, self.t_broken[i])
    }
}
