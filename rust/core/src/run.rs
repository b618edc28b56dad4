//! The closed-loop run of a pack of L robots stepped together in lanes: RK4 steps, the
//! supervisor after each, and the measurements of Theorem 1's claims (docs/semantics.md is the
//! contract). Lanes never mix, so a robot's result does not depend on L or on its pack mates.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector2;

use crate::actuator::Wheels;
use crate::baseline::{PolarGains, PolarLaw};
use crate::control::{ControlLaw, Gains};
use crate::drive::{Drive, Options};
use crate::integrator::rk4_step_from;
use crate::model::{Plant, State, THETA, V, W, X, Y};
use crate::params::{Controller, Robot, Settings};
use crate::potential::{Potential, Quadratic};
use crate::real::{Lanes, Real, sin_cos};
use crate::sphere_world::SphereWorld;
use crate::subnormal::flush_subnormals;
use crate::supervisor::{Decision, PackSupervisor};

/// How often, in steps, a run looks at the cancel flag.
const CANCEL_POLL: u64 = 4096;

/// The energy balance's tolerance, relative to the energy at the start of the segment between
/// switches (docs/semantics.md, "Energy balance"). Measured drifts (they fall as dt^4): the
/// cross-check robots below 1e-11 at dt = 1e-3 and 2e-10 at 2e-3; the fig4 preset 2.5e-6 at
/// 1e-3, 3.7e-5 at 2e-3, 1.1e-3 at 5e-3 (flagged) and 8.4 at 0.019 (34 switches instead of 36);
/// the default sweep's stiffer robots up to 4.9e-5 at 1e-3.
pub const ENERGY_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The state stopped being finite; the run of this robot stopped there.
    Diverged,
    /// The robot left the free space of a sphere world (hit an obstacle or the boundary).
    Collided,
    /// The run broke the energy balance beyond [`ENERGY_TOLERANCE`]: its numbers are not to be
    /// trusted at this dt. The run went on to t_end.
    Inaccurate,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Collided => "collided",
            Status::Inaccurate => "inaccurate",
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
    /// The integral of u_v^2 + u_w^2 over the run (the input the plant received).
    pub effort: f64,
    /// The largest relative drift of the energy balance over the run; NaN where not checked.
    pub energy_drift: f64,
    /// The time of the first step that broke the energy balance; NaN if none did.
    pub t_inaccurate: f64,
    pub status: Status,
    /// How far the run was from breaking each claim (docs/semantics.md, "Margins").
    pub margins: Margins,
}

/// Signed margins of Theorem 1's claims: zero on the claim's boundary, negative where it failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Least drop / (|drop| + kappa_v(t_i)) of phi_v between consecutive switches outside L; 1 if none.
    pub phi_decreasing: f64,
    /// Second smallest phi_v / delta_o^2 - 1 over the switches to sigma = 1; inf if fewer than two.
    pub at_most_one_inside: f64,
    /// Least slack min(1 - kappa_v/kappa_max, 1 - dist/delta_m) over the switches; inf if none,
    /// NaN where kappa_max is NaN.
    pub premise: f64,
    /// 1 - phi_v(t_end)/delta_o^2.
    pub entered: f64,
    /// ratio_min / c_m - 1; inf with no switch outside L.
    pub ratio: f64,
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
    run_pack::<1>(std::slice::from_ref(robot), settings, cancel).map(|mut runs| runs.remove(0))
}

/// One robot's bookkeeping: what the supervisor did and what Theorem 1's claims measured.
struct Books {
    /// (cos, sin) of theta_1 and theta_2: the unit normals of M_1 and M_2.
    normals: [(f64, f64); 2],
    n_switch: u64,
    n_switch_inside: u64,
    t_last_switch: f64,
    t_enter: f64,
    phi_last_outside: f64,
    /// kappa_v at the last switch outside L, and the margins kept switch by switch.
    kappa_last_outside: f64,
    margin_decrease: f64,
    lowest_to_1: [f64; 2],
    margin_premise: f64,
    phi_decreasing: bool,
    premise_all: bool,
    ratio_min: f64,
    t_inaccurate: f64,
    status: Status,
    /// The state and the effort where a diverged or collided run stopped.
    stopped_at: Option<(State, f64)>,
    switches: Vec<SwitchRecord>,
    trajectory: Vec<Sample>,
}

