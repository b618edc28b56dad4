//! What a team's run reports: the measurements of Theorem 1's claims in p_e space, the switches
//! and the trajectory (docs/team.md is the contract); the run itself is team/pack.rs, and what a
//! state measures is `Team::measure` (team/params.rs).

use nalgebra::DVector;

use crate::status::Status;

/// The team-wide quantities of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// ||p_e|| and ||theta_e||, the coordination errors.
    pub p_e_norm: f64,
    pub theta_e_norm: f64,
    /// phi_bar_v(p_e) and phi_bar_w(theta_e).
    pub phi_v: f64,
    pub phi_w: f64,
    /// kappa_bar_v = sum_k m_k v_k^2 / 2.
    pub kappa_v: f64,
}

/// The summary of one team's run.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamOutcome {
    /// The final state, coordinate-major (see [`blocks`]).
    pub state: DVector<f64>,
    pub sigma: u8,
    pub measures: Measures,
    /// dist(p_e, T_sigma) for the final sigma.
    pub dist: f64,
    pub n_switch: u64,
    pub n_switch_inside: u64,
    pub t_last_switch: f64,
    /// Start of the final stay in {phi_bar_v <= delta_o^2}; NaN if the run ends outside it.
    pub t_enter: f64,
    pub c_m: f64,
    pub kappa_max: f64,
    pub phi_decreasing: bool,
    pub premise_all: bool,
    pub ratio_min: f64,
    pub status: Status,
}

/// One switch of a team, as logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamSwitch {
    /// Ordinal of the switch, 1-based (t_i in the paper).
    pub i: u64,
    /// The step it happened at, 1-based; t = k dt.
    pub k: u64,
    pub t: f64,
    /// The new signal.
    pub sigma: u8,
    pub measures: Measures,
    /// dist(p_e, T_old), condition 2).
    pub dist: f64,
    /// dist(p_e, T_new) / sqrt(phi_bar_v), the measured side of (13) in p_e space.
    pub ratio: f64,
    pub premise: bool,
}

/// One recorded point of a team's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamSample {
    pub k: u64,
    pub t: f64,
    pub state: DVector<f64>,
    pub sigma: u8,
    pub measures: Measures,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TeamRun {
    pub outcome: TeamOutcome,
    pub switches: Vec<TeamSwitch>,
    pub trajectory: Vec<TeamSample>,
}
