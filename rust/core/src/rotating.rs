//! The rotating submanifold of the end of Sec. IV ("we may slowly rotate the submanifold more
//! than 2 pi"), the design of docs/presets.md: the spring reference of (6) is theta_ref(t)
//! instead of the constant theta_sigma. It turns at the constant rate omega_r while (x, y) is
//! outside L_{delta_o^2}; once inside, it turns on to the next theta_1 + 2 pi n ahead of it and
//! halts there (condition 3) made continuous: theta -> theta_1 without a jump of the reference);
//! if the robot leaves L again, it resumes from where it halted.
//!
//! theta_ref is supervisor state, per lane, outside the RK4 state: within a step it is known in
//! closed form, so every RK4 stage takes it at the stage's own time ([`Turn::at`]). It is kept
//! as an anchor (theta_ref at the step k_a) and the rate, not summed step by step, so that
//! theta_ref(t) = anchor + omega_r (t - k_a dt) holds to one rounding at any time of the run.
//! The L test runs on the grid, at t_k (docs/semantics.md, "The rotating supervisor").

use std::f64::consts::TAU;

use crate::real::Lanes;

/// theta_ref turned on from `anchor` at rate `omega` for a time `elapsed`, never past `stop`
/// in the turning direction (+-inf: no halt ahead).
#[inline(always)]
pub fn clipped(anchor: f64, omega: f64, elapsed: f64, stop: f64) -> f64 {
    let ahead = anchor + omega * elapsed;
    if omega > 0.0 {
        ahead.min(stop)
    } else {
        ahead.max(stop)
    }
}

/// The first angle theta_1 + 2 pi n at or ahead of theta_ref in the direction of omega.
#[inline]
pub fn next_turn(theta_ref: f64, theta_1: f64, omega: f64) -> f64 {
    let turns = (theta_ref - theta_1) / TAU;
    let n = if omega > 0.0 {
        turns.ceil()
    } else {
        turns.floor()
    };
    theta_1 + TAU * n
}

/// theta_ref over one step, for the RK4 stages: per lane the anchor, the rate, the time from the
/// anchor to the step's start, and the halt angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn<const L: usize> {
    anchor: [f64; L],
    omega: [f64; L],
    since: [f64; L],
    stop: [f64; L],
}

impl<const L: usize> Turn<L> {
    /// theta_ref a time tau after the step's start (RK4's stages: 0, h/2, h/2, h).
    #[inline(always)]
    pub fn at(&self, tau: Lanes<L>) -> Lanes<L> {
        // a plain loop, not Lanes::from_fn: a closure here would be compiled apart from the
        // kernel's instruction set
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = clipped(
                self.anchor[i],
                self.omega[i],
                self.since[i] + tau.0[i],
                self.stop[i],
            );
        }
        Lanes(out)
    }

    /// The lanes whose ramp reaches its armed halt in this step (not standing there at its
    /// start), and the time from the step's start to the halt (dt elsewhere, and where the
    /// halt falls on the step's end). Such a step is split at the halt where it falls inside
    /// (drive.rs, Turning::step), and its stages before the halt turn at omega_r, also the
    /// last of a piece that ends on the halt: RK4 takes the rate's limit from the left there.
    #[inline(always)]
    pub fn halt_within(&self, dt: f64) -> ([f64; L], [bool; L]) {
        let mut h = [dt; L];
        let mut halting = [false; L];
        for i in 0..L {
            let to_stop = (self.stop[i] - self.anchor[i]) / self.omega[i] - self.since[i];
            let reached = (self.one(i, dt) == self.stop[i]) & (self.one(i, 0.0) != self.stop[i]);
            halting[i] = reached & (to_stop > 0.0);
            h[i] = if halting[i] { to_stop.min(dt) } else { dt };
        }
        (h, halting)
    }

    /// Lane i's theta_ref a time tau after the step's start.
    #[inline(always)]
    fn one(&self, i: usize, tau: f64) -> f64 {
        clipped(
            self.anchor[i],
            self.omega[i],
            self.since[i] + tau,
            self.stop[i],
        )
    }

    /// The turn up to the halt in the `halting` lanes: unclipped there, so that every stage of
    /// the piece, its last too, turns at omega_r.
    #[inline(always)]
    pub fn until_halt(&self, halting: [bool; L]) -> Self {
        let mut piece = *self;
        for i in (0..L).filter(|&i| halting[i]) {
            piece.stop[i] = f64::INFINITY.copysign(self.omega[i]);
        }
        piece
    }

    /// The turn from the halt on in the lanes split (where h < dt): theta_ref stands at stop.
    #[inline(always)]
    pub fn from_halt(&self, h: [f64; L], dt: f64) -> Self {
        let mut piece = *self;
        for i in (0..L).filter(|&i| h[i] < dt) {
            piece.anchor[i] = self.stop[i];
            piece.since[i] = 0.0;
        }
        piece
    }

    /// theta_ref's rate a time tau after the step's start: omega_r while it turns, 0 once it
    /// stands at its halt.
    #[inline(always)]
    pub fn slope(&self, tau: Lanes<L>) -> Lanes<L> {
        let mut out = [0.0; L];
        for i in 0..L {
            let ahead = self.anchor[i] + self.omega[i] * (self.since[i] + tau.0[i]);
            let turning = if self.omega[i] > 0.0 {
                ahead < self.stop[i]
            } else {
                ahead > self.stop[i]
            };
            out[i] = if turning { self.omega[i] } else { 0.0 };
        }
        Lanes(out)
    }
}

