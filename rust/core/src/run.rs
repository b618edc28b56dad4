//! The closed-loop run of a pack of L robots stepped together in lanes: RK4 steps, the
//! supervisor after each, and the measurements of Theorem 1's claims (docs/semantics.md is the
//! contract). Lanes never mix, so a robot's result does not depend on L or on its pack mates.
//! What varies lives outside the step loop: the laws (drive.rs), the supervisor
//! (supervisor.rs), the claims (claims.rs) and the energy balance (balance.rs).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector2;

use crate::actuator::Wheels;
use crate::balance::Balance;
use crate::baseline::{PolarGains, PolarLaw};
use crate::claims::{Claims, Margins, Switch};
use crate::control::{ControlLaw, Gains};
use crate::drive::{Drive, Law, Options, Turning};
use crate::events::{Hermite, Switching, TOLERANCE, crossing, onset};
use crate::integrator::{HeadingField, rk4_step_by, rk4_step_from};
use crate::model::{Plant, State, THETA, V, X, Y};
use crate::params::{Controller, Robot, Settings};
use crate::potential::{Potential, Quadratic};
use crate::real::{Lanes, Real, sin_cos};
use crate::rotating::Rotation;
use crate::sensor::PackSensor;
use crate::sphere_world::SphereWorld;
use crate::subnormal::flush_subnormals;
use crate::supervisor::{Decision, LOCATE_INSIDE, PackSupervisor, Reference, SupervisorKind};

pub use crate::balance::ENERGY_TOLERANCE;
pub use crate::status::Status;

/// How often, in steps, a run looks at the cancel flag.
const CANCEL_POLL: u64 = 4096;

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
    /// The spring reference at the end: theta_sigma, or the rotating supervisor's theta_ref.
    pub theta_ref: f64,
    /// How often theta_ref halted (the rotating supervisor; 0 otherwise).
    pub n_stop: u64,
    /// When theta_ref last halted, if it stands halted at the end; NaN otherwise.
    pub t_stop: f64,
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
    /// The spring reference: theta_sigma, or theta_ref of the rotating supervisor.
    pub theta_ref: f64,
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

/// Robot i of a pack; padding lanes (i >= the pack's robots) repeat robot 0.
#[inline(always)]
fn pad(robots: &[Robot], i: usize) -> &Robot {
    robots.get(i).unwrap_or(&robots[0])
}

/// Gather one quantity of every robot of the pack into lanes.
#[inline(always)]
fn gather<const L: usize>(robots: &[Robot], f: impl Fn(&Robot) -> f64) -> Lanes<L> {
    Lanes::from_fn(|i| f(pad(robots, i)))
}

#[inline(always)]
fn lane_state<const L: usize>(s: &State<Lanes<L>>, i: usize) -> State {
    State::from_fn(|j, _| s[j].0[i])
}

