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
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "theorem" => Some(Self::Theorem),
            "dwell" => Some(Self::Dwell),
            _ => None,
        }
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
        let needed = phi_v > self.level || sigma != 1; // 3a) or 3b)
        let dwelt = steps_since >= self.n_d;
        let premise = slow && near;
        let switch = match self.kind {
            SupervisorKind::Theorem => premise && needed && dwelt,
            SupervisorKind::Dwell => needed && dwelt,
        };
        Decision { switch, premise }
    }
}
