//! The switching supervisor: conditions 1)-3) of Theorem 1, the dwell-time practice of the
//! paper's simulations (Sec. IV), or the strict rule that adds condition 4)
//! (docs/falsification.md), deciding after each step whether sigma flips; or, instead of
//! switching, the rotating reference of the end of Sec. IV (rotating.rs).

/// Which switching rule runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupervisorKind {
    /// Conditions 1), 2) and 3) of Theorem 1, plus the dwell.
    Theorem,
    /// Condition 3) and the dwell only.
    Dwell,
    /// Conditions 1)-3), the dwell and 4): kappa_v + phi_v < phi_v(t_last), which makes phi_v
    /// strictly decrease from switch to switch without Lemma 1 (docs/falsification.md).
    Strict,
}

impl SupervisorKind {
    /// Every rule, in the order their names are listed (exported to Python once, by the binding).
    pub const ALL: [SupervisorKind; 3] = [
        SupervisorKind::Theorem,
        SupervisorKind::Dwell,
        SupervisorKind::Strict,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SupervisorKind::Theorem => "theorem",
            SupervisorKind::Dwell => "dwell",
            SupervisorKind::Strict => "strict",
        }
    }

    /// Whether conditions 1)-2) gate the switch (and so c_m is needed).
    pub fn premised(self) -> bool {
        self != SupervisorKind::Dwell
    }

    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The names of [`SupervisorKind::ALL`].
    pub fn names() -> Vec<&'static str> {
        Self::ALL.map(Self::name).to_vec()
    }
}

/// How the spring reference theta_sigma of (6) moves: switched between theta_1 and theta_2 by
/// a [`SupervisorKind`], or turning (rotating.rs). Kept apart from the switching rules, which the
/// team's supervisor shares: a rotating run has no switching rule to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    Switched,
    Rotating,
}

/// The name of the rotating supervisor, listed after the switching rules.
pub const ROTATING: &str = "rotating";

/// Every supervisor's name, as the binding exports them: the switching rules, then "rotating".
pub fn names() -> Vec<&'static str> {
    let mut names = SupervisorKind::names();
    names.push(ROTATING);
    names
}

/// A supervisor by name: its switching rule and how the reference moves. The rotating one takes
/// the dwell's rule for what it resolves of the robot (c_m is not needed) and never switches.
pub fn parse(name: &str) -> Option<(SupervisorKind, Reference)> {
    match name {
        ROTATING => Some((SupervisorKind::Dwell, Reference::Rotating)),
        _ => SupervisorKind::parse(name).map(|kind| (kind, Reference::Switched)),
    }
}

/// Where a switch is located inside a step, each condition is located just inside its bound, by
/// this fraction of the bound, not at equality (1) at kappa_v = (1 - LOCATE_INSIDE) kappa_max, 2) at
/// dist = (1 - LOCATE_INSIDE) delta_m, 3) a) at phi_v = (1 + LOCATE_INSIDE) delta_o^2, 4) at
/// kappa_v + phi_v = (1 - LOCATE_INSIDE) phi_v(t_last)): the dense output on which instants are
/// located differs from RK4's state there by O(dt^4) (phi_v by up to 1e-8 of delta_o^2 measured in
/// the falsification boxes), so at equality the switch's own state would miss a condition about half
/// the time, and the switch it takes is checked again on that state (docs/semantics.md).
pub const LOCATE_INSIDE: f64 = 1e-6;

/// The per-robot constants of the switching rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    pub kind: SupervisorKind,
    /// 2 b^2 c_m^2 delta_o^2 / m; NaN (condition 1 never holds) when c_m is unknown.
    pub kappa_max: f64,
    /// delta_o^2, the level of the target set L_{delta_o^2}.
    pub level: f64,
    pub delta_m: f64,
    /// The dwell in whole steps, round(tau_d / dt).
    pub n_d: u64,
}

/// What the supervisor saw at one step, and what it decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    pub switch: bool,
    /// Conditions 1) and 2) both held.
    pub premise: bool,
}