/// Lane i of a potential's value at the point (x, y).
#[inline(always)]
fn lane_at<const L: usize>(
    f: impl Fn(Lanes<L>, Lanes<L>) -> Lanes<L>,
    i: usize,
    x: f64,
    y: f64,
) -> f64 {
    f(Lanes::splat(x), Lanes::splat(y)).0[i]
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

/// Lane i's dense output of a piece of length h, from its ends and their derivatives.
#[inline(always)]
fn hermite<const L: usize>(
    i: usize,
    (s0, f0): (&State<Lanes<L>>, &State<Lanes<L>>),
    (s1, f1): (&State<Lanes<L>>, &State<Lanes<L>>),
    h: f64,
) -> Hermite {
    Hermite {
        s0: lane_state(s0, i),
        f0: lane_state(f0, i),
        s1: lane_state(s1, i),
        f1: lane_state(f1, i),
        h,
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
    let within = Within::of(settings);
    match &settings.world {
        None => run_rule::<L, _>(
            Quadratic { k_v, x_d, y_d },
            within,
            robots,
            settings,
            cancel,
        ),
        Some(world) => {
            let potential = SphereWorld::new(world, k_v, x_d, y_d);
            run_rule::<L, _>(potential, within, robots, settings, cancel)
        }
    }
}

/// What a run does inside a step, each with its own instance of the step loop, so that each loop
/// carries only its own code: carrying the event location's (a step's start, the locate path)
/// cost grid runs 16 % per robot-step (measured against 0.2.0), and the rotating reference's
/// (theta_ref at every stage) sat in the located loop's step.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Within {
    /// Nothing: the grid.
    Grid,
    /// Switches and the entry into L_{delta_o^2} located inside the step.
    Locates,
    /// The rotating supervisor's theta_ref turning within the step (its halts are exact).
    Rotates,
}

impl Within {
    fn of(settings: &Settings) -> Within {
        // (the baseline runs no supervisor, so the rotating one's name does not rotate it; and,
        // as in the reference, only "event" locates its entry into L)
        if settings.reference == Reference::Rotating && settings.controller.supervised() {
            Within::Rotates
        } else if settings.switching == Switching::Event {
            Within::Locates
        } else {
            Within::Grid
        }
    }
}

/// run_pack_in's instance for `within`.
#[inline(always)]
fn run_rule<const L: usize, P: Potential<Lanes<L>>>(
    potential: P,
    within: Within,
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    match within {
        Within::Grid => run_pack_in::<L, P, false, false>(potential, robots, settings, cancel),
        Within::Locates => run_pack_in::<L, P, true, false>(potential, robots, settings, cancel),
        Within::Rotates => run_pack_in::<L, P, false, true>(potential, robots, settings, cancel),
    }
}

/// The switching signal of each lane and what a step reads of it: theta_sigma and the unit
/// normal (cos, sin) theta_sigma of M_sigma.
struct Signal<const L: usize> {
    sigma: [u8; L],
    /// The dwell ends at step k_due (grid: the last switch's step + n_d); a located lane's at
    /// the instant `due` (the last switch's instant + tau_d).
    k_due: [u64; L],
    due: [f64; L],
    n_d: [u64; L],
    tau_d: [f64; L],
    /// phi_v as the supervisor saw it at the last switch (+inf before the first): condition 4).
    phi_last: [f64; L],
    located: [bool; L],
    dt: f64,
    /// Per lane, theta_1 and theta_2 and their normals, indexed by sigma - 1.
    theta: [[f64; 2]; L],
    normals: [[(f64, f64); 2]; L],
    theta_sigma: Lanes<L>,
    normal: (Lanes<L>, Lanes<L>),
}

impl<const L: usize> Signal<L> {
    #[inline(always)]
    fn new(robots: &[Robot], n_d: [u64; L], located: [bool; L], dt: f64) -> Self {
        let theta: [[f64; 2]; L] = std::array::from_fn(|i| pad(robots, i).theta);
        let tau_d: [f64; L] = std::array::from_fn(|i| pad(robots, i).tau_d);
        let mut signal = Self {
            sigma: std::array::from_fn(|i| pad(robots, i).sigma0),
            k_due: std::array::from_fn(|i| {
                if located[i] {
                    first_step_at(tau_d[i], dt)
                } else {
                    n_d[i]
                }
            }),
            due: tau_d,
            n_d,
            tau_d,
            phi_last: [f64::INFINITY; L],
            located,
            dt,
            theta,
            normals: theta.map(|lane| {
                lane.map(|theta| {
                    let (sin, cos) = sin_cos(theta);
                    (cos, sin)
                })
            }),
            theta_sigma: Lanes::splat(0.0),
            normal: (Lanes::splat(0.0), Lanes::splat(0.0)),
        };
        (0..L).for_each(|i| signal.point(i));
        signal
    }

    /// Lane i's theta_sigma and normal, from its sigma.
    #[inline(always)]
    fn point(&mut self, i: usize) {
        let j = usize::from(self.sigma[i] - 1);
        self.theta_sigma.0[i] = self.theta[i][j];
        (self.normal.0.0[i], self.normal.1.0[i]) = self.normals[i][j];
    }

    /// Lane i switches in step k, at the instant t (k dt on the grid).
    #[inline(always)]
    fn flip(&mut self, i: usize, k: u64, t: f64) {
        self.sigma[i] = 3 - self.sigma[i];
        if self.located[i] {
            self.due[i] = t + self.tau_d[i];
            self.k_due[i] = first_step_at(self.due[i], self.dt);
        } else {
            // k - k_last >= n_d, as k >= k_due (saturating: a dwell beyond any run)
            self.k_due[i] = k.saturating_add(self.n_d[i]);
        }
        self.point(i);
    }
}

/// What a run reads of its pack and never changes.
struct Pack<'a, const L: usize, P> {
    robots: &'a [Robot],
    /// The pack's robots; lanes n..L are padding and never report.
    n: usize,
    dt: f64,
    potential: P,
    plant: Plant<Lanes<L>>,
    estimate: Plant<Lanes<L>>,
    supervisor: PackSupervisor<L>,
    /// Condition 1)'s threshold with the true mass (Theorem 1's premise).
    kappa_max_true: [f64; L],
    /// The control period in steps (0: continuous).
    n_c: [u64; L],
    /// The sensors' noise streams, drawn for the whole pack at once.
    sensors: PackSensor<L>,
    options: Options,
    /// The controller runs the supervisor (the baseline does not).
    supervised: bool,
    /// Some robot's controller model differs from its plant.
    mismatched: bool,
    /// The lanes whose switches and entry into L_{delta_o^2} are located inside the step
    /// (`switching = "event"`, continuous and noise-free); `events`: any of them.
    located: [bool; L],
    events: bool,
}

/// What a step measures of the pack's state: phi_v, kappa_v and dist((x, y), M_sigma) of the
/// true state (for the claims), and what the supervisor sees (the measured state, m_hat).
#[derive(Clone, Copy)]
struct Measures<const L: usize> {
    phi: Lanes<L>,
    kappa_v: Lanes<L>,
    dist: Lanes<L>,
    seen: (Lanes<L>, Lanes<L>, Lanes<L>),
    clearance: Lanes<L>,
}

/// Step k's end: its time, the pack's state and what was measured of it.
struct At<'a, const L: usize> {
    k: u64,
    t: f64,
    s: &'a State<Lanes<L>>,
    m: Measures<L>,
}