/// What the supervisor sees of one lane after a step.
#[derive(Clone, Copy)]
struct Look {
    finite: bool,
    now_inside: bool,
    decision: Decision,
    /// The energy balance's relative drift since the segment began.
    drift: f64,
}

/// The slack of conditions 1)-2) at a switch, min(1 - kappa_v/kappa_max, 1 - dist/delta_m);
/// -inf where either is NaN (kappa_max NaN: c_m unknown), which the summary reports as NaN.
#[inline]
fn premise_slack(kappa_v: f64, kappa_max: f64, dist: f64, delta_m: f64) -> f64 {
    let (a, b) = (1.0 - kappa_v / kappa_max, 1.0 - dist / delta_m);
    if a.is_nan() || b.is_nan() {
        f64::NEG_INFINITY
    } else {
        a.min(b)
    }
}

/// Gather one quantity of every robot of the pack into lanes (padding lanes repeat robot 0).
#[inline(always)]
fn gather<const L: usize>(robots: &[Robot], f: impl Fn(&Robot) -> f64) -> Lanes<L> {
    Lanes::from_fn(|i| f(robots.get(i).unwrap_or(&robots[0])))
}

#[inline(always)]
fn lane_state<const L: usize>(s: &State<Lanes<L>>, i: usize) -> State {
    State::from_fn(|j, _| s[j].0[i])
}

/// The pack's measurement error at measurement j of lane i, into lane i of `error`.
fn measure<const L: usize>(error: &mut State<Lanes<L>>, robot: &Robot, i: usize, j: u64) {
    for (c, n) in robot.sensor.error(j).into_iter().enumerate() {
        error[c].0[i] = n;
    }
}

/// Run up to L robots together over [0, t_end]; None if `cancel` was raised meanwhile.
/// Inlined into each CPU-feature variant of the batch runner, so that its lane loops are
/// compiled for that instruction set.
#[inline(always)]
pub fn run_pack<const L: usize>(
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    let k_v = gather(robots, |r| r.potential.k_v);
    let x_d = gather(robots, |r| r.potential.x_d);
    let y_d = gather(robots, |r| r.potential.y_d);
    let _flush = flush_subnormals();
    match &settings.world {
        None => run_pack_in::<L, _>(Quadratic { k_v, x_d, y_d }, robots, settings, cancel),
        Some(world) => {
            let potential = SphereWorld::new(world, k_v, x_d, y_d);
            run_pack_in::<L, _>(potential, robots, settings, cancel)
        }
    }
}

/// Lane i of a potential's value at the point (x, y).
#[inline(always)]
fn at<const L: usize>(f: impl Fn(Lanes<L>, Lanes<L>) -> Lanes<L>, i: usize, x: f64, y: f64) -> f64 {
    f(Lanes::splat(x), Lanes::splat(y)).0[i]
}

