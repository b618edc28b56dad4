"""The rotating submanifold of the end of Sec. IV, in numpy: the reference twin of the core's
`supervisor="rotating"` (rust/core/src/rotating.rs), as `passwmr.reference` is of the others.

The paper closes Sec. IV with "we may slowly rotate the submanifold more than 2 pi" and leaves the
design open. docs/presets.md gives the design and docs/semantics.md ("The rotating supervisor") its
definition step by step; this module follows it and shares no numerical code with the core.

- Plant (1)-(2) and control (6) are those of `passwmr.reference` (the same functions), with the
  spring reference theta_sigma replaced by theta_ref(t).
- theta_ref starts at theta_sigma(0) and turns at the constant rate omega_r (the robots' column,
  rad/s, either sign), through as many turns as it takes. With the v-dynamics much faster than the
  w-dynamics the robot stays near the rotating line M_theta(t) and circles the goal, and (10) makes
  phi_v decay at about 2 b omega_r^2 / k_v per second (docs/presets.md).
- The halt, the continuous twin of condition 3) of Theorem 1: while (x, y) is outside
  L = {phi_v <= delta_o^2} theta_ref keeps turning; once inside (tested at t_k), it turns on to the
  next angle theta_1 + 2 pi n ahead of it and halts there, so theta -> theta_1 (mod 2 pi) without a
  jump of the reference. If the robot leaves L again, the turning resumes from the halt angle.
- theta_ref is kept as an anchor and the step k_a it holds from, theta_ref(t) = anchor + omega_r
  (t - k_a dt) clipped at the halt angle, and every RK4 stage takes it at the stage's own time,
  in the same floating-point operations as the core, so that both halt in the same steps.

The twin covers the plain run, the estimates m_hat, d_hat and the torque limit; sensor noise,
sampled control and sphere worlds run in the core only and are refused here.
"""

from __future__ import annotations

import math

import numpy as np

from . import _result
from ._robots import to_columns
from .errors import InvalidInputError
from .reference import (
    _SWITCH_DTYPES,
    ENERGY_TOLERANCE,
    NOISE,
    _concat,
    _kappa_max,
    _Margins,
    _per_energy,
    cm_bound,
    control_law,
    dissipation,
    energy,
    estimate,
    phi_v,
    plant,
    saturate,
)

__all__ = ["clipped", "next_turn", "simulate", "slope"]

_TRAJ_DTYPES = {c: np.float64 for c in _result.TRAJECTORY_COLUMNS}
_TRAJ_DTYPES.update(robot=np.int64, k=np.int64, sigma=np.int64)


def clipped(anchor, omega_r, elapsed, stop):
    """theta_ref turned on from `anchor` at omega_r for a time `elapsed`, never past `stop`."""
    ahead = anchor + omega_r * elapsed
    return np.where(omega_r > 0, np.minimum(ahead, stop), np.maximum(ahead, stop))


def slope(anchor, omega_r, elapsed, stop):
    """theta_ref's rate at `elapsed` from `anchor`: omega_r while it turns, 0 at its halt."""
    ahead = anchor + omega_r * elapsed
    turning = np.where(omega_r > 0, ahead < stop, ahead > stop)
    return np.where(turning, omega_r, 0.0)


def next_turn(theta_ref, theta1, omega_r):
    """The first angle theta1 + 2 pi n at or ahead of theta_ref in the turning direction."""
    turns = (theta_ref - theta1) / (2 * math.pi)
    n = np.where(omega_r > 0, np.ceil(turns), np.floor(turns))
    return theta1 + 2 * math.pi * n


def _refuse_what_the_twin_lacks(p, world, controller):
    if controller != "switching":
        raise InvalidInputError(f'controller = "{controller}": the rotating twin runs the law (6) only')
    if world is not None:
        raise InvalidInputError("world: the rotating twin has no sphere world (the core has)")
    for name in (*NOISE, "t_c"):
        bad = np.flatnonzero(p[name] != 0)
        if bad.size:
            i = int(bad[0])
            raise InvalidInputError(f"{name}[{i}] = {p[name][i]}: the rotating twin models no noise and no "
                                    "sampled control (the core does)")  # fmt: skip