/// Step k's start, from which a step split at an event is redone: kept only by packs with
/// located lanes, so that a grid pack's step copies nothing.
struct Start<const L: usize> {
    s: State<Lanes<L>>,
    effort: Lanes<L>,
    dissipated: Lanes<L>,
    /// The balance's largest drift before the step: a split step's drift is the one after it.
    drift_max: [f64; L],
}

/// What the run sees of one lane after a step.
#[derive(Clone, Copy)]
struct Look {
    /// Finite and in the free space; a lane's run ends at its first state that is not.
    finite: bool,
    now_inside: bool,
    decision: Decision,
    /// The supervisor switches this lane now (at a measurement instant, under a supervised
    /// controller).
    switch: bool,
    /// The energy balance's relative drift since the segment began.
    drift: f64,
    /// The rotating supervisor's L test on what it sees, and whether it must act on it.
    seen_inside: bool,
    turning: bool,
}

impl<const L: usize, P: Potential<Lanes<L>>> Pack<'_, L, P> {
    /// Measurement instants: every step, or every n_c steps where the control is sampled.
    #[inline(always)]
    fn instants(&self, k: u64) -> [bool; L] {
        if self.options.sampled {
            std::array::from_fn(|i| self.n_c[i] == 0 || k % self.n_c[i] == 0)
        } else {
            [true; L]
        }
    }

    /// The measurement error of each lane at its instants of step k, into `error`.
    #[inline(always)]
    fn measure(&self, error: &mut State<Lanes<L>>, instant: &[bool; L], k: u64) {
        // the measurement index: the step, or the control instant where the control is sampled
        let j = std::array::from_fn(|i| k.checked_div(self.n_c[i]).unwrap_or(k));
        let at = std::array::from_fn(|i| (i < self.n) & instant[i]);
        self.sensors.measure(error, &j, &at);
    }

    #[inline(always)]
    fn measures(
        &self,
        s: &State<Lanes<L>>,
        error: &State<Lanes<L>>,
        normal: (Lanes<L>, Lanes<L>),
    ) -> Measures<L> {
        let potential = &self.potential;
        let phi = potential.phi_v(s[X], s[Y]);
        let kappa_v = self.plant.kappa_v(s[V]);
        let dist = potential.dist_along(s[X], s[Y], normal);
        let seen = if self.options.noisy {
            let y = s + error;
            let dist_seen = potential.dist_along(y[X], y[Y], normal);
            let phi_seen = potential.phi_v(y[X], y[Y]);
            (phi_seen, self.estimate.kappa_v(y[V]), dist_seen)
        } else if self.mismatched {
            (phi, self.estimate.kappa_v(s[V]), dist)
        } else {
            (phi, kappa_v, dist)
        };
        Measures {
            phi,
            kappa_v,
            dist,
            seen,
            clearance: potential.clearance(s[X], s[Y]),
        }
    }

    /// Lane i after step k.
    #[inline(always)]
    fn look(&self, i: usize, k: u64, s: &State<Lanes<L>>, m: &Measures<L>, step: &Step<L>) -> Look {
        let sv = self.supervisor.lane(i);
        let sigma = step.signal.sigma[i];
        // lane i only: copying the tuple of lanes out would cost a copy per lane (measured)
        let (phi, kappa, dist) = (m.seen.0.0[i], m.seen.1.0[i], m.seen.2.0[i]);
        let dwelt = k >= step.signal.k_due[i];
        let decision = sv.decide_dwelt(dwelt, sigma, phi, kappa, dist, step.signal.phi_last[i]);
        let seen_inside = phi <= sv.level;
        Look {
            finite: s
                .iter()
                .fold(m.clearance.0[i] > 0.0, |f, c| f & c.0[i].is_finite()),
            now_inside: m.phi.0[i] <= sv.level,
            decision,
            switch: decision.switch & step.instant[i] & self.supervised,
            drift: step.drift[i],
            seen_inside,
            turning: step.turning[i],
        }
    }

    /// Conditions 1)-2) on the true state with the true mass (Theorem 1's premise) at lane i.
    #[inline(always)]
    fn premise(&self, i: usize, m: &Measures<L>, decision: Decision) -> bool {
        if self.options.noisy || self.mismatched {
            (m.kappa_v.0[i] <= self.kappa_max_true[i]) & (m.dist.0[i] <= self.supervisor.delta_m[i])
        } else {
            decision.premise
        }
    }

    /// A trajectory's point of lane i.
    #[inline(always)]
    fn sample(&self, i: usize, k: u64, s: State, sigma: u8, theta_ref: f64) -> Sample {
        Sample {
            k,
            t: k as f64 * self.dt,
            state: s,
            sigma,
            phi: lane_at(|x, y| self.potential.phi_v(x, y), i, s[X], s[Y]),
            kappa_v: self.robots[i].plant.kappa_v(s[V]),
            theta_ref,
        }
    }
}