/// The rotating supervisor of a pack, lane by lane: where theta_ref is, where it halts, and
/// what it reports (n_stop halts, the last at t_stop).
#[derive(Debug, Clone, PartialEq)]
pub struct Rotation<const L: usize> {
    omega: [f64; L],
    theta_1: [f64; L],
    /// theta_ref at the end of step k_a (k_a = 0: the start).
    anchor: [f64; L],
    k_a: [u64; L],
    /// Where theta_ref halts: the next theta_1 + 2 pi n once armed (inside L), +-inf before.
    stop: [f64; L],
    /// theta_ref stands at `stop`.
    halted: [bool; L],
    n_stop: [u64; L],
    /// The instant theta_ref last reached `stop` (exact, inside its step).
    t_stop: [f64; L],
    dt: f64,
}

impl<const L: usize> Rotation<L> {
    /// Lanes starting with theta_ref = `theta_ref0`, turning at `omega`, in L (`inside`) or not.
    pub fn new(
        omega: [f64; L],
        theta_1: [f64; L],
        theta_ref0: [f64; L],
        inside: [bool; L],
        dt: f64,
    ) -> Self {
        let mut rotation = Self {
            omega,
            theta_1,
            anchor: theta_ref0,
            k_a: [0; L],
            stop: omega.map(|w| f64::INFINITY.copysign(w)),
            halted: [false; L],
            n_stop: [0; L],
            t_stop: [f64::NAN; L],
            dt,
        };
        for i in (0..L).filter(|&i| inside[i]) {
            rotation.stop[i] = next_turn(theta_ref0[i], theta_1[i], omega[i]);
        }
        rotation
    }

    /// The time from lane i's anchor to the start of step k (k > k_a).
    #[inline(always)]
    fn since(&self, i: usize, k: u64) -> f64 {
        (k - 1 - self.k_a[i]) as f64 * self.dt
    }

    /// theta_ref over step k (from t_{k-1} to t_k).
    #[inline(always)]
    pub fn turn(&self, k: u64) -> Turn<L> {
        let mut since = [0.0; L];
        for (i, s) in since.iter_mut().enumerate() {
            *s = self.since(i, k);
        }
        Turn {
            anchor: self.anchor,
            omega: self.omega,
            since,
            stop: self.stop,
        }
    }

    /// theta_ref of lane i at t_k, the end of step k, as the step's last stage takes it.
    #[inline(always)]
    pub fn theta_ref(&self, i: usize, k: u64) -> f64 {
        if k == self.k_a[i] {
            return self.anchor[i];
        }
        let elapsed = self.since(i, k) + self.dt;
        clipped(self.anchor[i], self.omega[i], elapsed, self.stop[i])
    }

    /// theta_ref reached its armed halt in step k (it stands there at t_k, and did not before).
    #[inline(always)]
    fn halts(&self, i: usize, k: u64) -> bool {
        !self.halted[i] & (self.theta_ref(i, k) == self.stop[i])
    }

