//! The switching supervisor: conditions 1)-3) of Theorem 1, or the dwell-time practice of the
//! paper's simulations (Sec. IV), deciding after each step whether sigma flips.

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
        self.decide_dwelt(steps_since >= self.n_d, sigma, phi_v, kappa_v, dist_old)
    }

    /// [`Supervisor::decide`] with `dwelt` = whether the dwell has passed (a run that locates its
    /// switches counts the dwell in time, not in steps).
    #[inline(always)]
    pub fn decide_dwelt(
        &self,
        dwelt: bool,
        sigma: u8,
        phi_v: f64,
        kappa_v: f64,
        dist_old: f64,
    ) -> Decision {
        let slow = kappa_v <= self.kappa_max; // 1)
        let near = dist_old <= self.delta_m; // 2)
        let needed = (phi_v > self.level) | (sigma != 1); // 3a) or 3b)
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