/// What the run carries from step to step besides the state, per lane.
struct Step<const L: usize> {
    signal: Signal<L>,
    balance: Balance<L>,
    claims: [Claims<SwitchRecord>; L],
    /// The lane's run has ended (diverged or collided), or it is padding.
    done: [bool; L],
    /// Where a diverged or collided lane stopped: its status, state and effort.
    stopped: [Option<(Status, State, f64)>; L],
    trajectories: Vec<Vec<Sample>>,
    /// This step's measurement instants, and each lane's drift of the balance.
    instant: [bool; L],
    drift: [f64; L],
    /// The rotating supervisor's theta_ref (rotating.rs), where it runs; and the step each
    /// lane's run ended at.
    rotation: Option<Rotation<L>>,
    k_end: [u64; L],
    /// This step's lanes that the rotating supervisor must attend to.
    turning: [bool; L],
}

impl<const L: usize> Step<L> {
    /// Lane i after step k, off the common path: it switches, stops, crosses the boundary of
    /// L_{delta_o^2} or breaks the energy balance.
    #[inline(always)]
    fn attend<P: Potential<Lanes<L>>>(
        &mut self,
        pack: &Pack<'_, L, P>,
        i: usize,
        at: &At<'_, L>,
        look: Look,
        effort: f64,
        piece: Option<(f64, Hermite)>,
    ) {
        let t = at.t;
        if !look.finite {
            let state = lane_state(at.s, i);
            let lost = state.iter().any(|c| !c.is_finite());
            let status = if lost {
                Status::Diverged
            } else {
                Status::Collided
            };
            // the effort so far includes this last step
            self.stopped[i] = Some((status, state, effort));
            self.done[i] = true;
            self.k_end[i] = at.k;
            return;
        }
        match piece {
            // located: the entry at the crossing of phi_v = delta_o^2 on the step's dense
            // output (of its piece after a switch), from t0
            Some((t0, p)) if look.now_inside & !self.claims[i].inside() => {
                let level = pack.supervisor.level[i];
                let phi = |z: State| lane_at(|x, y| pack.potential.phi_v(x, y), i, z[X], z[Y]);
                self.claims[i].on_cross(t0 + enter_crossing(&p, |z| phi(z) - level), true);
            }
            _ => self.claims[i].on_step(t, look.now_inside),
        }
        if let (true, Some(rotation)) = (look.turning, &mut self.rotation) {
            rotation.on_step(i, at.k, look.seen_inside);
        }
        if self.balance.breaking(i, look.drift) {
            self.balance.breaks(i, t);
        }
        if look.switch {
            self.switch(pack, i, at, pack.premise(i, &at.m, look.decision));
        }
    }

    /// Lane i switches in step k at the instant `at.t`, in the state `at.s` (at t_k on the grid,
    /// inside the step where located): the new signal, a new segment of the balance, and what
    /// the claims and the log keep of the switch.
    #[inline(always)]
    fn switch<P: Potential<Lanes<L>>>(
        &mut self,
        pack: &Pack<'_, L, P>,
        i: usize,
        at: &At<'_, L>,
        premise: bool,
    ) {
        let At { k, t, s, ref m } = *at;
        let (x, y) = (s[X].0[i], s[Y].0[i]);
        let (phi, kappa_v, dist) = (m.phi.0[i], m.kappa_v.0[i], m.dist.0[i]);
        let signal = &mut self.signal;
        signal.flip(i, k, t);
        signal.phi_last[i] = m.seen.0.0[i];
        let energy = self.balance.energy(s, m.kappa_v, m.phi, signal.theta_sigma);
        self.balance.rebase(i, energy.0[i]);
        let normal = signal.normals[i][usize::from(signal.sigma[i] - 1)];
        let new = (Lanes::splat(normal.0), Lanes::splat(normal.1));
        let dist_new = lane_at(|x, y| pack.potential.dist_along(x, y, new), i, x, y);
        let ratio = dist_new / phi.sqrt();
        let sigma = signal.sigma[i];
        let level = pack.supervisor.level[i];
        let seen = Switch::measured(
            t,
            sigma,
            (phi, kappa_v, dist, ratio),
            premise,
            pack.kappa_max_true[i],
            pack.supervisor.delta_m[i],
            level,
        );
        self.claims[i].on_switch(seen, |n| SwitchRecord {
            i: n,
            k,
            t,
            sigma,
            x,
            y,
            phi,
            kappa_v,
            dist,
            ratio,
            premise,
        });
    }