    /// Whether lane i needs [`Rotation::on_step`] after step k: theta_ref halted in it, or the
    /// L test (`inside`) no longer agrees with the halt being armed.
    #[inline(always)]
    pub fn due(&self, i: usize, k: u64, inside: bool) -> bool {
        self.halts(i, k) | (inside != self.stop[i].is_finite())
    }

    /// Lane i after step k, with (x, y) in L or not: a halt in the step is counted, then the
    /// halt is armed on entering L, and disarmed on leaving it (turning on from where it stands).
    pub fn on_step(&mut self, i: usize, k: u64, inside: bool) {
        if self.halts(i, k) {
            self.n_stop[i] += 1;
            // the ramp anchor + omega (t - t_a) reaches stop inside step k
            let t_a = self.k_a[i] as f64 * self.dt;
            self.t_stop[i] = t_a + (self.stop[i] - self.anchor[i]) / self.omega[i];
            self.halted[i] = true;
            // anchored at the halt, every later stage takes stop itself
            self.anchor[i] = self.stop[i];
            self.k_a[i] = k;
        }
        let armed = self.stop[i].is_finite();
        if inside && !armed {
            self.stop[i] = next_turn(self.theta_ref(i, k), self.theta_1[i], self.omega[i]);
        } else if !inside && armed {
            if self.halted[i] {
                self.k_a[i] = k; // the turn resumes from the halt angle at t_k
                self.halted[i] = false;
            }
            self.stop[i] = f64::INFINITY.copysign(self.omega[i]);
        }
    }

