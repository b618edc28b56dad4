//! The closed-loop run of a pack of L teams of one size n stepped together in lanes: robot k's
//! component c of every team of the pack is one `Lanes<L>`, so the team law, RK4 and the
//! supervisor's quantities are the robots' lane-wise arithmetic and vectorize the same way.
//! Lanes never mix, so a team's result does not depend on L or on its pack mates.
//!
//! Why teams in lanes and not a team's members: a team's Laplacian couples its members, which in
//! lanes would need shuffles across them, and teams of 4 would fill a quarter of a 16-lane pack;
//! teams of one size in lanes need no shuffle and fill every lane whatever n is.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DVector;

use crate::claims::{Claims, Switch};
use crate::params::Settings;
use crate::real::{Lanes, Real, turn};
use crate::status::Status;
use crate::subnormal::flush_subnormals;
use crate::supervisor::{Decision, PackSupervisor};
use crate::team::control::TeamLaw;
use crate::team::params::Team;
use crate::team::potentials::{dist_along, phi_v};
use crate::team::run::{TeamOutcome, TeamRun, TeamSample, TeamSwitch};

/// A run looks at the cancel flag every this many robot-steps (n robots: every ~4096/n steps,
/// so that Ctrl-C stays prompt for large teams too).
const CANCEL_POLL: u64 = 4096;

/// One quantity of every team of the pack (padding lanes repeat team 0).
#[inline(always)]
fn gather<const L: usize>(teams: &[&Team], f: impl Fn(&Team) -> f64) -> Lanes<L> {
    Lanes::from_fn(|i| f(teams.get(i).unwrap_or(&teams[0])))
}

/// The law of the pack: lane i is team i's.
#[inline(always)]
fn pack_law<const L: usize>(teams: &[&Team], decouple: bool) -> TeamLaw<Lanes<L>> {
    let n = teams[0].n();
    let per_robot = |f: &dyn Fn(&crate::model::Plant) -> f64| -> Vec<Lanes<L>> {
        (0..n)
            .map(|k| gather(teams, |t| f(&t.members[k].plant)))
            .collect()
    };
    TeamLaw {
        graph: teams[0].potentials.graph,
        md: per_robot(&|p| p.m * p.d),
        inv_m: per_robot(&|p| 1.0 / p.m),
        inv_inertia: per_robot(&|p| 1.0 / p.inertia),
        b: gather(teams, |t| t.gains.b),
        b_w: gather(teams, |t| t.gains.b_w),
        k_w: gather(teams, |t| t.gains.k_w),
        k_v: gather(teams, |t| t.potentials.k_v),
        k_theta: gather(teams, |t| t.potentials.k_theta),
        decouple,
    }
}

/// RK4 of the pack's teams with its stage buffers (allocated once per run, not per step).
struct Stepper<const L: usize> {
    law: TeamLaw<Lanes<L>>,
    k1: Vec<Lanes<L>>,
    k2: Vec<Lanes<L>>,
    k3: Vec<Lanes<L>>,
    k4: Vec<Lanes<L>>,
    z: Vec<Lanes<L>>,
    /// (sin, cos) of every robot's heading at the step's start, and at the current stage.
    heading: Vec<(Lanes<L>, Lanes<L>)>,
    turned: Vec<(Lanes<L>, Lanes<L>)>,
}

impl<const L: usize> Stepper<L> {
    fn new(law: TeamLaw<Lanes<L>>, s: &[Lanes<L>]) -> Self {
        let zero = Lanes::splat(0.0);
        let n = law.n();
        Self {
            law,
            k1: s.to_vec(),
            k2: s.to_vec(),
            k3: s.to_vec(),
            k4: s.to_vec(),
            z: s.to_vec(),
            heading: vec![(zero, zero); n],
            turned: vec![(zero, zero); n],
        }
    }

    /// One classical RK4 step of every team from s, sigma (so theta_sigma) held over it. As the
    /// robots' step (crate::integrator::rk4_step_from), one sin/cos reduction per robot: the
    /// later stages turn the step's heading through their increment of theta.
    #[inline(always)]
    fn step(&mut self, s: &mut [Lanes<L>], theta_sigma: Lanes<L>, dt: f64) {
        let Self {
            law,
            k1,
            k2,
            k3,
            k4,
            z,
            heading,
            turned,
        } = self;
        let n = law.n();
        for (h, &theta) in heading.iter_mut().zip(&s[2 * n..3 * n]) {
            *h = theta.sin_cos();
        }
        law.derivative(s, heading, theta_sigma, k1);
        stage(s, heading, k1, 0.5 * dt, z, turned);
        law.derivative(z, turned, theta_sigma, k2);
        stage(s, heading, k2, 0.5 * dt, z, turned);
        law.derivative(z, turned, theta_sigma, k3);
        stage(s, heading, k3, dt, z, turned);
        law.derivative(z, turned, theta_sigma, k4);
        let sixth = dt / 6.0;
        for (j, s) in s.iter_mut().enumerate() {
            *s += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * sixth;
        }
    }
}

