//! Theorem 1's claims as one run measures them, step by step and switch by switch: the switch
//! counts, the entry into L_{delta_o^2} (Proposition 1), phi_v decreasing from switch to switch
//! outside it, the premise (conditions 1)-2) on the true state) at every switch, and the smallest
//! ratio of (13). One `Claims` per robot or per team: the run decides when a switch happens and
//! what it measured there; this is where what it means for the claims is kept.

use crate::status::Status;

/// What the claims see of one switch (docs/semantics.md, "Switch log").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    pub t: f64,
    /// phi_v at the switch, of the true state.
    pub phi: f64,
    /// dist((x, y), M_new) / sqrt(phi_v), the measured side of (13).
    pub ratio: f64,
    /// Conditions 1) and 2) held on the true state.
    pub premise: bool,
    /// kappa_v of the true state.
    pub kappa_v: f64,
    /// min(1 - kappa_v/kappa_max, 1 - dist/delta_m) on the true state, the premise's slack;
    /// -inf where either is NaN (kappa_max NaN: c_m unknown).
    pub slack: f64,
    /// phi_v / delta_o^2 - 1 where the new signal is 1 (only such a switch can happen inside L,
    /// by 3) b)); +inf otherwise.
    pub rel_to_1: f64,
}

impl Switch {
    /// A switch to `sigma` at t, from what a run measured there on the true state: phi_v,
    /// kappa_v, dist((x, y), M_old), the ratio of (13), and the supervisor's constants.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn measured(
        t: f64,
        sigma: u8,
        (phi, kappa_v, dist, ratio): (f64, f64, f64, f64),
        premise: bool,
        kappa_max: f64,
        delta_m: f64,
        level: f64,
    ) -> Self {
        Self {
            t,
            phi,
            ratio,
            premise,
            kappa_v,
            slack: premise_slack(kappa_v, kappa_max, dist, delta_m),
            rel_to_1: if sigma == 1 {
                phi / level - 1.0
            } else {
                f64::INFINITY
            },
        }
    }
}

/// Signed margins of the claims (docs/semantics.md, "Margins"): zero on the claim's boundary,
/// negative where it failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Least drop / (|drop| + kappa_v(t_i)) of phi_v between consecutive switches outside L; 1 if none.
    pub phi_decreasing: f64,
    /// Second smallest phi_v / delta_o^2 - 1 over the switches to sigma = 1; inf if fewer than two.
    pub at_most_one_inside: f64,
    /// Least premise slack over the switches; inf if none, NaN where kappa_max is NaN.
    pub premise: f64,
    /// 1 - phi_v(t_end)/delta_o^2.
    pub entered: f64,
    /// ratio_min / c_m - 1; inf with no switch outside L.
    pub ratio: f64,
}

/// The claims' measurements so far, and the log of the first switches (entries of type R).
#[derive(Debug, Clone, PartialEq)]
pub struct Claims<R> {
    inside: bool,
    t_enter: f64,
    n_switch: u64,
    n_switch_inside: u64,
    t_last_switch: f64,
    phi_last_outside: f64,
    phi_decreasing: bool,
    premise_all: bool,
    ratio_min: f64,
    /// kappa_v at the last switch outside L, and the margins kept switch by switch.
    kappa_last_outside: f64,
    margin_decrease: f64,
    lowest_to_1: [f64; 2],
    margin_premise: f64,
    log: Vec<R>,
    log_cap: usize,
}

/// The claims' summary of a finished run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    pub n_switch: u64,
    pub n_switch_inside: u64,
    pub t_last_switch: f64,
    /// Start of the final stay in L_{delta_o^2}; NaN if the run ends outside it or did not end
    /// [`Status::Ok`]-like (diverged, collided).
    pub t_enter: f64,
    pub phi_decreasing: bool,
    pub premise_all: bool,
    pub ratio_min: f64,
    /// The margins of phi_decreasing, at_most_one_inside and premise_all ([`Margins`]).
    pub margin_phi_decreasing: f64,
    pub margin_at_most_one_inside: f64,
    pub margin_premise: f64,
}

/// The slack of conditions 1)-2), min(1 - kappa_v/kappa_max, 1 - dist/delta_m); -inf where
/// either is NaN, which the summary reports as NaN.
#[inline]
pub fn premise_slack(kappa_v: f64, kappa_max: f64, dist: f64, delta_m: f64) -> f64 {
    let (a, b) = (1.0 - kappa_v / kappa_max, 1.0 - dist / delta_m);
    if a.is_nan() || b.is_nan() {
        f64::NEG_INFINITY
    } else {
        a.min(b)
    }
}

impl<R> Claims<R> {
    /// A run that starts inside L_{delta_o^2} or not, logging at most `log_cap` switches.
    pub fn new(inside: bool, log_cap: usize) -> Self {
        Self {
            inside,
            t_enter: if inside { 0.0 } else { f64::NAN },
            n_switch: 0,
            n_switch_inside: 0,
            t_last_switch: f64::NAN,
            phi_last_outside: f64::INFINITY,
            phi_decreasing: true,
            premise_all: true,
            ratio_min: f64::NAN,
            kappa_last_outside: f64::NAN,
            margin_decrease: 1.0,
            lowest_to_1: [f64::INFINITY; 2],
            margin_premise: f64::INFINITY,
            log: Vec::new(),
            log_cap,
        }
    }