def simulate(robots, *, dt=1e-3, t_end=30.0, decouple=True, log_switches=64, record_every=None, threads=None,
             controller="switching", world=None, switching="grid") -> _result.Result:  # fmt: skip
    """Reference twin of `passwmr.simulate(robots, supervisor="rotating", ...)`: the same columns
    (no switch is logged; threads is accepted and ignored). `switching` is validated and changes
    nothing: there is no switch to locate, and t_enter stays on the grid (docs/semantics.md)."""
    from . import _core

    columns = to_columns(robots)
    _core.validate(columns, dt, t_end, "rotating", log_switches, record_every, threads,
                   controller=controller, world=None if world is None else world.as_dict(),
                   switching=switching)  # fmt: skip
    p = dict(columns)
    _refuse_what_the_twin_lacks(p, world, controller)
    n = p["x0"].shape[0]
    n_steps = math.floor(t_end / dt + 0.5)
    delta_o2 = p["delta_o"] ** 2
    rate, theta1 = p["omega_r"], p["theta1"]
    robot = np.arange(n, dtype=np.int64)
    # c_m as the core resolves it without condition 1): the input, or the bound (15) if > 0
    bound = cm_bound(p["k_v"], p["theta1"], p["theta2"], p["delta_o"], p["delta_m"])
    c_m = np.where(np.isnan(p["c_m"]), bound, p["c_m"])
    c_m = np.where(c_m > 0, c_m, np.nan)
    limited = bool(np.isfinite(p["tau_max"]).any())

    def u(z, theta_ref):
        out = control_law(z, theta_ref, p, decouple)
        return saturate(out, p) if limited else out

    state = tuple(np.array(p[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
    sigma = p["sigma0"].astype(np.int64)
    # theta_ref(t) = anchor + omega_r (t - k_a dt), clipped at stop (+-inf: turning on)
    anchor = np.where(sigma == 1, p["theta1"], p["theta2"])
    k_a = np.zeros(n, np.int64)
    inside = phi_v(state[0], state[1], p) <= delta_o2
    stop = np.where(inside, next_turn(anchor, theta1, rate), np.copysign(np.inf, rate))
    halted = np.zeros(n, bool)
    n_stop = np.zeros(n, np.int64)
    t_stop = np.full(n, np.nan)
    enter_k = np.where(inside, 0, -1)
    effort = np.zeros(n)
    diverged = np.zeros(n, bool)
    k_end = np.full(n, n_steps, np.int64)
    chunks = []
    # the energy balance (docs/semantics.md): E + the dissipation less the reference's work
    checked = ~np.isfinite(p["tau_max"])
    worked = np.zeros(n)
    e0 = energy(state, anchor, p)
    per_energy = _per_energy(e0)
    drift_max = np.zeros(n)
    inaccurate_k = np.full(n, -1)

    def record(k, mask, theta_ref):
        x, y, theta, v, w = (s[mask] for s in state)
        kappa_v = p["m"] * state[3] ** 2 / 2
        chunks.append({"robot": robot[mask], "k": np.full(x.shape, k), "t": np.full(x.shape, k * dt),
                       "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": sigma[mask],
                       "phi": phi_v(state[0], state[1], p)[mask],
                       "kappa_v": kappa_v[mask], "theta_ref": theta_ref[mask]})  # fmt: skip

    if record_every is not None:
        record(0, np.ones(n, bool), anchor)
    with np.errstate(all="ignore"):  # a diverging robot is a result, frozen below
        for k in range(1, n_steps + 1):
            since = (k - 1 - k_a) * dt  # from the anchor to the step's start

            new, lost, spent = _turning_step(state, u, p, anchor, since, stop, rate, dt)
            running = ~diverged
            worked = np.where(running, worked + lost, worked)
            effort = np.where(running, effort + spent, effort)
            state = tuple(np.where(running, a, b) for a, b in zip(new, state, strict=True))
            diverged |= running & ~np.logical_and.reduce([np.isfinite(s) for s in state])
            live = running & ~diverged
            k_end = np.where(running & diverged, k, k_end)

            # theta_ref at t_k as the last stage took it: a halt in the step is counted first
            end = clipped(anchor, rate, since + dt, stop)
            drift = np.abs(energy(state, end, p) + worked - e0) * per_energy
            counted = live & checked
            drift_max = np.where(counted, np.fmax(drift_max, drift), drift_max)
            breaks = counted & (inaccurate_k < 0) & (drift > ENERGY_TOLERANCE)
            inaccurate_k = np.where(breaks, k, inaccurate_k)
            halts = live & ~halted & (end == stop)
            n_stop += halts
            t_stop = np.where(halts, k_a * dt + (stop - anchor) / rate, t_stop)
            halted |= halts
            anchor, k_a = np.where(halts, stop, anchor), np.where(halts, k, k_a)
            # then the L test at t_k: arm the halt on entering L, disarm it on leaving
            inside = phi_v(state[0], state[1], p) <= delta_o2
            enter_k = np.where(live & inside & (enter_k < 0), k, np.where(live & ~inside, -1, enter_k))
            armed = np.isfinite(stop)
            arm, disarm = live & inside & ~armed, live & ~inside & armed
            stop = np.where(arm, next_turn(end, theta1, rate), stop)
            k_a = np.where(disarm & halted, k, k_a)  # the turn resumes from the halt angle
            halted &= ~disarm
            stop = np.where(disarm, np.copysign(np.inf, rate), stop)
            if record_every is not None and k % record_every == 0:
                record(k, live, _theta_ref(anchor, rate, k_a, stop, k, dt))

    x, y, theta, v, w = state
    phi = phi_v(x, y, p)
    margins = _Margins(n, p, c_m)  # no switch: the margins of a run without one
    m_hat = estimate(p, "m")
    outputs = {
        "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": sigma, "phi": phi,
        "kappa_v": p["m"] * v**2 / 2, "n_switch": np.zeros(n, np.int64),
        "n_switch_inside": np.zeros(n, np.int64), "t_last_switch": np.full(n, np.nan),
        "t_enter": np.where(~diverged & (enter_k >= 0), enter_k * dt, np.nan),
        "c_m": c_m, "kappa_max": _kappa_max(p, c_m, m_hat),
        "phi_decreasing": np.ones(n, bool), "premise_all": np.ones(n, bool),
        "ratio_min": np.full(n, np.nan), "effort": effort,
        "energy_drift": np.where(checked, drift_max, np.nan),
        "t_inaccurate": np.where(inaccurate_k >= 0, inaccurate_k * dt, np.nan),
        "theta_ref": _theta_ref(anchor, rate, k_a, stop, k_end, dt),
        "n_stop": n_stop, "t_stop": np.where(halted, t_stop, np.nan),
        "status": np.where(diverged, "diverged", np.where(inaccurate_k >= 0, "inaccurate", "ok")).astype(
            object),
    }  # fmt: skip
    outputs.update(margins.columns(phi, outputs["ratio_min"]))
    switches = _concat([], _SWITCH_DTYPES)
    trajectory = None if record_every is None else _concat(chunks, _TRAJ_DTYPES)
    return _result.build(columns, outputs, switches, trajectory)


def _theta_ref(anchor, rate, k_a, stop, k, dt):
    """theta_ref at t_k: the anchor where it was set at step k, else as step k's last stage took it."""
    elapsed = np.where(k == k_a, 0.0, (k - 1 - k_a) * dt + dt)
    return np.where(k == k_a, anchor, clipped(anchor, rate, elapsed, stop))


def _turning_step(state, u, p, anchor, since, stop, rate, dt):
    """One step under the turning reference: (state, dissipation less the reference's work,
    effort). A robot whose ramp reaches its halt strictly inside the step takes two RK4 pieces
    split at the halt (known in closed form), so that no stage straddles theta_ref's kink."""
    to_stop = (stop - anchor) / rate - since
    reached = (clipped(anchor, rate, since + dt, stop) == stop) & (
        clipped(anchor, rate, since + 0.0, stop) != stop
    )
    halting = reached & (to_stop > 0)
    h = np.where(halting, np.minimum(to_stop, dt), dt)
    # up to the halt, unclipped in the halting robots: every stage turns at omega_r, also the last
    # of a piece that ends on the halt (RK4 takes the rate's limit from the left there)
    up = np.where(halting, np.copysign(np.inf, rate), stop)
    mid, lost, spent = _piece(state, u, p, anchor, since, up, rate, h)
    cut = h < dt
    if not cut.any():
        return mid, lost, spent
    on_anchor, on_since = np.where(cut, stop, anchor), np.where(cut, 0.0, since)  # standing at stop
    end, lost2, spent2 = _piece(mid, u, p, on_anchor, on_since, stop, rate, dt - h)
    new = tuple(np.where(cut, a, b) for a, b in zip(end, mid, strict=True))
    return new, np.where(cut, lost + lost2, lost), np.where(cut, spent + spent2, spent)


def _piece(state, u, p, anchor, since, stop, rate, h):
    """RK4 over h with theta_ref = clip(anchor + omega_r (since + tau)) at each stage's time tau."""

    def f(z, tau):
        return plant(z, u(z, clipped(anchor, rate, since + tau, stop)), p)

    def work(z, tau):
        error = z[2] - clipped(anchor, rate, since + tau, stop)
        return dissipation(z, p) + p["k_w"] * error * slope(anchor, rate, since + tau, stop)

    u1 = u(state, clipped(anchor, rate, since + 0.0, stop))
    new, lost = _rk4_step(state, f, plant(state, u1, p), h, work)
    return new, lost, (u1[0] * u1[0] + u1[1] * u1[1]) * h


def _rk4_step(state, f, k1, dt, rate):
    """One classical RK4 step of the time-dependent field f(z, tau), tau from the step's start,
    and the integral of rate(z, tau) over it with RK4's weights on the same stages."""

    def shifted(h, k):
        return tuple(a + h * b for a, b in zip(state, k, strict=True))

    z2 = shifted(dt / 2, k1)
    z3 = shifted(dt / 2, k2 := f(z2, dt / 2))
    z4 = shifted(dt, k3 := f(z3, dt / 2))
    k4 = f(z4, dt)
    new = tuple(
        s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )
    return new, dt / 6 * (rate(state, 0.0) + 2 * rate(z2, dt / 2) + 2 * rate(z3, dt / 2) + rate(z4, dt))