/// z = s + h k, and its headings: those of s turned through h k_theta.
#[inline(always)]
fn stage<const L: usize>(
    s: &[Lanes<L>],
    heading: &[(Lanes<L>, Lanes<L>)],
    k: &[Lanes<L>],
    h: f64,
    z: &mut [Lanes<L>],
    turned: &mut [(Lanes<L>, Lanes<L>)],
) {
    for ((z, &s), &k) in z.iter_mut().zip(s).zip(k) {
        *z = s + k * h;
    }
    let n = heading.len();
    for (r, turned) in turned.iter_mut().enumerate() {
        let theta = 2 * n + r;
        *turned = turn(heading[r], k[theta] * h, z[theta]);
    }
}

/// One team's bookkeeping: Theorem 1's claims (the robots' own accumulator, in p_e space), how
/// the run ended and what it recorded.
struct Books {
    claims: Claims<TeamSwitch>,
    status: Status,
    /// The state where a diverged run stopped.
    stopped_at: Option<DVector<f64>>,
    trajectory: Vec<TeamSample>,
}

/// Lane i of the pack's state, as one team's state.
fn lane_state<const L: usize>(s: &[Lanes<L>], i: usize) -> DVector<f64> {
    DVector::from_iterator(s.len(), s.iter().map(|c| c.0[i]))
}

fn sample(team: &Team, k: u64, dt: f64, s: DVector<f64>, sigma: u8) -> TeamSample {
    TeamSample {
        k,
        t: k as f64 * dt,
        measures: team.measure(&s),
        state: s,
        sigma,
    }
}

