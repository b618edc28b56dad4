//! Theorem 1's claims as one run measures them, step by step and switch by switch: the switch
//! counts, the entry into L_{delta_o^2} (Proposition 1), phi_v decreasing from switch to switch
//! outside it, the premise (conditions 1)-2) on the true state) at every switch, and the smallest
//! ratio of (13). One `Claims` per robot or per team: the run decides when a switch happens and
//! what it measured there; this is where what it means for the claims is kept.

use crate::run::Status;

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
        if self.inside {
            self.n_switch_inside += 1;
        } else {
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
