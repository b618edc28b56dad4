//! The closed-loop run of a pack of L robots stepped together in lanes: RK4 steps, the
//! supervisor after each, and the measurements of Theorem 1's claims (docs/semantics.md is the
//! contract). Lanes never mix, so a robot's result does not depend on L or on its pack mates.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector2;

use crate::actuator::Wheels;
use crate::baseline::{PolarGains, PolarLaw};
use crate::control::{ControlLaw, Gains};
use crate::drive::{Drive, Options};
use crate::events::{Hermite, Switching, TOLERANCE, crossing, onset};
use crate::integrator::{HeadingField, rk4_step_by, rk4_step_from};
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

/// The first step k with k dt >= t (the step in which a dwell ending at t ends).
fn first_step_at(t: f64, dt: f64) -> u64 {
    if !(t / dt < 1e18) {
        return u64::MAX; // beyond any run
    }
    let mut k = (t / dt).ceil().max(0.0) as u64;
    while k > 0 && (k - 1) as f64 * dt >= t {
        k -= 1;
    }
    while (k as f64 * dt) < t {
        k += 1;
    }
    k
}

/// Where g (of the state) crosses from > 0 to <= 0 on the piece p, from its start.
fn enter_crossing(p: &Hermite, g: impl Fn(State) -> f64) -> f64 {
    crossing(|h| g(p.at(h)), 0.0, p.h, TOLERANCE * p.h)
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
    // The dwell ends at step k_due (grid: k_last + n_d); a located lane's at the instant `due`.
    let mut k_due: [u64; L] = supervisor.n_d;
    let located: [bool; L] = std::array::from_fn(|i| {
        let r = robot(i);
        settings.switching == Switching::Event && n_c[i] == 0 && !r.sensor.is_noisy()
    });
    let events = located.iter().any(|&e| e);
    let mut due: [f64; L] = std::array::from_fn(|i| robot(i).tau_d);
    for i in 0..L {
        if located[i] {
            k_due[i] = first_step_at(due[i], dt);
        }
    }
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
        // where a step is split at an event, it is redone from here
        let (prev, prev_effort, prev_dissipated) = (s, effort, dissipated);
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
        let mut phi = potential.phi_v(s[X], s[Y]);
        let mut kappa_v = plant.kappa_v(s[V]);
        let mut dist = potential.dist_along(s[X], s[Y], (normal_cos, normal_sin));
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
        let mut clearance = potential.clearance(s[X], s[Y]);
        let mut drift = energy(&s, kappa_v, phi, theta_sigma) + dissipated - balance;
        let t = k as f64 * dt;
        let look = |i: usize| Look {
            // not finite, or not in the free space: a collision ends the run like a divergence
            finite: s
                .iter()
                .fold(clearance.0[i] > 0.0, |f, c| f & c.0[i].is_finite()),
            now_inside: phi.0[i] <= supervisor.level[i],
            decision: supervisor.lane(i).decide_dwelt(
                k >= k_due[i],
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
            let mut looks: [Look; L] = std::array::from_fn(look);
            // A switch of lane i at time t in the pack state st (phi, kappa_v, dist of it, the
            // dissipated energy at t): the new signal and Theorem 1's bookkeeping.
            macro_rules! switch_lane {
                ($i:expr, $t:expr, $st:expr, $phi:expr, $kappa:expr, $dist:expr, $lost:expr, $premise:expr) => {{
                    let (i, t) = ($i, $t);
                    let b = &mut books[i];
                    let (x, y) = ($st[X].0[i], $st[Y].0[i]);
                    sigma[i] = 3 - sigma[i];
                    if located[i] {
                        due[i] = t + robot(i).tau_d;
                        k_due[i] = first_step_at(due[i], dt);
                    } else {
                        k_due[i] = k + supervisor.n_d[i];
                    }
                    let normal = b.normals[usize::from(sigma[i] - 1)];
                    theta_sigma.0[i] = robot(i).theta_sigma(sigma[i]);
                    (normal_cos.0[i], normal_sin.0[i]) = normal;
                    // a new segment of the balance, with the new signal's potential
                    let e = energy(&$st, $kappa, $phi, theta_sigma).0[i];
                    balance.0[i] = e + $lost.0[i];
                    per_energy[i] = inverse(e);
                    b.n_switch += 1;
                    b.t_last_switch = t;
                    b.premise_all &= $premise;
                    let new = (Lanes::splat(normal.0), Lanes::splat(normal.1));
                    let dist_new = at(|x, y| potential.dist_along(x, y, new), i, x, y);
                    let phi_i = $phi.0[i];
                    let ratio = dist_new / phi_i.sqrt();
                    if inside[i] {
                        b.n_switch_inside += 1;
                    } else {
                        b.phi_decreasing &= phi_i < b.phi_last_outside;
                        b.phi_last_outside = phi_i;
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
                            phi: phi_i,
                            kappa_v: $kappa.0[i],
                            dist: $dist.0[i],
                            ratio,
                            premise: $premise,
                        });
                    }
                }};
            }
            // Events: lanes whose conditions came to hold inside the step have it split there.
            let t_prev = (k - 1) as f64 * dt;
            let mut split = [false; L];
            let mut tau = [0.0f64; L];
            // the dense output's end derivative, under the signal the step ran with
            let f_end = if events {
                drive.eval_with(&s, s[THETA].sin_cos())
            } else {
                s
            };
            let hermite = |i: usize,
                           s0: &State<Lanes<L>>,
                           f0: &State<Lanes<L>>,
                           s1: &State<Lanes<L>>,
                           f1: &State<Lanes<L>>,
                           h: f64| Hermite {
                s0: lane_state(s0, i),
                f0: lane_state(f0, i),
                s1: lane_state(s1, i),
                f1: lane_state(f1, i),
                h,
            };
            let mut premise_at = [false; L];
            for i in 0..n {
                let l = looks[i];
                if !(located[i] & !done[i] & l.finite & l.decision.switch & !polar) {
                    continue;
                }
                let p = hermite(i, &prev, &k1, &s, &f_end, dt);
                let sup = supervisor.lane(i);
                let normal = (Lanes::splat(normal_cos.0[i]), Lanes::splat(normal_sin.0[i]));
                let dist_at =
                    |z: State| at(|x, y| potential.dist_along(x, y, normal), i, z[X], z[Y]);
                let phi_at = |z: State| at(|x, y| potential.phi_v(x, y), i, z[X], z[Y]);
                let one = sigma[i] == 1;
                let c1 = |h: f64| robot(i).estimate.kappa_v(p.at(h)[V]) - sup.kappa_max;
                let c2 = |h: f64| dist_at(p.at(h)) - sup.delta_m;
                let c3 = |h: f64| {
                    if one {
                        sup.level - phi_at(p.at(h))
                    } else {
                        -1.0
                    }
                };
                let dwell = |h: f64| (due[i] - t_prev) - h;
                let onset_at = if supervisor.kind == crate::supervisor::SupervisorKind::Theorem {
                    onset(&[&c1, &c2, &c3, &dwell], dt)
                } else {
                    onset(&[&c3, &dwell], dt)
                };
                if onset_at < dt {
                    split[i] = true;
                    tau[i] = onset_at;
                    // conditions 1)-2) as they truly held there, on what the supervisor saw
                    let z = p.at(onset_at);
                    premise_at[i] = (robot(i).plant.kappa_v(z[V]) <= kappa_max_true[i])
                        & (dist_at(z) <= supervisor.delta_m[i]);
                }
            }
            // the second piece of a split step, for the level set's crossing after the switch
            let mut second: [Option<(f64, Hermite)>; L] = [None; L];
            if split.iter().any(|&x| x) {
                let h1 = Lanes::from_fn(|i| if split[i] { tau[i] } else { 0.0 });
                let h2 = Lanes::from_fn(|i| if split[i] { dt - tau[i] } else { 0.0 });
                let (star, lost1) = rk4_step_by(&drive, &prev, heading, k1, h1);
                // a switch at the step's start keeps its state as it is
                let moved: [bool; L] = std::array::from_fn(|i| tau[i] > 0.0);
                let star = State::from_fn(|j, _| Lanes::select(moved, star[j], prev[j]));
                let f_old = drive.eval_with(&star, star[THETA].sin_cos());
                let phi_star = potential.phi_v(star[X], star[Y]);
                let kappa_star = plant.kappa_v(star[V]);
                let dist_star = potential.dist_along(star[X], star[Y], (normal_cos, normal_sin));
                let dissipated_star = prev_dissipated + lost1;
                for i in (0..n).filter(|&i| split[i]) {
                    let t_star = t_prev + tau[i];
                    // the level set at the switch instant
                    let now_inside = phi_star.0[i] <= supervisor.level[i];
                    if now_inside != inside[i] {
                        inside[i] = now_inside;
                        books[i].t_enter = if now_inside {
                            let p = hermite(i, &prev, &k1, &star, &f_old, tau[i]);
                            t_prev
                                + enter_crossing(&p, |z| {
                                    at(|x, y| potential.phi_v(x, y), i, z[X], z[Y])
                                        - supervisor.level[i]
                                })
                        } else {
                            f64::NAN
                        };
                    }
                    switch_lane!(
                        i,
                        t_star,
                        star,
                        phi_star,
                        kappa_star,
                        dist_star,
                        dissipated_star,
                        premise_at[i]
                    );
                }
                drive.theta_sigma = theta_sigma;
                let (k1_star, u_star, heading_star) = drive.first_stage(&star);
                let (end, lost2) = rk4_step_by(&drive, &star, heading_star, k1_star, h2);
                let u1_square = u1[0] * u1[0] + u1[1] * u1[1];
                let u_star_square = u_star[0] * u_star[0] + u_star[1] * u_star[1];
                let split_effort = prev_effort + u1_square * h1 + u_star_square * h2;
                let split_dissipated = dissipated_star + lost2;
                for i in (0..n).filter(|&i| split[i]) {
                    for j in 0..5 {
                        s[j].0[i] = end[j].0[i];
                    }
                    effort.0[i] = split_effort.0[i];
                    dissipated.0[i] = split_dissipated.0[i];
                }
                // what the rest of the step sees at t_k, after the switch
                let f_new = drive.eval_with(&s, s[THETA].sin_cos());
                for i in (0..n).filter(|&i| split[i]) {
                    second[i] = Some((
                        t_prev + tau[i],
                        hermite(i, &star, &k1_star, &s, &f_new, dt - tau[i]),
                    ));
                }
                phi = potential.phi_v(s[X], s[Y]);
                kappa_v = plant.kappa_v(s[V]);
                dist = potential.dist_along(s[X], s[Y], (normal_cos, normal_sin));
                clearance = potential.clearance(s[X], s[Y]);
                drift = energy(&s, kappa_v, phi, theta_sigma) + dissipated - balance;
                for i in (0..n).filter(|&i| split[i]) {
                    looks[i] = Look {
                        finite: s
                            .iter()
                            .fold(clearance.0[i] > 0.0, |f, c| f & c.0[i].is_finite()),
                        now_inside: phi.0[i] <= supervisor.level[i],
                        decision: Decision {
                            switch: false,
                            premise: true,
                        },
                        drift: drift.0[i].abs() * per_energy[i],
                    };
                }
            }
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
                    b.t_enter = match (now_inside, located[i], second[i]) {
                        (false, _, _) => f64::NAN,
                        (true, false, _) => t,
                        // located: the crossing on the dense output of the step, or of its
                        // piece after a switch
                        (true, true, piece) => {
                            let (t0, p) =
                                piece.unwrap_or((t_prev, hermite(i, &prev, &k1, &s, &f_end, dt)));
                            t0 + enter_crossing(&p, |z| {
                                at(|x, y| potential.phi_v(x, y), i, z[X], z[Y])
                                    - supervisor.level[i]
                            })
                        }
                    };
                }
                if checked[i] & !broken[i] & (drift > ENERGY_TOLERANCE) {
                    broken[i] = true;
                    b.t_inaccurate = t;
                }
                if switch {
                    switch_lane!(i, t, s, phi, kappa_v, dist, dissipated, premise);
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
            let outcome = Outcome {
                state,
                sigma: sigma[i],
                phi: at(|x, y| potential.phi_v(x, y), i, state[X], state[Y]),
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