/// Run up to L teams of one size together over [0, t_end]; None if `cancel` was raised
/// meanwhile. Inlined into each CPU-feature variant of the team batch, so that its lane loops
/// are compiled for that instruction set. Subnormals are flushed to zero, as in the robots' runs.
#[inline(always)]
pub fn run_pack<const L: usize>(
    teams: &[&Team],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<TeamRun>> {
    let _flush = flush_subnormals();
    let live = teams.len().min(L);
    let team = |i: usize| teams.get(i).unwrap_or(&teams[0]);
    let n = teams[0].n();
    debug_assert!(
        teams.iter().all(|t| t.n() == n),
        "a pack holds teams of one size"
    );
    let dt = settings.dt;
    let graph = teams[0].potentials.graph;
    let law = pack_law::<L>(teams, settings.decouple);
    let k_v = law.k_v;
    let m: Vec<Lanes<L>> = (0..n)
        .map(|k| gather(teams, |t| t.members[k].plant.m))
        .collect();
    let supervisor = PackSupervisor::<L>::new(std::array::from_fn(|i| {
        team(i).supervisor(settings.supervisor, dt)
    }));
    let mut s: Vec<Lanes<L>> = (0..5 * n)
        .map(|j| gather(teams, |t| t.members[j % n].initial[j / n]))
        .collect();
    let mut stepper = Stepper::new(law, &s);

    // The unit normals (cos, sin) of theta_1 and theta_2 per team, as dist_to_t_sigma takes them.
    let normals: [[(f64, f64); 2]; L] = std::array::from_fn(|i| {
        team(i).theta.map(|theta| {
            let (sin, cos) = theta.sin_cos();
            (cos, sin)
        })
    });
    let mut sigma: [u8; L] = std::array::from_fn(|i| team(i).sigma0);
    let normal_lanes = |sigma: &[u8; L], j: usize| {
        Lanes::<L>::from_fn(|i| {
            let normal = normals[i][usize::from(sigma[i] - 1)];
            if j == 0 { normal.0 } else { normal.1 }
        })
    };
    let mut normal = (normal_lanes(&sigma, 0), normal_lanes(&sigma, 1));
    let mut theta_sigma = Lanes::<L>::from_fn(|i| team(i).theta_sigma(sigma[i]));
    let mut k_last = [0u64; L];
    let phi0 = phi_v(graph, k_v, &s[..n], &s[n..2 * n]);
    let mut done: [bool; L] = std::array::from_fn(|i| i >= live); // padding lanes never report
    let mut books: Vec<Books> = (0..live)
        .map(|i| Books {
            claims: Claims::new(phi0.0[i] <= supervisor.level[i], settings.log_switches),
            status: Status::Ok,
            stopped_at: None,
            trajectory: Vec::new(),
        })
        .collect();
    if settings.record_every.is_some() {
        for (i, b) in books.iter_mut().enumerate() {
            b.trajectory
                .push(sample(team(i), 0, dt, lane_state(&s, i), sigma[i]));
        }
    }

    let poll = (CANCEL_POLL / n as u64).max(1);
    for k in 1..=settings.n_steps() {
        if k % poll == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        stepper.step(&mut s, theta_sigma, dt);
        let (x, y, v) = (&s[..n], &s[n..2 * n], &s[3 * n..4 * n]);
        let finite = s.iter().fold([true; L], |all, c| {
            let f = c.is_finite();
            std::array::from_fn(|i| all[i] & f[i])
        });
        let phi = phi_v(graph, k_v, x, y);
        let mut kappa_v = Lanes::<L>::splat(0.0);
        for (m, &v) in m.iter().zip(v) {
            kappa_v += *m * v * v * 0.5; // m_k v_k^2 / 2, as Plant::kappa_v
        }
        let dist = dist_along(x, y, normal);

        // The common case is branch-free over the lanes; a lane that switches, stops being
        // finite or crosses the boundary of the level set takes the slow path below.
        let decisions: [Decision; L] = std::array::from_fn(|i| {
            supervisor
                .lane(i)
                .decide(k - k_last[i], sigma[i], phi.0[i], kappa_v.0[i], dist.0[i])
        });
        let mut attention = false;
        for (i, b) in books.iter().enumerate() {
            let now_inside = phi.0[i] <= supervisor.level[i];
            let crossed = now_inside != b.claims.inside();
            attention |= !done[i] & (decisions[i].switch | !finite[i] | crossed);
        }
        let recording = settings.record_every.is_some_and(|e| k % e as u64 == 0);
        if attention || recording {
            let t = k as f64 * dt;
            for i in 0..live {
                if done[i] {
                    continue;
                }
                let b = &mut books[i];
                if !finite[i] {
                    b.status = Status::Diverged;
                    b.stopped_at = Some(lane_state(&s, i));
                    done[i] = true;
                    continue;
                }
                b.claims.on_step(t, phi.0[i] <= supervisor.level[i]);
                let decision = decisions[i];
                if decision.switch {
                    let me = team(i);
                    let state = lane_state(&s, i);
                    sigma[i] = 3 - sigma[i];
                    k_last[i] = k;
                    theta_sigma.0[i] = me.theta_sigma(sigma[i]);
                    (normal.0.0[i], normal.1.0[i]) = normals[i][usize::from(sigma[i] - 1)];
                    let ratio = me.dist(&state, sigma[i]) / phi.0[i].sqrt();
                    let at = Switch::measured(
                        t,
                        sigma[i],
                        (phi.0[i], kappa_v.0[i], dist.0[i], ratio),
                        decision.premise,
                        supervisor.kappa_max[i],
                        supervisor.delta_m[i],
                        supervisor.level[i],
                    );
                    let new_sigma = sigma[i];
                    b.claims.on_switch(at, |n| TeamSwitch {
                        i: n,
                        k,
                        t,
                        sigma: new_sigma,
                        measures: me.measure(&state),
                        dist: dist.0[i],
                        ratio,
                        premise: decision.premise,
                    });
                }
                if recording {
                    b.trajectory
                        .push(sample(team(i), k, dt, lane_state(&s, i), sigma[i]));
                }
            }
            if done.iter().all(|&d| d) {
                break;
            }
        }
    }

    let runs = books
        .into_iter()
        .enumerate()
        .map(|(i, b)| {
            let me = team(i);
            let state = b.stopped_at.unwrap_or_else(|| lane_state(&s, i));
            let (verdict, switches) = b.claims.finish(b.status);
            let outcome = TeamOutcome {
                measures: me.measure(&state),
                dist: me.dist(&state, sigma[i]),
                state,
                sigma: sigma[i],
                n_switch: verdict.n_switch,
                n_switch_inside: verdict.n_switch_inside,
                t_last_switch: verdict.t_last_switch,
                t_enter: verdict.t_enter,
                c_m: me.c_m,
                kappa_max: supervisor.kappa_max[i],
                phi_decreasing: verdict.phi_decreasing,
                premise_all: verdict.premise_all,
                ratio_min: verdict.ratio_min,
                status: b.status,
            };
            TeamRun {
                outcome,
                switches,
                trajectory: b.trajectory,
            }
        })
        .collect();
    Some(runs)
}
