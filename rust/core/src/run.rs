//! One robot's closed-loop run: RK4 steps, the supervisor after each, and the measurements of
//! Theorem 1's claims (docs/semantics.md is the contract).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::integrator::rk4_step;
use crate::model::{State, V, X, Y};
use crate::params::{Robot, Settings};

/// How often, in steps, a run looks at the cancel flag.
const CANCEL_POLL: u64 = 4096;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The state stopped being finite; the run of this robot stopped there.
    Diverged,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
        }
    }
}

/// The summary of one robot's run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub state: State,
    pub sigma: u8,
    pub phi: f64,
    pub kappa_v: f64,
    pub n_switch: u64,
    pub n_switch_inside: u64,
    pub t_last_switch: f64,
    /// Start of the final stay in L_{delta_o^2}; NaN if the run ends outside it.
    pub t_enter: f64,
    pub c_m: f64,
    pub kappa_max: f64,
    pub phi_decreasing: bool,
    pub premise_all: bool,
    pub ratio_min: f64,
    pub status: Status,
}

/// One switch, as logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchRecord {
    /// Ordinal of the switch, 1-based (t_i in the paper).
    pub i: u64,
    /// The step it happened at, 1-based; t = k dt.
    pub k: u64,
    pub t: f64,
    /// The new signal.
    pub sigma: u8,
    pub x: f64,
    pub y: f64,
    pub phi: f64,
    pub kappa_v: f64,
    /// dist((x, y), M_old), condition 2).
    pub dist: f64,
    /// dist((x, y), M_new) / sqrt(phi_v), the measured side of (13).
    pub ratio: f64,
    pub premise: bool,
}

/// One recorded point of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub k: u64,
    pub t: f64,
    pub state: State,
    pub sigma: u8,
    pub phi: f64,
    pub kappa_v: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RobotRun {
    pub outcome: Outcome,
    pub switches: Vec<SwitchRecord>,
    pub trajectory: Vec<Sample>,
}

/// Run one robot over [0, t_end]; None if `cancel` was raised meanwhile.
pub fn run_robot(robot: &Robot, settings: &Settings, cancel: &AtomicBool) -> Option<RobotRun> {
    let law = robot.control_law(settings.decouple);
    let supervisor = robot.supervisor(settings.supervisor, settings.dt);
    let potential = robot.potential;
    let plant = robot.plant;
    let level = supervisor.level;
    let dt = settings.dt;

    let mut s = robot.initial;
    let mut sigma = robot.sigma0;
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

    let phi0 = potential.phi_v(s[X], s[Y]);
    let mut t_enter = if phi0 <= level { 0.0 } else { f64::NAN };
    let sample = |k: u64, s: &State, sigma: u8| Sample {
        k,
        t: k as f64 * dt,
        state: *s,
        sigma,
        phi: potential.phi_v(s[X], s[Y]),
        kappa_v: plant.kappa_v(s[V]),
    };
    if settings.record_every.is_some() {
        trajectory.push(sample(0, &s, sigma));
    }

    for k in 1..=settings.n_steps() {
        if k % CANCEL_POLL == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let theta_sigma = robot.theta_sigma(sigma);
        s = rk4_step(|z| law.closed_loop(z, theta_sigma), &s, dt);
        let t = k as f64 * dt;
        if !s.iter().all(|c| c.is_finite()) {
            status = Status::Diverged;
            t_enter = f64::NAN;
            break;
        }

        let phi = potential.phi_v(s[X], s[Y]);
        let inside = phi <= level;
        if !inside {
            t_enter = f64::NAN;
        } else if t_enter.is_nan() {
            t_enter = t;
        }

        let kappa_v = plant.kappa_v(s[V]);
        let dist = potential.dist_to_submanifold(s[X], s[Y], theta_sigma);
        let decision = supervisor.decide(k - k_last, sigma, phi, kappa_v, dist);
        if decision.switch {
            sigma = 3 - sigma;
            k_last = k;
            n_switch += 1;
            t_last_switch = t;
            premise_all &= decision.premise;
            let dist_new = potential.dist_to_submanifold(s[X], s[Y], robot.theta_sigma(sigma));
            let ratio = dist_new / phi.sqrt();
            if inside {
                n_switch_inside += 1;
            } else {
                phi_decreasing &= phi < phi_last_outside;
                phi_last_outside = phi;
                ratio_min = ratio_min.min(ratio);
            }
            if switches.len() < settings.log_switches {
                switches.push(SwitchRecord {
                    i: n_switch,
                    k,
                    t,
                    sigma,
                    x: s[X],
                    y: s[Y],
                    phi,
                    kappa_v,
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

    let outcome = Outcome {
        state: s,
        sigma,
        phi: potential.phi_v(s[X], s[Y]),
        kappa_v: plant.kappa_v(s[V]),
        n_switch,
        n_switch_inside,
        t_last_switch,
        t_enter,
        c_m: robot.c_m,
        kappa_max: supervisor.kappa_max,
        phi_decreasing,
        premise_all,
        ratio_min,
        status,
    };
    Some(RobotRun {
        outcome,
        switches,
        trajectory,
    })
}
