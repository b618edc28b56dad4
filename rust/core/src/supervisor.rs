//! The switching supervisor: conditions 1)-3) of Theorem 1, or the dwell-time practice of the
//! paper's simulations (Sec. IV), deciding after each step whether sigma flips; or, instead of
//! switching, the rotating reference of the end of Sec. IV (rotating.rs).

/// Which switching rule runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupervisorKind {
    /// Conditions 1), 2) and 3) of Theorem 1, plus the dwell.
    Theorem,
    /// Condition 3) and the dwell only.
    Dwell,
}

impl SupervisorKind {
    /// Every rule, in the order their names are listed (exported to Python once, by the binding).
    pub const ALL: [SupervisorKind; 2] = [SupervisorKind::Theorem, SupervisorKind::Dwell];

    pub fn name(self) -> &'static str {
        match self {
            SupervisorKind::Theorem => "theorem",
            SupervisorKind::Dwell => "dwell",
        }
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
    #[inline(always)]
    pub fn decide(
        &self,
        steps_since: u64,
        sigma: u8,
        phi_v: f64,
        kappa_v: f64,
        dist_old: f64,
    ) -> Decision {
        let slow = kappa_v <= self.kappa_max; // 1)
        let near = dist_old <= self.delta_m; // 2)
        let needed = (phi_v > self.level) | (sigma != 1); // 3a) or 3b)
        let dwelt = steps_since >= self.n_d;
        let premise = slow & near;
        // `&` and `|`, not `&&` and `||`: no branch, so a pack's lanes decide in SIMD
        let theorem = self.kind == SupervisorKind::Theorem;
        let switch = (premise | !theorem) & needed & dwelt;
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