    /// Events (docs/semantics.md, "Switching instants"): located lanes whose supervisor says
    /// "switch" at t_k have the instant located as the latest crossing of its conditions on the
    /// step's dense output; where it falls inside the step, the step is redone (RK4 to t*, the
    /// switch there, RK4 to t_k) and its effort and dissipation summed over the pieces. Returns
    /// the dense output (its start time and piece) on which each located lane's entry into
    /// L_{delta_o^2} is to be located.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn locate<P: Potential<Lanes<L>>>(
        &mut self,
        pack: &Pack<'_, L, P>,
        drive: &mut Drive<'_, L, P>,
        k: u64,
        start: &Start<L>,
        s: &mut State<Lanes<L>>,
        effort: &mut Lanes<L>,
        looks: &mut [Look; L],
    ) -> [Option<(f64, Hermite)>; L] {
        let mut pieces: [Option<(f64, Hermite)>; L] = [None; L];
        let wanted = |i: usize| {
            let l = looks[i];
            pack.located[i]
                & !self.done[i]
                & l.finite
                & (l.switch | (l.now_inside != self.claims[i].inside()))
        };
        if !(0..pack.n).any(wanted) {
            return pieces;
        }
        let dt = pack.dt;
        let t_prev = (k - 1) as f64 * dt;
        // The step's first stage again, rather than kept from every step: the drive is as the step
        // began (its signal changes only below), and a located lane is noiseless and unsampled, so
        // its lanes come out bit for bit as they did (other lanes' results are not used).
        let (k1, u1, heading) = drive.first_stage(&start.s);
        // the dense output's end derivative, under the signal the step ran with
        let f_end = drive.eval_with(s, s[THETA].sin_cos());
        let mut split = [false; L];
        let mut tau = [0.0f64; L];
        let mut premise_at = [false; L];
        for i in (0..pack.n).filter(|&i| wanted(i)) {
            let p = hermite(i, (&start.s, &k1), (s, &f_end), dt);
            pieces[i] = Some((t_prev, p));
            if !looks[i].switch {
                continue;
            }
            let robot = &pack.robots[i];
            let sup = pack.supervisor.lane(i);
            let normal = (
                Lanes::splat(self.signal.normal.0.0[i]),
                Lanes::splat(self.signal.normal.1.0[i]),
            );
            let dist_at = |z: State| {
                lane_at(
                    |x, y| pack.potential.dist_along(x, y, normal),
                    i,
                    z[X],
                    z[Y],
                )
            };
            let phi_at = |z: State| lane_at(|x, y| pack.potential.phi_v(x, y), i, z[X], z[Y]);
            let one = self.signal.sigma[i] == 1;
            // each just inside its bound (LOCATE_INSIDE), so that the switch's own state meets it
            let below = 1.0 - LOCATE_INSIDE;
            let c1 = |h: f64| robot.estimate.kappa_v(p.at(h)[V]) - sup.kappa_max * below;
            let c2 = |h: f64| dist_at(p.at(h)) - sup.delta_m * below;
            let c3 = |h: f64| {
                if one {
                    sup.level * (1.0 + LOCATE_INSIDE) - phi_at(p.at(h))
                } else {
                    -1.0
                }
            };
            let due = self.signal.due[i];
            let dwell = |h: f64| (due - t_prev) - h;
            let phi_last = self.signal.phi_last[i];
            let c4 = |h: f64| {
                let z = p.at(h);
                robot.estimate.kappa_v(z[V]) + phi_at(z) - phi_last * below
            };
            let onset_at = match pack.supervisor.kind {
                SupervisorKind::Theorem => onset(&[&c1, &c2, &c3, &dwell], dt),
                SupervisorKind::Strict => onset(&[&c1, &c2, &c3, &dwell, &c4], dt),
                SupervisorKind::Dwell => onset(&[&c3, &dwell], dt),
            };
            if onset_at < dt {
                split[i] = true;
                tau[i] = onset_at;
            }
        }
        if !split.iter().any(|&x| x) {
            return pieces;
        }
        let h1 = Lanes::from_fn(|i| if split[i] { tau[i] } else { 0.0 });
        let h2 = Lanes::from_fn(|i| if split[i] { dt - tau[i] } else { 0.0 });
        let (star, lost1) = rk4_step_by(&*drive, &start.s, heading, k1, h1);
        // a switch at the step's start keeps its state as it is
        let moved: [bool; L] = std::array::from_fn(|i| tau[i] > 0.0);
        let star = State::from_fn(|j, _| Lanes::select(moved, star[j], start.s[j]));
        let f_old = drive.eval_with(&star, star[THETA].sin_cos());
        let m_star = pack.measures(&star, &drive.error, self.signal.normal);
        // The switch takes its conditions on the state it switches in (RK4's at t*, which differs
        // from the dense output's by O(dt^4)), and so do its claims: located just inside their
        // bounds they hold there; where rounding misses one anyway, the switch is at t_k, where
        // they held. The premise (1)-2) with the true m) is judged there too.
        for i in 0..pack.n {
            if !split[i] {
                continue;
            }
            let (phi, kappa, dist) = (m_star.seen.0.0[i], m_star.seen.1.0[i], m_star.seen.2.0[i]);
            let sigma = self.signal.sigma[i];
            let again = pack.supervisor.lane(i).decide_dwelt(
                true,
                sigma,
                phi,
                kappa,
                dist,
                self.signal.phi_last[i],
            );
            premise_at[i] = pack.premise(i, &m_star, again);
            split[i] = again.switch;
        }
        let dissipated_star = start.dissipated + lost1;
        for i in (0..pack.n).filter(|&i| split[i]) {
            let t_star = t_prev + tau[i];
            // the level set at the switch instant
            let level = pack.supervisor.level[i];
            let now_inside = m_star.phi.0[i] <= level;
            if now_inside != self.claims[i].inside() {
                let t_cross = if now_inside {
                    let p = hermite(i, (&start.s, &k1), (&star, &f_old), tau[i]);
                    let phi = |z: State| lane_at(|x, y| pack.potential.phi_v(x, y), i, z[X], z[Y]);
                    t_prev + enter_crossing(&p, |z| phi(z) - level)
                } else {
                    t_star
                };
                self.claims[i].on_cross(t_cross, now_inside);
            }
            // the balance's new segment begins with what was dissipated up to t*
            self.balance.dissipated.0[i] = dissipated_star.0[i];
            let at = At {
                k,
                t: t_star,
                s: &star,
                m: m_star,
            };
            self.switch(pack, i, &at, premise_at[i]);
        }
        drive.theta_sigma = self.signal.theta_sigma;
        let (k1_star, u_star, heading_star) = drive.first_stage(&star);
        let (end, lost2) = rk4_step_by(&*drive, &star, heading_star, k1_star, h2);
        let u1_square = u1[0] * u1[0] + u1[1] * u1[1];
        let u_star_square = u_star[0] * u_star[0] + u_star[1] * u_star[1];
        let split_effort = start.effort + u1_square * h1 + u_star_square * h2;
        let split_dissipated = dissipated_star + lost2;
        for i in (0..pack.n).filter(|&i| split[i]) {
            for j in 0..5 {
                s[j].0[i] = end[j].0[i];
            }
            effort.0[i] = split_effort.0[i];
            self.balance.dissipated.0[i] = split_dissipated.0[i];
        }
        // what the rest of the step sees at t_k, after the switch
        let f_new = drive.eval_with(s, s[THETA].sin_cos());
        let m = pack.measures(s, &drive.error, self.signal.normal);
        let energy = self
            .balance
            .energy(s, m.kappa_v, m.phi, self.signal.theta_sigma);
        let drift = self.balance.drift(energy);
        for i in (0..pack.n).filter(|&i| split[i]) {
            // the step's drift is that of the state it ends in, on the segment begun at t*
            // (docs/semantics.md, "Energy balance"), not that of the step it replaced
            let finite = s
                .iter()
                .fold(m.clearance.0[i] > 0.0, |f, c| f & c.0[i].is_finite());
            self.balance
                .retrack(i, start.drift_max[i], finite, drift[i]);
            pieces[i] = Some((
                t_prev + tau[i],
                hermite(i, (&star, &k1_star), (s, &f_new), dt - tau[i]),
            ));
            looks[i] = Look {
                finite,
                now_inside: m.phi.0[i] <= pack.supervisor.level[i],
                decision: Decision {
                    switch: false,
                    premise: true,
                },
                switch: false,
                drift: drift[i],
                // a located lane is never a rotating one (run_pack_in)
                seen_inside: m.seen.0.0[i] <= pack.supervisor.level[i],
                turning: false,
            };
        }
        pieces
    }

    /// The state of every running lane at step k, into its trajectory.
    #[inline(always)]
    fn record<P: Potential<Lanes<L>>>(
        &mut self,
        pack: &Pack<'_, L, P>,
        k: u64,
        s: &State<Lanes<L>>,
    ) {
        for i in (0..pack.n).filter(|&i| !self.done[i]) {
            let theta_ref = self.theta_ref(i, k);
            let point = pack.sample(i, k, lane_state(s, i), self.signal.sigma[i], theta_ref);
            self.trajectories[i].push(point);
        }
    }

    /// Lane i's spring reference at t_k.
    #[inline(always)]
    fn theta_ref(&self, i: usize, k: u64) -> f64 {
        match &self.rotation {
            Some(rotation) => rotation.theta_ref(i, k),
            None => self.signal.theta_sigma.0[i],
        }
    }

    /// Each robot's run, from the final state and effort of the pack.
    #[inline(always)]
    fn finish<P: Potential<Lanes<L>>>(
        self,
        pack: &Pack<'_, L, P>,
        s: &State<Lanes<L>>,
        effort: Lanes<L>,
    ) -> Vec<RobotRun> {
        let stops: Vec<(f64, u64, f64)> = (0..pack.n)
            .map(|i| match &self.rotation {
                Some(rotation) => rotation.summary(i, self.k_end[i]),
                None => (self.signal.theta_sigma.0[i], 0, f64::NAN),
            })
            .collect();
        let Step {
            signal,
            balance,
            claims,
            stopped,
            trajectories,
            ..
        } = self;
        claims
            .into_iter()
            .zip(trajectories)
            .take(pack.n)
            .enumerate()
            .map(|(i, (claims, trajectory))| {
                let r = &pack.robots[i];
                let (energy_drift, t_inaccurate) = balance.summary(i);
                let (status, state, effort) = stopped[i].unwrap_or_else(|| {
                    let status = if t_inaccurate.is_nan() {
                        Status::Ok
                    } else {
                        Status::Inaccurate
                    };
                    (status, lane_state(s, i), effort.0[i])
                });
                let (verdict, switches) = claims.finish(status);
                let phi = lane_at(|x, y| pack.potential.phi_v(x, y), i, state[X], state[Y]);
                let margins = Margins {
                    phi_decreasing: verdict.margin_phi_decreasing,
                    at_most_one_inside: verdict.margin_at_most_one_inside,
                    premise: verdict.margin_premise,
                    entered: 1.0 - phi / pack.supervisor.level[i],
                    ratio: if verdict.ratio_min.is_nan() {
                        f64::INFINITY
                    } else {
                        verdict.ratio_min / r.c_m - 1.0
                    },
                };
                let outcome = Outcome {
                    state,
                    sigma: signal.sigma[i],
                    phi,
                    kappa_v: r.plant.kappa_v(state[V]),
                    n_switch: verdict.n_switch,
                    n_switch_inside: verdict.n_switch_inside,
                    t_last_switch: verdict.t_last_switch,
                    t_enter: verdict.t_enter,
                    c_m: r.c_m,
                    kappa_max: pack.supervisor.kappa_max[i],
                    phi_decreasing: verdict.phi_decreasing,
                    premise_all: verdict.premise_all,
                    ratio_min: verdict.ratio_min,
                    effort,
                    energy_drift,
                    t_inaccurate,
                    status,
                    margins,
                    theta_ref: stops[i].0,
                    n_stop: stops[i].1,
                    t_stop: stops[i].2,
                };
                RobotRun {
                    outcome,
                    switches,
                    trajectory,
                }
            })
            .collect()
    }
}

