"""The rotating submanifold of the end of Sec. IV: theta_ref turns at a constant rate instead of jumping.

The paper closes Sec. IV with "we may slowly rotate the submanifold more than 2 pi" and leaves the
design open. This module is that design, in numpy, outside the Rust core (which only knows the two
constant angles theta_1, theta_2). docs/presets.md explains the choice and compares it with Fig. 5.

- Plant (1)-(2) and control (6) are those of `passwmr.reference` (the same functions), with the
  spring reference theta_sigma replaced by theta_ref(t); the potential is the quadratic phi_v.
- theta_ref starts at theta_sigma(0) and turns at the constant rate omega_r (rad/s, either sign),
  through as many turns as it takes. With the v-dynamics much faster than the w-dynamics the robot
  stays near the rotating line M_theta(t) and circles the goal, and (10) makes phi_v decay at about
  2 b omega_r^2 / k_v per second (docs/presets.md).
- The stop, the continuous twin of condition 3) of Theorem 1: while (x, y) is outside
  L = {phi_v <= delta_o^2} theta_ref keeps turning; once inside, it turns on to the next angle
  theta_1 + 2 pi n ahead of it and halts there, so theta -> theta_1 (mod 2 pi) without any jump of
  the reference. If the robot leaves L again, the turning resumes.

Fixed-step classical RK4 with t_k = k dt; theta_ref(t) is evaluated exactly at every RK4 stage; the
supervisor acts on the state at t_k after each step. The columns of `robots` are those of
`passwmr.simulate` (theta2, tau_d, delta_m and c_m are not used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ._core import validate as _core_validate
from ._robots import to_columns
from .errors import InvalidInputError
from .reference import control_law, phi_v, plant

__all__ = ["RotatingResult", "next_turn", "simulate", "theta_ref_at"]

SUMMARY_OUTPUTS = (
    "omega_r", "x", "y", "theta", "v", "w", "theta_ref", "phi", "kappa_v", "t_enter", "n_stop",
    "t_stop", "status",
)  # fmt: skip
TRAJECTORY_COLUMNS = ("robot", "k", "t", "x", "y", "theta", "v", "w", "theta_ref", "phi", "kappa_v")


@dataclass(frozen=True)
class RotatingResult:
    """A summary per robot (inputs, then SUMMARY_OUTPUTS) and, with record_every, the trajectories.

    t_enter: the first time of the final unbroken run of states inside L (NaN if the last state is
    outside); n_stop: how often theta_ref came to a halt; t_stop: when it last did (NaN if it is
    still turning at t_end).
    """

    summary: pd.DataFrame
    trajectory: pd.DataFrame | None = None


def theta_ref_at(start, omega_r, stop, tau):
    """theta_ref a time tau after a step began at `start`: turning at omega_r, never past `stop`."""
    ahead = start + omega_r * tau
    return np.where(omega_r > 0, np.minimum(ahead, stop), np.maximum(ahead, stop))


def next_turn(theta_ref, theta1, omega_r):
    """The first angle theta1 + 2 pi n at or ahead of theta_ref in the turning direction."""
    turns = (theta_ref - theta1) / (2 * math.pi)
    n = np.where(omega_r > 0, np.ceil(turns), np.floor(turns))
    return theta1 + 2 * math.pi * n


def _rk4_step(state, start, omega_r, stop, p, decouple, dt):
    """One classical RK4 step of the closed loop (1)-(2), (6) with theta_sigma = theta_ref(t)."""

    def f(s, tau):
        return plant(s, control_law(s, theta_ref_at(start, omega_r, stop, tau), p, decouple), p)

    def shifted(h, k):
        return tuple(a + h * b for a, b in zip(state, k, strict=True))

    k1 = f(state, 0.0)
    k2 = f(shifted(dt / 2, k1), dt / 2)
    k3 = f(shifted(dt / 2, k2), dt / 2)
    k4 = f(shifted(dt, k3), dt)
    return tuple(
        s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )


def _broadcast(columns, omega_r):
    """The columns and omega_r at one common length (one robot broadcasts against many rates)."""
    arr = np.asarray(omega_r, dtype=np.float64)
    n = columns["x0"].shape[0]
    m = arr.shape[0] if arr.ndim == 1 else n
    if arr.ndim > 1 or (n != 1 and m != n):
        raise InvalidInputError(f"omega_r: expected a scalar or {n} values, got shape {arr.shape}")
    columns = {k: np.ascontiguousarray(np.broadcast_to(c, (m,))) for k, c in columns.items()}
    arr = np.ascontiguousarray(np.broadcast_to(arr, (m,)))
    bad = np.flatnonzero(~np.isfinite(arr) | (arr == 0))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"omega_r[{i}] = {arr[i]}: the turning rate must be finite and != 0")
    return columns, arr


def simulate(robots, *, omega_r, dt: float = 1e-3, t_end: float = 30.0, decouple: bool = True,
             record_every: int | None = None) -> RotatingResult:  # fmt: skip
    """Integrate every robot of `robots` with the rotating reference theta_ref(t) (module docstring)."""
    columns, rate = _broadcast(to_columns(robots), omega_r)
    _core_validate(columns, dt, t_end, "dwell", 0, record_every, None)
    p = dict(columns)
    n = rate.shape[0]
    n_steps = math.floor(t_end / dt + 0.5)
    delta_o2 = p["delta_o"] ** 2
    robot = np.arange(n, dtype=np.int64)

    state = tuple(np.array(p[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
    theta_ref = np.where(p["sigma0"] == 1, p["theta1"], p["theta2"])
    inside = phi_v(state[0], state[1], p) <= delta_o2
    # stop: where theta_ref halts; +-inf (turn on) while outside L
    stop = np.where(inside, next_turn(theta_ref, p["theta1"], rate), np.copysign(np.inf, rate))
    halted = inside & (theta_ref == stop)
    enter_k = np.where(inside, 0, -1)
    n_stop = np.zeros(n, np.int64)
    stop_k = np.full(n, -1, np.int64)
    diverged = np.zeros(n, bool)
    chunks = []

    def record(k, mask):
        x, y, theta, v, w = (s[mask] for s in state)
        chunks.append({"robot": robot[mask], "k": np.full(x.shape, k), "t": np.full(x.shape, k * dt),
                       "x": x, "y": y, "theta": theta, "v": v, "w": w, "theta_ref": theta_ref[mask],
                       "phi": phi_v(state[0], state[1], p)[mask],
                       "kappa_v": (p["m"] * state[3] ** 2 / 2)[mask]})  # fmt: skip

    if record_every is not None:
        record(0, np.ones(n, bool))
    with np.errstate(all="ignore"):  # a diverging robot is a result, frozen below
        for k in range(1, n_steps + 1):
            new = _rk4_step(state, theta_ref, rate, stop, p, decouple, dt)
            running = ~diverged
            state = tuple(np.where(running, a, b) for a, b in zip(new, state, strict=True))
            theta_ref = np.where(running, theta_ref_at(theta_ref, rate, stop, dt), theta_ref)
            diverged |= running & ~np.logical_and.reduce([np.isfinite(s) for s in state])
            live = ~diverged

            now_halted = live & (theta_ref == stop)
            n_stop += now_halted & ~halted
            stop_k = np.where(now_halted & ~halted, k, stop_k)
            phi = phi_v(state[0], state[1], p)
            inside = live & (phi <= delta_o2)
            enter_k = np.where(inside & (enter_k < 0), k, np.where(inside, enter_k, -1))
            # condition 3), continuous: outside L turn on; inside, halt at the next theta_1 + 2 pi n
            armed = np.isfinite(stop)
            stop = np.where(inside, np.where(armed, stop, next_turn(theta_ref, p["theta1"], rate)),
                            np.copysign(np.inf, rate))  # fmt: skip
            halted = now_halted & inside
            if record_every is not None and k % record_every == 0:
                record(k, live)

    x, y, theta, v, w = state
    outputs = {
        "omega_r": rate, "x": x, "y": y, "theta": theta, "v": v, "w": w, "theta_ref": theta_ref,
        "phi": phi_v(x, y, p), "kappa_v": p["m"] * v**2 / 2,
        "t_enter": np.where(enter_k >= 0, enter_k * dt, np.nan),
        "n_stop": n_stop, "t_stop": np.where(halted & (stop_k >= 0), stop_k * dt, np.nan),
        "status": np.array(["diverged" if d else "ok" for d in diverged], dtype=object),
    }  # fmt: skip
    summary = {k: v for k, v in columns.items() if k not in ("c_m", "theta2", "tau_d", "delta_m")}
    summary.update(outputs)
    trajectory = None
    if record_every is not None:
        cat = {c: np.concatenate([ch[c] for ch in chunks]) for c in TRAJECTORY_COLUMNS}
        order = np.argsort(cat["robot"], kind="stable")
        trajectory = pd.DataFrame({c: cat[c][order] for c in TRAJECTORY_COLUMNS})
    return RotatingResult(summary=pd.DataFrame(summary), trajectory=trajectory)