#[inline(always)]
fn run_pack_in<const L: usize, P: Potential<Lanes<L>>>(
    potential: P,
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    let n = robots.len().min(L);
    let robot = |i: usize| robots.get(i).unwrap_or(&robots[0]);
    let dt = settings.dt;
    let plant = Plant {
        m: gather(robots, |r| r.plant.m),
        inertia: gather(robots, |r| r.plant.inertia),
        d: gather(robots, |r| r.plant.d),
    };
    let estimate = Plant {
        m: gather(robots, |r| r.estimate.m),
        inertia: gather(robots, |r| r.estimate.inertia),
        d: gather(robots, |r| r.estimate.d),
    };
    let law = ControlLaw {
        plant,
        estimate,
        gains: Gains {
            b: gather(robots, |r| r.gains.b),
            b_w: gather(robots, |r| r.gains.b_w),
            k_w: gather(robots, |r| r.gains.k_w),
        },
        potential,
        decouple: settings.decouple,
    };
    let baseline = PolarLaw {
        gains: PolarGains {
            k_rho: gather(robots, |r| r.polar.k_rho),
            k_alpha: gather(robots, |r| r.polar.k_alpha),
            k_beta: gather(robots, |r| r.polar.k_beta),
            k_inner: gather(robots, |r| r.polar.k_inner),
        },
        estimate,
        x_d: gather(robots, |r| r.potential.x_d),
        y_d: gather(robots, |r| r.potential.y_d),
        theta_d: gather(robots, |r| r.theta[0]),
    };
    let wheels = Wheels {
        r: gather(robots, |r| r.wheels.r),
        c: gather(robots, |r| r.wheels.c),
        tau_max: gather(robots, |r| r.wheels.tau_max),
    };
    let polar = settings.controller == Controller::Polar;
    let n_c: [u64; L] = std::array::from_fn(|i| robot(i).n_c);
    let options = Options {
        noisy: robots.iter().any(|r| r.sensor.is_noisy()),
        sampled: n_c.iter().any(|&p| p > 0),
        saturating: robots.iter().any(|r| r.wheels.tau_max.is_finite()),
        polar,
    };
    let mismatched = robots.iter().any(|r| r.estimate != r.plant);
    let mut s: State<Lanes<L>> = State::from_fn(|j, _| gather(robots, |r| r.initial[j]));

    // What the step loop reads and writes every step, per lane.
    let supervisor = PackSupervisor::<L>::new(std::array::from_fn(|i| {
        robot(i).supervisor(settings.supervisor, dt)
    }));
    let kappa_max_true: [f64; L] = std::array::from_fn(|i| robot(i).kappa_max());
    let mut sigma: [u8; L] = std::array::from_fn(|i| robot(i).sigma0);
    let mut k_last = [0u64; L];
    let phi0 = potential.phi_v(s[X], s[Y]);
    let mut inside: [bool; L] = std::array::from_fn(|i| phi0.0[i] <= supervisor.level[i]);
    let mut done: [bool; L] = std::array::from_fn(|i| i >= n); // padding lanes never report
    let mut books: Vec<Books> = (0..L)
        .map(|i| {
            let normal = |theta: f64| {
                let (sin, cos) = sin_cos(theta);
                (cos, sin)
            };
            Books {
                normals: [normal(robot(i).theta[0]), normal(robot(i).theta[1])],
                n_switch: 0,
                n_switch_inside: 0,
                t_last_switch: f64::NAN,
                t_enter: if inside[i] { 0.0 } else { f64::NAN },
                phi_last_outside: f64::INFINITY,
                kappa_last_outside: f64::NAN,
                margin_decrease: 1.0,
                lowest_to_1: [f64::INFINITY; 2],
                margin_premise: f64::INFINITY,
                phi_decreasing: true,
                premise_all: true,
                ratio_min: f64::NAN,
                t_inaccurate: f64::NAN,
                status: Status::Ok,
                stopped_at: None,
                switches: Vec::new(),
                trajectory: Vec::new(),
            }
        })
        .collect();
    let normal_of = |books: &[Books], i: usize, sigma: u8| books[i].normals[usize::from(sigma - 1)];
    let mut theta_sigma = Lanes::<L>::from_fn(|i| robot(i).theta_sigma(sigma[i]));
    let mut normal_cos = Lanes::<L>::from_fn(|i| normal_of(&books, i, sigma[i]).0);
    let mut normal_sin = Lanes::<L>::from_fn(|i| normal_of(&books, i, sigma[i]).1);

    // The energy balance: between switches kappa + phi_v + k_w/2 (theta - theta_sigma)^2 plus
    // what the damping dissipated is constant (passivity (3) under (6), with or without the
    // decoupling term and with any estimates in it). Noise, saturation, sampled control and the
    // baseline change the input, so their lanes are not checked.
    let checked: [bool; L] = std::array::from_fn(|i| {
        let r = robot(i);
        !polar && r.n_c == 0 && !r.sensor.is_noisy() && !r.wheels.tau_max.is_finite()
    });
    let k_w = gather(robots, |r| r.gains.k_w);
    // E from the kappa_v and phi_v the step computes anyway
    let energy = |s: &State<Lanes<L>>, kappa_v: Lanes<L>, phi: Lanes<L>, theta_sigma: Lanes<L>| {
        let e = s[THETA] - theta_sigma;
        kappa_v + plant.inertia * s[W] * s[W] * 0.5 + phi + k_w * e * e * 0.5
    };
    let mut dissipated = Lanes::<L>::splat(0.0);
    let e0 = energy(&s, plant.kappa_v(s[V]), phi0, theta_sigma);
    // per segment: the balance's value at its start, and 1 / the energy then
    let mut balance = e0;
    let inverse = |e: f64| if e > 0.0 { 1.0 / e } else { 0.0 };
    let mut per_energy: [f64; L] = std::array::from_fn(|i| inverse(e0.0[i]));
    let mut drift_max = [0.0f64; L];
    let mut broken = [false; L];

    let mut drive = Drive {
        law: &law,
        baseline: &baseline,
        wheels: &wheels,
        options,
        theta_sigma,
        error: State::from_element(Lanes::splat(0.0)),
        sampled: std::array::from_fn(|i| n_c[i] > 0),
        held: Vector2::from_element(Lanes::splat(0.0)),
    };
    if options.noisy {
        for i in 0..n {
            measure(&mut drive.error, robot(i), i, 0);
        }
    }
    if options.sampled {
        drive.held = drive.control(&s, s[THETA].sin_cos());
    }

    let record = |i: usize, k: u64, s: State, sigma: u8| Sample {
        k,
        t: k as f64 * dt,
        state: s,
        sigma,
        phi: at(|x, y| potential.phi_v(x, y), i, s[X], s[Y]),
        kappa_v: robot(i).plant.kappa_v(s[V]),
    };
    if settings.record_every.is_some() {
        for i in 0..n {
            books[i]
                .trajectory
                .push(record(i, 0, lane_state(&s, i), sigma[i]));
        }
    }

    let mut effort = Lanes::<L>::splat(0.0);
    for k in 1..=settings.n_steps() {
        if k % CANCEL_POLL == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        drive.theta_sigma = theta_sigma;
        let (k1, u1, heading) = drive.first_stage(&s);
        effort += (u1[0] * u1[0] + u1[1] * u1[1]) * dt;
        let (next, lost) = rk4_step_from(&drive, &s, heading, k1, dt);
        s = next;
        dissipated += lost;

        // Measurement instants: every step, or every n_c steps where the control is sampled.
        let instant: [bool; L] = if options.sampled {
            std::array::from_fn(|i| n_c[i] == 0 || k % n_c[i] == 0)
        } else {
            [true; L]
        };
        if options.noisy {
            for i in (0..n).filter(|&i| instant[i]) {
                let j = k.checked_div(n_c[i]).unwrap_or(k); // the measurement index
                measure(&mut drive.error, robot(i), i, j);
            }
        }
        let phi = potential.phi_v(s[X], s[Y]);
        let kappa_v = plant.kappa_v(s[V]);
        let dist = potential.dist_along(s[X], s[Y], (normal_cos, normal_sin));
        // What the supervisor sees: the measured state, and kappa_v with m_hat.
        let (phi_seen, kappa_seen, dist_seen) = if options.noisy {
            let y = s + drive.error;
            let seen = potential.dist_along(y[X], y[Y], (normal_cos, normal_sin));
            (potential.phi_v(y[X], y[Y]), estimate.kappa_v(y[V]), seen)
        } else {
            (
                phi,
                if mismatched {
                    estimate.kappa_v(s[V])
                } else {
                    kappa_v
                },
                dist,
            )
        };

        // The common case is branch-free over the lanes; a lane that switches, stops being
        // finite or crosses the boundary of L_{delta_o^2} takes the slow path below.
        let clearance = potential.clearance(s[X], s[Y]);
        let drift = energy(&s, kappa_v, phi, theta_sigma) + dissipated - balance;
        let look = |i: usize| Look {
            // not finite, or not in the free space: a collision ends the run like a divergence
            finite: s
                .iter()
                .fold(clearance.0[i] > 0.0, |f, c| f & c.0[i].is_finite()),
            now_inside: phi.0[i] <= supervisor.level[i],
            decision: supervisor.lane(i).decide(
                k - k_last[i],
                sigma[i],
                phi_seen.0[i],
                kappa_seen.0[i],
                dist_seen.0[i],
            ),
            drift: drift.0[i].abs() * per_energy[i],
        };
        let mut attention = false;
        for i in 0..L {
            let l = look(i);
            let switch = l.decision.switch & instant[i] & !polar;
            // a lane's run ends at its first non-finite or collided state: not counted
            let counted = !done[i] & l.finite;
            // a plain select, not f64::max (whose NaN rule costs a compare and a blend more)
            drift_max[i] = if counted & (l.drift > drift_max[i]) {
                l.drift
            } else {
                drift_max[i]
            };
            let breaks = counted & checked[i] & !broken[i] & (l.drift > ENERGY_TOLERANCE);
            attention |= !done[i] & (switch | !l.finite | (l.now_inside != inside[i]) | breaks);
        }
        if attention {
            let t = k as f64 * dt;
            let looks: [Look; L] = std::array::from_fn(look);
            for i in 0..n {
                if done[i] {
                    continue;
                }
                let b = &mut books[i];
                let Look {
                    finite,
                    now_inside,
                    decision,
                    drift,
                } = looks[i];
                let switch = decision.switch & instant[i] & !polar;
                // Conditions 1)-2) on the true state with the true mass (Theorem 1's premise).
                let premise = if options.noisy || mismatched {
                    (kappa_v.0[i] <= kappa_max_true[i]) & (dist.0[i] <= supervisor.delta_m[i])
                } else {
                    decision.premise
                };
                if !finite {
                    let lost = lane_state(&s, i).iter().any(|c| !c.is_finite());
                    b.status = if lost {
                        Status::Diverged
                    } else {
                        Status::Collided
                    };
                    // the effort so far includes this last step
                    b.stopped_at = Some((lane_state(&s, i), effort.0[i]));
                    done[i] = true;
                    continue;
                }
                if now_inside != inside[i] {
                    inside[i] = now_inside;
                    b.t_enter = if inside[i] { t } else { f64::NAN };
                }
                if checked[i] & !broken[i] & (drift > ENERGY_TOLERANCE) {
                    broken[i] = true;
                    b.t_inaccurate = t;
                }
                if switch {
                    let (x, y) = (s[X].0[i], s[Y].0[i]);
                    sigma[i] = 3 - sigma[i];
                    k_last[i] = k;
                    let normal = b.normals[usize::from(sigma[i] - 1)];
                    theta_sigma.0[i] = robot(i).theta_sigma(sigma[i]);
                    (normal_cos.0[i], normal_sin.0[i]) = normal;
                    // a new segment of the balance, with the new signal's potential
                    let e = energy(&s, kappa_v, phi, theta_sigma).0[i];
                    balance.0[i] = e + dissipated.0[i];
                    per_energy[i] = inverse(e);
                    b.n_switch += 1;
                    b.t_last_switch = t;
                    b.premise_all &= premise;
                    let new = (Lanes::splat(normal.0), Lanes::splat(normal.1));
                    let dist_new = at(|x, y| potential.dist_along(x, y, new), i, x, y);
                    let ratio = dist_new / phi.0[i].sqrt();
                    b.margin_premise = b.margin_premise.min(premise_slack(
                        kappa_v.0[i],
                        kappa_max_true[i],
                        dist.0[i],
                        supervisor.delta_m[i],
                    ));
                    if sigma[i] == 1 {
                        // only a switch to 1 can happen inside L (3 b))
                        let rel = phi.0[i] / supervisor.level[i] - 1.0;
                        let [low, high] = b.lowest_to_1;
                        b.lowest_to_1 = if rel < low {
                            [rel, low]
                        } else {
                            [low, high.min(rel)]
                        };
                    }
                    if !inside[i] && b.phi_last_outside.is_finite() {
                        let drop = b.phi_last_outside - phi.0[i];
                        let scale = drop.abs() + b.kappa_last_outside;
                        let share = if scale > 0.0 { drop / scale } else { 0.0 };
                        b.margin_decrease = b.margin_decrease.min(share);
                    }
                    if inside[i] {
                        b.n_switch_inside += 1;
                    } else {
                        b.kappa_last_outside = kappa_v.0[i];
                        b.phi_decreasing &= phi.0[i] < b.phi_last_outside;
                        b.phi_last_outside = phi.0[i];
                        b.ratio_min = b.ratio_min.min(ratio);
                    }
                    if b.switches.len() < settings.log_switches {
                        b.switches.push(SwitchRecord {
                            i: b.n_switch,
                            k,
                            t,
                            sigma: sigma[i],
                            x,
                            y,
                            phi: phi.0[i],
                            kappa_v: kappa_v.0[i],
                            dist: dist.0[i],
                            ratio,
                            premise,
                        });
                    }
                }
            }
            if done.iter().all(|&d| d) {
                break;
            }
        }
        // Sampled lanes take a new input at their instants, after the supervisor.
        if options.sampled && (0..n).any(|i| drive.sampled[i] && instant[i]) {
            drive.theta_sigma = theta_sigma;
            let u = drive.control(&s, s[THETA].sin_cos());
            for i in (0..n).filter(|&i| drive.sampled[i] && instant[i]) {
                drive.held[0].0[i] = u[0].0[i];
                drive.held[1].0[i] = u[1].0[i];
            }
        }
        if settings
            .record_every
            .is_some_and(|every| k % every as u64 == 0)
        {
            for i in (0..n).filter(|&i| !done[i]) {
                books[i]
                    .trajectory
                    .push(record(i, k, lane_state(&s, i), sigma[i]));
            }
        }
    }

    let runs = books
        .into_iter()
        .take(n)
        .enumerate()
        .map(|(i, b)| {
            let r = robot(i);
            let (state, effort) = b
                .stopped_at
                .unwrap_or_else(|| (lane_state(&s, i), effort.0[i]));
            let phi = at(|x, y| potential.phi_v(x, y), i, state[X], state[Y]);
            let level = supervisor.level[i];
            let margins = Margins {
                phi_decreasing: b.margin_decrease,
                at_most_one_inside: b.lowest_to_1[1],
                premise: if b.margin_premise == f64::NEG_INFINITY {
                    f64::NAN
                } else {
                    b.margin_premise
                },
                entered: 1.0 - phi / level,
                ratio: if b.ratio_min.is_nan() {
                    f64::INFINITY
                } else {
                    b.ratio_min / r.c_m - 1.0
                },
            };
            let outcome = Outcome {
                state,
                sigma: sigma[i],
                phi,
                kappa_v: r.plant.kappa_v(state[V]),
                n_switch: b.n_switch,
                n_switch_inside: b.n_switch_inside,
                t_last_switch: b.t_last_switch,
                t_enter: if b.status == Status::Ok {
                    b.t_enter
                } else {
                    f64::NAN
                },
                c_m: r.c_m,
                kappa_max: supervisor.kappa_max[i],
                phi_decreasing: b.phi_decreasing,
                premise_all: b.premise_all,
                ratio_min: b.ratio_min,
                effort,
                energy_drift: if checked[i] { drift_max[i] } else { f64::NAN },
                t_inaccurate: b.t_inaccurate,
                status: match b.status {
                    Status::Ok if broken[i] => Status::Inaccurate,
                    other => other,
                },
                margins,
            };
            RobotRun {
                outcome,
                switches: b.switches,
                trajectory: b.trajectory,
            }
        })
        .collect();
    Some(runs)
}