#[inline(always)]
fn run_pack_in<const L: usize, P: Potential<Lanes<L>>, const LOCATES: bool, const ROTATES: bool>(
    potential: P,
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    let robot = |i: usize| pad(robots, i);
    let dt = settings.dt;
    let plant = Plant::gather(|i| robot(i).plant);
    let estimate = Plant::gather(|i| robot(i).estimate);
    let gains = Gains::gather(|i| robot(i).gains);
    // only the chosen law is built
    let (switching, baseline);
    let law = match settings.controller {
        Controller::Switching => {
            switching = ControlLaw {
                plant,
                estimate,
                gains,
                potential,
                decouple: settings.decouple,
            };
            Law::Switching(&switching)
        }
        Controller::Polar => {
            baseline = PolarLaw {
                gains: PolarGains::gather(|i| robot(i).polar),
                estimate,
                x_d: gather(robots, |r| r.potential.x_d),
                y_d: gather(robots, |r| r.potential.y_d),
                theta_d: gather(robots, |r| r.theta[0]),
            };
            Law::Polar(&baseline)
        }
    };
    let wheels = Wheels::gather(|i| robot(i).wheels);
    // the rotating supervisor turns theta_ref instead of switching sigma (its instance: Within)
    let supervised = settings.controller.supervised() && !ROTATES;
    let n_c: [u64; L] = std::array::from_fn(|i| robot(i).n_c);
    let options = Options {
        noisy: robots.iter().any(|r| r.sensor.is_noisy()),
        sampled: n_c.iter().any(|&p| p > 0),
        saturating: robots.iter().any(|r| r.wheels.tau_max.is_finite()),
    };
    // noisy and sampled lanes' supervisor runs on samples: they keep the grid
    // and the rotating supervisor has no switch to locate: its halts are exact (rotating.rs)
    let located: [bool; L] = std::array::from_fn(|i| {
        let r = robot(i);
        LOCATES && n_c[i] == 0 && !r.sensor.is_noisy()
    });
    let pack = Pack {
        robots,
        n: robots.len().min(L),
        dt,
        potential,
        plant,
        estimate,
        supervisor: PackSupervisor::<L>::new(std::array::from_fn(|i| {
            robot(i).supervisor(settings.supervisor, dt)
        })),
        kappa_max_true: std::array::from_fn(|i| robot(i).kappa_max()),
        n_c,
        sensors: PackSensor::new(std::array::from_fn(|i| robot(i).sensor)),
        options,
        supervised,
        mismatched: robots.iter().any(|r| r.estimate != r.plant),
        located,
        events: located.iter().take(robots.len().min(L)).any(|&e| e),
    };
    let mut s: State<Lanes<L>> = State::from_fn(|j, _| gather(robots, |r| r.initial[j]));
    let signal = Signal::<L>::new(robots, pack.supervisor.n_d, located, dt);
    let checked: [bool; L] = std::array::from_fn(|i| {
        let r = robot(i);
        // the law (6) on the true state: the rotating supervisor's lanes too (their reference's
        // work is in the balance's rate: drive.rs, Turning)
        settings.controller.supervised()
            && r.n_c == 0
            && !r.sensor.is_noisy()
            && !r.wheels.tau_max.is_finite()
    });
    let phi0 = potential.phi_v(s[X], s[Y]);
    let mut balance = Balance::new(plant.inertia, gains.k_w, checked);
    let e0 = balance.energy(&s, plant.kappa_v(s[V]), phi0, signal.theta_sigma);
    (0..L).for_each(|i| balance.rebase(i, e0.0[i]));
    let mut step = Step {
        signal,
        balance,
        claims: std::array::from_fn(|i| {
            Claims::new(phi0.0[i] <= pack.supervisor.level[i], settings.log_switches)
        }),
        done: std::array::from_fn(|i| i >= pack.n),
        stopped: [None; L],
        trajectories: vec![Vec::new(); L],
        instant: [true; L],
        drift: [0.0; L],
        rotation: None,
        k_end: [settings.n_steps(); L],
        turning: [false; L],
    };
    let mut drive = Drive {
        plant,
        law,
        wheels: &wheels,
        options,
        theta_sigma: step.signal.theta_sigma,
        error: State::from_element(Lanes::splat(0.0)),
        sampled: std::array::from_fn(|i| n_c[i] > 0),
        held: Vector2::from_element(Lanes::splat(0.0)),
    };
    if options.noisy {
        pack.measure(&mut drive.error, &[true; L], 0);
    }
    if ROTATES {
        // theta_ref starts at theta_sigma(0), armed where the supervisor sees the start in L
        let seen = pack.measures(&s, &drive.error, step.signal.normal).seen.0;
        let rotation = Rotation::new(
            std::array::from_fn(|i| robot(i).omega_r),
            std::array::from_fn(|i| robot(i).theta[0]),
            step.signal.theta_sigma.0,
            std::array::from_fn(|i| seen.0[i] <= pack.supervisor.level[i]),
            dt,
        );
        step.rotation = Some(rotation);
    }
    if options.sampled {
        drive.held = drive.control(&s, s[THETA].sin_cos());
    }
    let recording = |k: u64| {
        settings
            .record_every
            .is_some_and(|every| k % every as u64 == 0)
    };
    if recording(0) {
        step.record(&pack, 0, &s);
    }

    let mut effort = Lanes::<L>::splat(0.0);
    for k in 1..=settings.n_steps() {
        if k % CANCEL_POLL == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        drive.theta_sigma = step.signal.theta_sigma;
        // (only the rotating instance is compiled with the rotation)
        let rotation = if ROTATES {
            step.rotation.as_ref()
        } else {
            None
        };
        // the spring's reference at t_k, for the balance: theta_sigma, or theta_ref(t_k)
        let (spent, start, (next, lost), spring) = match rotation {
            None => {
                let (k1, u1, heading) = drive.first_stage(&s);
                // where a step is split at an event, it is redone from here
                // (an `if`, not bool::then: a closure here would lose the kernel's target features)
                let start = if LOCATES && pack.events {
                    Some(Start {
                        s,
                        effort,
                        dissipated: step.balance.dissipated,
                        drift_max: step.balance.drift_max(),
                    })
                } else {
                    None
                };
                let spring = step.signal.theta_sigma;
                let spent = (u1[0] * u1[0] + u1[1] * u1[1]) * dt;
                (
                    spent,
                    start,
                    rk4_step_from(&drive, &s, heading, k1, dt),
                    spring,
                )
            }
            Some(rotation) => {
                // theta_ref at every stage's time (rotating.rs); rotating lanes are not located
                let turning = Turning {
                    drive: &drive,
                    turn: rotation.turn(k),
                    k_w: gains.k_w,
                };
                let spring = turning.turn.at(Lanes::splat(dt));
                let (next, lost, spent) = turning.step(&s, dt);
                (spent, None, (next, lost), spring)
            }
        };
        effort += spent;
        s = next;
        step.balance.dissipated += lost;
        step.instant = pack.instants(k);
        if options.noisy {
            pack.measure(&mut drive.error, &step.instant, k);
        }
        let m = pack.measures(&s, &drive.error, step.signal.normal);
        let energy = step.balance.energy(&s, m.kappa_v, m.phi, spring);
        step.drift = step.balance.drift(energy);
        if let (true, Some(rotation)) = (ROTATES, &step.rotation) {
            // outside the lane loop below, which stays branch-free; a plain loop, no closure
            for i in 0..L {
                let inside = m.seen.0.0[i] <= pack.supervisor.level[i];
                step.turning[i] = rotation.due(i, k, inside) & step.instant[i];
            }
        }

        // The common case is branch-free over the lanes; a lane that switches, stops, crosses
        // the boundary of L_{delta_o^2} or breaks the balance takes the slow path.
        let mut attention = false;
        for i in 0..L {
            let look = pack.look(i, k, &s, &m, &step);
            let running = !step.done[i];
            let breaks = step.balance.track(i, running & look.finite, look.drift);
            let crossed = look.now_inside != step.claims[i].inside();
            attention |= running
                & (look.switch | !look.finite | crossed | breaks | (ROTATES & look.turning));
        }
        if attention {
            let mut looks: [Look; L] = std::array::from_fn(|i| pack.look(i, k, &s, &m, &step));
            let pieces = match &start {
                Some(start) => {
                    step.locate(&pack, &mut drive, k, start, &mut s, &mut effort, &mut looks)
                }
                None => [None; L],
            };
            let at = At {
                k,
                t: k as f64 * dt,
                s: &s,
                m,
            };
            for (i, &look) in looks.iter().enumerate().take(pack.n) {
                if !step.done[i] {
                    step.attend(&pack, i, &at, look, effort.0[i], pieces[i]);
                }
            }
            if step.done.iter().all(|&d| d) {
                break;
            }
        }
        // Sampled lanes take a new input at their instants, after the supervisor.
        if options.sampled {
            drive.theta_sigma = step.signal.theta_sigma;
            if let (true, Some(rotation)) = (ROTATES, &step.rotation) {
                // the input held from t_k pulls to theta_ref(t_k)
                drive.theta_sigma = Lanes::from_fn(|i| rotation.theta_ref(i, k));
            }
            drive.resample(&s, &step.instant, pack.n);
        }
        if recording(k) {
            step.record(&pack, k, &s);
        }
    }
    Some(step.finish(&pack, &s, effort))
}