    /// Whether the last state seen was in L_{delta_o^2}.
    #[inline(always)]
    pub fn inside(&self) -> bool {
        self.inside
    }

    /// The state at t is in L_{delta_o^2} or not; a run calls this at every state, or only where
    /// `inside` differs from [`Claims::inside`] (the same result, and a cheaper loop).
    #[inline(always)]
    pub fn on_step(&mut self, t: f64, inside: bool) {
        if inside != self.inside {
            self.on_cross(t, inside);
        }
    }

    /// The state entered (or left) L_{delta_o^2} at t: the final stay starts at its last entry.
    pub fn on_cross(&mut self, t: f64, inside: bool) {
        self.inside = inside;
        self.t_enter = if inside { t } else { f64::NAN };
    }

    /// A switch, after [`Claims::on_step`] of its state; `record(i)` makes the log's entry of
    /// the i-th switch (1-based), called only while the log has room.
    pub fn on_switch(&mut self, at: Switch, record: impl FnOnce(u64) -> R) {
        self.n_switch += 1;
        self.t_last_switch = at.t;
        self.premise_all &= at.premise;
        self.margin_premise = self.margin_premise.min(at.slack);
        let [low, high] = self.lowest_to_1;
        self.lowest_to_1 = if at.rel_to_1 < low {
            [at.rel_to_1, low]
        } else {
            [low, high.min(at.rel_to_1)]
        };
        if !self.inside && self.phi_last_outside.is_finite() {
            let drop = self.phi_last_outside - at.phi;
            let scale = drop.abs() + self.kappa_last_outside;
            let share = if scale > 0.0 { drop / scale } else { 0.0 };
            self.margin_decrease = self.margin_decrease.min(share);
        }
        if self.inside {
            self.n_switch_inside += 1;
        } else {
            self.kappa_last_outside = at.kappa_v;
            // Theorem 1: phi_v(t_i) decreases strictly from switch to switch outside the target
            self.phi_decreasing &= at.phi < self.phi_last_outside;
            self.phi_last_outside = at.phi;
            self.ratio_min = self.ratio_min.min(at.ratio);
        }
        if self.log.len() < self.log_cap {
            self.log.push(record(self.n_switch));
        }
    }

    /// The summary of a run that ended with `status`, and the switch log.
    pub fn finish(self, status: Status) -> (Verdict, Vec<R>) {
        let verdict = Verdict {
            n_switch: self.n_switch,
            n_switch_inside: self.n_switch_inside,
            t_last_switch: self.t_last_switch,
            t_enter: match status {
                Status::Ok | Status::Inaccurate => self.t_enter,
                Status::Diverged | Status::Collided => f64::NAN,
            },
            phi_decreasing: self.phi_decreasing,
            premise_all: self.premise_all,
            ratio_min: self.ratio_min,
            margin_phi_decreasing: self.margin_decrease,
            margin_at_most_one_inside: self.lowest_to_1[1],
            margin_premise: if self.margin_premise == f64::NEG_INFINITY {
                f64::NAN
            } else {
                self.margin_premise
            },
        };
        (verdict, self.log)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn switch(t: f64, phi: f64, ratio: f64, premise: bool) -> Switch {
        Switch {
            t,
            phi,
            ratio,
            premise,
            kappa_v: 0.0,
            slack: if premise { 0.5 } else { -0.5 },
            rel_to_1: f64::INFINITY,
        }
    }

    #[test]
    fn phi_decreasing_is_judged_on_the_switches_outside_the_target_only() {
        let mut claims = Claims::<u64>::new(false, 2);
        claims.on_switch(switch(1.0, 4.0, 0.5, true), |i| i);
        claims.on_switch(switch(2.0, 3.0, 0.25, true), |i| i);
        claims.on_step(2.5, true);
        // inside: a larger phi_v does not count against the claim, nor does its ratio
        claims.on_switch(switch(3.0, 3.5, 0.01, false), |i| i);
        let (verdict, log) = claims.finish(Status::Ok);
        assert_eq!((verdict.n_switch, verdict.n_switch_inside), (3, 1));
        assert!(verdict.phi_decreasing);
        assert!(!verdict.premise_all);
        assert_eq!(verdict.ratio_min, 0.25);
        assert_eq!((verdict.t_enter, verdict.t_last_switch), (2.5, 3.0));
        assert_eq!(log, vec![1, 2]); // the cap
    }

    #[test]
    fn a_rise_of_phi_between_switches_outside_breaks_the_claim() {
        let mut claims = Claims::<()>::new(false, 0);
        claims.on_switch(switch(1.0, 4.0, 0.5, true), |_| ());
        claims.on_switch(switch(2.0, 4.0, 0.5, true), |_| ());
        assert!(!claims.finish(Status::Ok).0.phi_decreasing);
    }

    #[test]
    fn t_enter_is_the_start_of_the_final_stay_and_nan_for_a_run_that_stopped() {
        let mut claims = Claims::<()>::new(true, 0);
        claims.on_step(1.0, false);
        claims.on_step(2.0, true);
        claims.on_step(3.0, true);
        assert_eq!(claims.clone().finish(Status::Inaccurate).0.t_enter, 2.0);
        assert!(claims.finish(Status::Diverged).0.t_enter.is_nan());
        assert_eq!(Claims::<()>::new(true, 0).finish(Status::Ok).0.t_enter, 0.0);
    }
}