impl Supervisor {
    /// `steps_since` = k - k_last; `dist_old` = dist((x, y), M_sigma) for the current sigma.
    /// Teams keep no phi_v(t_last): the strict rule is not theirs (the binding refuses it).
    #[inline(always)]
    pub fn decide(
        &self,
        steps_since: u64,
        sigma: u8,
        phi_v: f64,
        kappa_v: f64,
        dist_old: f64,
    ) -> Decision {
        let dwelt = steps_since >= self.n_d;
        self.decide_dwelt(dwelt, sigma, phi_v, kappa_v, dist_old, f64::INFINITY)
    }

    /// [`Supervisor::decide`] with `dwelt` = whether the dwell has passed (a run that locates its
    /// switches counts the dwell in time, not in steps) and `phi_last` = phi_v as seen at the last
    /// switch (+inf before the first), for condition 4).
    #[inline(always)]
    pub fn decide_dwelt(
        &self,
        dwelt: bool,
        sigma: u8,
        phi_v: f64,
        kappa_v: f64,
        dist_old: f64,
        phi_last: f64,
    ) -> Decision {
        let slow = kappa_v <= self.kappa_max; // 1)
        let near = dist_old <= self.delta_m; // 2)
        let needed = (phi_v > self.level) | (sigma != 1); // 3a) or 3b)
        let descends = (kappa_v + phi_v < phi_last) | (self.kind != SupervisorKind::Strict); // 4)
        let premise = slow & near;
        // `&` and `|`, not `&&` and `||`: no branch, so a pack's lanes decide in SIMD
        let premised = self.kind.premised();
        let switch = ((premise & descends) | !premised) & needed & dwelt;
        Decision { switch, premise }
    }
}

/// The supervisors of a pack of L robots, lane by lane (structure of arrays, so that their
/// decisions vectorize).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackSupervisor<const L: usize> {
    pub kind: SupervisorKind,
    pub kappa_max: [f64; L],
    pub level: [f64; L],
    pub delta_m: [f64; L],
    pub n_d: [u64; L],
}

impl<const L: usize> PackSupervisor<L> {
    pub fn new(lanes: [Supervisor; L]) -> Self {
        Self {
            kind: lanes[0].kind,
            kappa_max: lanes.map(|s| s.kappa_max),
            level: lanes.map(|s| s.level),
            delta_m: lanes.map(|s| s.delta_m),
            n_d: lanes.map(|s| s.n_d),
        }
    }

    /// Lane i's supervisor.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Supervisor {
        Supervisor {
            kind: self.kind,
            kappa_max: self.kappa_max[i],
            level: self.level[i],
            delta_m: self.delta_m[i],
            n_d: self.n_d[i],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn supervisor(kind: SupervisorKind) -> Supervisor {
        Supervisor {
            kind,
            kappa_max: 10.0,
            level: 100.0,
            delta_m: 0.01,
            n_d: 0,
        }
    }

    /// Condition 4) of the strict rule: with 1)-3) holding, it switches only where
    /// kappa_v + phi_v is below phi_v at the last switch (strictly), and as Theorem 1's rule
    /// before the first switch; the theorem rule ignores phi_v(t_last).
    #[test]
    fn the_strict_rule_switches_only_below_phi_v_at_the_last_switch() {
        let (phi, kappa, dist) = (150.0, 5.0, 0.001);
        let strict = supervisor(SupervisorKind::Strict);
        let theorem = supervisor(SupervisorKind::Theorem);
        let decide =
            |s: Supervisor, last: f64| s.decide_dwelt(true, 2, phi, kappa, dist, last).switch;
        assert!(decide(strict, f64::INFINITY));
        assert!(decide(strict, 155.0 + 1e-9));
        assert!(
            !decide(strict, 155.0),
            "4) is strict: kappa_v + phi_v = phi_v(t_last)"
        );
        assert!(!decide(strict, 152.0));
        assert!(decide(theorem, 152.0));
        // 1) still gates it
        let fast = strict.decide_dwelt(true, 2, phi, 11.0, dist, f64::INFINITY);
        assert!(!fast.switch && !fast.premise);
        assert_eq!(
            SupervisorKind::parse("strict"),
            Some(SupervisorKind::Strict)
        );
    }
}
