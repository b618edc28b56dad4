//! One team's closed-loop run: RK4 steps of the whole team, the centralized supervisor after each,
//! and the measurements of Theorem 1's claims in p_e space (docs/team.md is the contract).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DVector;

use crate::integrator::rk4_step_dyn;
use crate::params::Settings;
use crate::run::Status;
use crate::team::control::{TeamLaw, blocks};
use crate::team::params::Team;
use crate::team::potentials::{dist_to_t_sigma, p_e_norm, theta_e_norm};

/// A run looks at the cancel flag every this many robot-steps (n robots: every ~4096/n steps,
/// so that Ctrl-C stays prompt for large teams too).
const CANCEL_POLL: u64 = 4096;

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

impl Team {
    pub fn law(&self, decouple: bool) -> TeamLaw {
        TeamLaw {
            plants: self.members.iter().map(|r| r.plant).collect(),
            gains: self.gains,
            potentials: self.potentials,
            decouple,
        }
    }

    /// kappa_bar_v of a state.
    pub fn kappa_v(&self, s: &DVector<f64>) -> f64 {
        let v = blocks(s)[3];
        self.members
            .iter()
            .zip(v)
            .map(|(r, &v)| r.plant.kappa_v(v))
            .sum()
    }

    pub fn measure(&self, s: &DVector<f64>) -> Measures {
        let [x, y, theta, _, _] = blocks(s);
        Measures {
            p_e_norm: p_e_norm(x, y),
            theta_e_norm: theta_e_norm(theta),
            phi_v: self.potentials.phi_v(x, y),
            phi_w: self.potentials.phi_w(theta),
            kappa_v: self.kappa_v(s),
        }
    }

    /// dist(p_e, T_sigma) in p_e space.
    pub fn dist(&self, s: &DVector<f64>, sigma: u8) -> f64 {
        let [x, y, ..] = blocks(s);
        dist_to_t_sigma(x, y, self.theta_sigma(sigma))
    }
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

/// Run one team over [0, t_end]; None if `cancel` was raised meanwhile. Subnormals are flushed
/// to zero, as in the robots' runs.
pub fn run_team(team: &Team, settings: &Settings, cancel: &AtomicBool) -> Option<TeamRun> {
    let _flush = crate::subnormal::flush_subnormals();
    run_team_in(team, settings, cancel)
}

fn run_team_in(team: &Team, settings: &Settings, cancel: &AtomicBool) -> Option<TeamRun> {
    let law = team.law(settings.decouple);
    let supervisor = team.supervisor(settings.supervisor, settings.dt);
    let level = supervisor.level;
    let dt = settings.dt;

    let mut s = team.initial_state();
    let mut sigma = team.sigma0;
    let mut k_last = 0;
    let mut switches = Vec::new();
    let mut trajectory = Vec::new();
    let mut status = Status::Ok;
    let mut n_switch = 0;
    let mut n_switch_inside = 0;
    let mut t_last_switch = f64::NAN;
    let mut phi_last_outside = f64::INFINITY;
    let mut phi_decreasing = true;
    let mut premise_all = true;
    let mut ratio_min = f64::NAN;

    let phi_of = |s: &DVector<f64>| {
        let [x, y, ..] = blocks(s);
        team.potentials.phi_v(x, y)
    };
    let mut t_enter = if phi_of(&s) <= level { 0.0 } else { f64::NAN };
    let sample = |k: u64, s: &DVector<f64>, sigma: u8| TeamSample {
        k,
        t: k as f64 * dt,
        state: s.clone(),
        sigma,
        measures: team.measure(s),
    };
    if settings.record_every.is_some() {
        trajectory.push(sample(0, &s, sigma));
    }

    let poll = (CANCEL_POLL / team.n() as u64).max(1);
    for k in 1..=settings.n_steps() {
        if k % poll == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let theta_sigma = team.theta_sigma(sigma);
        s = rk4_step_dyn(|z| law.closed_loop(z, theta_sigma), &s, dt);
        let t = k as f64 * dt;
        if !s.iter().all(|c| c.is_finite()) {
            status = Status::Diverged;
            t_enter = f64::NAN;
            break;
        }

        let phi = phi_of(&s);
        let inside = phi <= level;
        if !inside {
            t_enter = f64::NAN;
        } else if t_enter.is_nan() {
            t_enter = t;
        }

        let kappa_v = team.kappa_v(&s);
        let dist = team.dist(&s, sigma);
        let decision = supervisor.decide(k - k_last, sigma, phi, kappa_v, dist);
        if decision.switch {
            sigma = 3 - sigma;
            k_last = k;
            n_switch += 1;
            t_last_switch = t;
            premise_all &= decision.premise;
            let ratio = team.dist(&s, sigma) / phi.sqrt();
            if inside {
                n_switch_inside += 1;
            } else {
                phi_decreasing &= phi < phi_last_outside;
                phi_last_outside = phi;
                ratio_min = ratio_min.min(ratio);
            }
            if switches.len() < settings.log_switches {
                switches.push(TeamSwitch {
                    i: n_switch,
                    k,
                    t,
                    sigma,
                    measures: team.measure(&s),
                    dist,
                    ratio,
                    premise: decision.premise,
                });
            }
        }
        if settings.record_every.is_some_and(|n| k % n as u64 == 0) {
            trajectory.push(sample(k, &s, sigma));
        }
    }

    let outcome = TeamOutcome {
        measures: team.measure(&s),
        dist: team.dist(&s, sigma),
        state: s,
        sigma,
        n_switch,
        n_switch_inside,
        t_last_switch,
        t_enter,
        c_m: team.c_m,
        kappa_max: supervisor.kappa_max,
        phi_decreasing,
        premise_all,
        ratio_min,
        status,
    };
    Some(TeamRun {
        outcome,
        switches,
        trajectory,
    })
}