    /// Lane i's outputs at the end of its run (its last step k): theta_ref, the number of halts,
    /// and when theta_ref last halted (NaN unless it stands halted at the end).
    pub fn summary(&self, i: usize, k: u64) -> (f64, u64, f64) {
        let t_stop = if self.halted[i] {
            self.t_stop[i]
        } else {
            f64::NAN
        };
        (self.theta_ref(i, k), self.n_stop[i], t_stop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const DT: f64 = 1e-3;

    fn one(omega: f64, theta_1: f64, theta_ref0: f64, inside: bool) -> Rotation<1> {
        Rotation::new([omega], [theta_1], [theta_ref0], [inside], DT)
    }

    /// Steps k = from..=to as a run does (on_step only where due), with (x, y) in L or not;
    /// the steps whose end found a new halt.
    fn run(r: &mut Rotation<1>, from: u64, to: u64, inside: bool) -> Vec<u64> {
        let mut halts = vec![];
        for k in from..=to {
            if r.due(0, k, inside) {
                let before = r.n_stop[0];
                r.on_step(0, k, inside);
                if r.n_stop[0] > before {
                    halts.push(k);
                }
            }
        }
        halts
    }

    #[test]
    fn the_next_turn_is_ahead_in_the_turning_direction() {
        assert_eq!(next_turn(0.6, 0.5, 1.0), 0.5 + TAU);
        assert_eq!(next_turn(0.4, 0.5, 1.0), 0.5);
        assert_eq!(next_turn(0.6, 0.5, -1.0), 0.5);
        assert_eq!(next_turn(0.4, 0.5, -2.0), 0.5 - TAU);
        // on a turn: that turn, either way
        assert_eq!(next_turn(0.5 + TAU, 0.5, 1.0), 0.5 + TAU);
        assert_eq!(next_turn(0.5 + TAU, 0.5, -1.0), 0.5 + TAU);
    }

    #[test]
    fn outside_l_theta_ref_turns_at_omega_r_at_every_stage_time() {
        let mut r = one(2.0, 0.5, 0.1, false);
        assert!(run(&mut r, 1, 20_000, false).is_empty());
        for k in [1u64, 10, 12_345] {
            let turn = r.turn(k);
            for c in [0.0, 0.5, 1.0] {
                let t = (k - 1) as f64 * DT + c * DT;
                let got = turn.at(Lanes([c * DT])).0[0];
                assert!((got - (0.1 + 2.0 * t)).abs() < 1e-13, "k {k} c {c}: {got}");
            }
            // the step's end is theta_ref(t_k) as its last stage took it
            assert_eq!(turn.at(Lanes([DT])).0[0], r.theta_ref(0, k));
        }
    }

    #[test]
    fn entering_l_halts_theta_ref_at_the_next_theta_1_at_the_exact_instant() {
        let (omega, theta_1) = (2.0 * PI, 0.5);
        let mut r = one(omega, theta_1, theta_1, false);
        assert!(run(&mut r, 1, 700, false).is_empty()); // 0.7 turns outside L
        let halts = run(&mut r, 701, 5000, true); // then in L
        let stop = theta_1 + TAU; // reached at t = 1 s
        assert_eq!(halts.len(), 1);
        let k = halts[0];
        assert!(
            k as f64 * DT >= 1.0 && (k - 1) as f64 * DT < 1.0,
            "halts in step {k}"
        );
        let (theta_ref, n_stop, t_stop) = r.summary(0, 5000);
        assert_eq!((theta_ref, n_stop), (stop, 1));
        assert!((t_stop - 1.0).abs() < 1e-12, "t_stop {t_stop}");
        // inside the halting step the stages turn up to stop, then hold it
        let before = one(omega, theta_1, theta_1, false).turn(k);
        let (start, end) = (before.at(Lanes([0.0])).0[0], before.at(Lanes([DT])).0[0]);
        assert!(start < stop && end >= stop);
        assert_eq!(r.turn(4000).at(Lanes([0.5 * DT])).0[0], stop);
    }

    #[test]
    fn leaving_l_resumes_the_turn_from_the_halt_and_a_new_entry_halts_a_turn_later() {
        let omega = -3.0; // clockwise: the next turn is below
        let mut r = one(omega, 0.0, 0.0, true); // starts in L on theta_1: armed there
        assert_eq!(r.stop[0], 0.0);
        assert_eq!(run(&mut r, 1, 2999, true), vec![1]); // halts at once, at t = 0
        assert_eq!(r.summary(0, 2999), (0.0, 1, 0.0));
        assert!(run(&mut r, 3000, 3500, false).is_empty()); // leaves L at t = 3 s
        for k in [3001u64, 3500] {
            let expected = omega * (k - 3000) as f64 * DT;
            assert!((r.theta_ref(0, k) - expected).abs() < 1e-12);
        }
        assert!(r.summary(0, 3500).2.is_nan()); // turning: no standing halt
        // back in L after 3.5 s at theta_ref = -1.5: halts at -2 pi, reached at 3 + 2 pi/3 s
        let halts = run(&mut r, 3501, 9000, true);
        assert_eq!(halts.len(), 1);
        let (theta_ref, n_stop, t_stop) = r.summary(0, 9000);
        assert_eq!((theta_ref, n_stop), (-TAU, 2));
        let expected = 3.0 + TAU / 3.0;
        assert!((t_stop - expected).abs() < 1e-12, "t_stop {t_stop}");
    }

    #[test]
    fn a_halt_and_leaving_l_in_one_step_count_the_halt_and_turn_on() {
        let mut r = one(1.0, 0.0, 0.0, false);
        run(&mut r, 1, 100, false);
        let mut k = 101;
        while !(r.due(0, k, true) && r.theta_ref(0, k) == TAU) {
            run(&mut r, k, k, true);
            k += 1;
        }
        r.on_step(0, k, false); // reaches 2 pi in step k and leaves L at its end
        let (theta_ref, n_stop, t_stop) = r.summary(0, k);
        assert_eq!((theta_ref, n_stop), (TAU, 1));
        assert!(t_stop.is_nan());
        assert!(r.theta_ref(0, k + 1) > TAU);
    }

    #[test]
    fn lanes_are_independent_of_their_pack_mates() {
        let mut pack = Rotation::<3>::new(
            [1.0, -2.0, 5.0],
            [0.0, 1.0, -1.0],
            [0.2, 0.3, 0.4],
            [false, true, false],
            DT,
        );
        let mut alone = one(-2.0, 1.0, 0.3, true);
        for k in 1..4000 {
            let inside = k < 1000 || k > 2500;
            run(&mut alone, k, k, inside);
            for i in 0..3 {
                let mate = if i == 1 { inside } else { k % 7 == 0 };
                if pack.due(i, k, mate) {
                    pack.on_step(i, k, mate);
                }
            }
            let tau = Lanes([DT * 0.5; 3]);
            let got = pack.turn(k + 1).at(tau).0[1];
            assert_eq!(got, alone.turn(k + 1).at(Lanes([DT * 0.5])).0[0]);
        }
        assert_eq!(pack.summary(1, 4000), alone.summary(0, 4000));
        assert_eq!(pack.summary(1, 4000).1, 1); // halted once, after re-entering L
    }
}
