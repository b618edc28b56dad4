"""Pure-Python/numpy reference integrator: an independent check of the Rust core.

It implements docs/semantics.md step by step and shares no numerical code with `rust/core`.
Written for clarity, vectorized over robots: one float64 array per state component, every robot
steps together, and a robot that diverged is frozen by masking. Equation numbers are the paper's
(D. J. Lee, "Passivity-Based Switching Control for Stabilization of Wheeled Mobile Robots").
"""

from __future__ import annotations

import math

import numpy as np

from . import _result
from ._robots import to_columns

__all__ = ["cm_bound", "control_law", "phi_v", "plant", "rk4_step", "simulate", "supervise"]


def cm_bound(k_v, theta1, theta2, delta_o, delta_m):
    """The c_m of (15): alpha*(sin(psi_o - dpsi) - sin(dpsi)), NaN if delta_m > alpha*delta_o.

    psi_o is the angle between the lines M_1 and M_2, folded into [0, pi/2]; numpy broadcasting.
    """
    k_v, theta1, theta2, delta_o, delta_m = (
        np.asarray(a, dtype=np.float64) for a in (k_v, theta1, theta2, delta_o, delta_m)
    )
    alpha = np.sqrt(2.0 / k_v)
    big_d = np.mod(theta2 - theta1, np.pi)  # in [0, pi)
    psi_o = np.minimum(big_d, np.pi - big_d)
    s = delta_m / (alpha * delta_o)
    dpsi = np.arcsin(np.where(s > 1.0, np.nan, s))
    return (alpha * (np.sin(psi_o - dpsi) - np.sin(dpsi)))[()]


def phi_v(x, y, p):
    """Navigation potential phi_v = k_v/2*((x - x_d)^2 + (y - y_d)^2) (Sec. III)."""
    return p["k_v"] / 2 * ((x - p["x_d"]) ** 2 + (y - p["y_d"]) ** 2)


def control_law(state, theta_sigma, p, decouple):
    """Control (6): the decoupling term (Q nu, if decouple) minus damping, potential and spring."""
    x, y, theta, v, w = state
    gx = p["k_v"] * (x - p["x_d"])  # d phi_v / dx
    gy = p["k_v"] * (y - p["y_d"])  # d phi_v / dy
    on = 1.0 if decouple else 0.0
    u_v = -p["m"] * p["d"] * w * w * on - (p["b"] * v + gx * np.cos(theta) + gy * np.sin(theta))
    u_w = p["m"] * p["d"] * w * v * on - (p["b_w"] * w + p["k_w"] * (theta - theta_sigma))
    return u_v, u_w


def plant(state, u, p):
    """Kinematics (1) and the projected dynamics (2) D nu' + Q nu = u: the time derivative of state."""
    _x, _y, theta, v, w = state
    u_v, u_w = u
    return (
        v * np.cos(theta),  # x' (1)
        v * np.sin(theta),  # y' (1)
        w,  # theta' (1)
        (u_v + p["m"] * p["d"] * w * w) / p["m"],  # m v' = u_v + m d w w (2)
        (u_w - p["m"] * p["d"] * w * v) / p["inertia"],  # I w' = u_w - m d w v (2)
    )


def closed_loop(state, theta_sigma, p, decouple):
    """The right-hand side of (1)-(2) under (6), sigma held."""
    return plant(state, control_law(state, theta_sigma, p, decouple), p)


def rk4_step(state, theta_sigma, p, decouple, dt):
    """One classical Runge-Kutta 4 step of length dt with theta_sigma held over the step."""

    def shifted(h, k):
        return tuple(s + h * ks for s, ks in zip(state, k, strict=True))

    k1 = closed_loop(state, theta_sigma, p, decouple)
    k2 = closed_loop(shifted(dt / 2, k1), theta_sigma, p, decouple)
    k3 = closed_loop(shifted(dt / 2, k2), theta_sigma, p, decouple)
    k4 = closed_loop(shifted(dt, k3), theta_sigma, p, decouple)
    return tuple(
        s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )


def theta_of(sigma, theta1, theta2):
    """theta_sigma: theta1 if sigma == 1, else theta2."""
    return np.where(sigma == 1, theta1, theta2)


def distance_to_m(x, y, theta_s, x_d, y_d):
    """Distance of (x, y) to the line M_sigma = {(x - x_d) cos theta_s + (y - y_d) sin theta_s = 0}."""
    return np.abs((x - x_d) * np.cos(theta_s) + (y - y_d) * np.sin(theta_s))


def supervise(k, sigma, k_last, x, y, phi, kappa_v, p, rule):
    """The switching logic of Theorem 1 ("theorem") or dwell time alone ("dwell") at step k.

    Returns (switch, premise, dist_old) as arrays over robots; premise = conditions 1) and 2).
    """
    dist_old = distance_to_m(x, y, theta_of(sigma, p["theta1"], p["theta2"]), p["x_d"], p["y_d"])
    c1 = kappa_v <= p["kappa_max"]  # 1) kappa_v <= 2 b^2 c_m^2 delta_o^2 / m (NaN: false)
    c2 = dist_old <= p["delta_m"]  # 2) inside the strip of M_sigma(t^-)
    c3 = (phi > p["delta_o"] ** 2) | (sigma != 1)  # 3) a) outside L, or b) inside and sigma != 1
    dwell = k - k_last >= p["n_d"]
    switch = (c1 & c2 & c3 & dwell) if rule == "theorem" else (c3 & dwell)
    return switch, c1 & c2, dist_old


def simulate(robots, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
             log_switches=64, record_every=None, threads=None):  # fmt: skip
    """Reference twin of `passwmr.simulate` (threads is accepted and ignored)."""
    columns = to_columns(robots)
    from . import _core

    _core.validate(columns, dt, t_end, supervisor, log_switches, record_every, threads)
    return _run(columns, dt=dt, t_end=t_end, supervisor=supervisor, decouple=decouple,
                log_switches=log_switches, record_every=record_every)  # fmt: skip


def _concat(chunks, dtypes, order_by="robot"):
    """Concatenate per-step column chunks, then sort stably by robot (robot order, then time)."""
    out = {name: np.concatenate([c[name] for c in chunks]).astype(dt, copy=False) if chunks
           else np.empty(0, dtype=dt) for name, dt in dtypes.items()}  # fmt: skip
    order = np.argsort(out[order_by], kind="stable")
    return {name: col[order] for name, col in out.items()}


_I, _F, _B = np.int64, np.float64, np.bool_
_SWITCH_DTYPES = {"robot": _I, "i": _I, "k": _I, "t": _F, "sigma": _I, "x": _F, "y": _F,
                  "phi": _F, "kappa_v": _F, "dist": _F, "ratio": _F, "premise": _B}  # fmt: skip
_TRAJ_DTYPES = {"robot": _I, "k": _I, "t": _F, "x": _F, "y": _F, "theta": _F, "v": _F, "w": _F,
                "sigma": _I, "phi": _F, "kappa_v": _F}  # fmt: skip


def _run(columns, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
         log_switches=64, record_every=None):  # fmt: skip
    """The batch run on validated columns (from `to_columns`); no validation here."""
    p = dict(columns)
    n = p["x0"].shape[0]
    n_steps = math.floor(t_end / dt + 0.5)
    p["n_d"] = np.floor(p["tau_d"] / dt + 0.5).astype(np.int64)
    c_m = np.where(np.isnan(p["c_m"]), cm_bound(p["k_v"], p["theta1"], p["theta2"],
                                                 p["delta_o"], p["delta_m"]), p["c_m"])  # fmt: skip
    c_m = np.where(c_m > 0, c_m, np.nan)  # bound not > 0 (or NaN): "dwell" runs with c_m = NaN
    p["kappa_max"] = 2 * p["b"] ** 2 * c_m**2 * p["delta_o"] ** 2 / p["m"]
    delta_o2 = p["delta_o"] ** 2
    robot = np.arange(n, dtype=np.int64)

    state = tuple(np.array(p[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
    sigma = p["sigma0"].astype(np.int64)
    k_last = np.zeros(n, np.int64)
    n_switch = np.zeros(n, np.int64)
    n_inside = np.zeros(n, np.int64)
    n_outside = np.zeros(n, np.int64)
    last_phi_out = np.full(n, np.inf)
    phi_decreasing = np.ones(n, bool)
    premise_all = np.ones(n, bool)
    ratio_min = np.full(n, np.inf)
    diverged = np.zeros(n, bool)
    enter_k = np.where(phi_v(state[0], state[1], p) <= delta_o2, 0, -1)  # start of the last run in L
    switch_chunks, traj_chunks = [], []

    def record(k, mask):
        x, y, theta, v, w = (s[mask] for s in state)
        traj_chunks.append({"robot": robot[mask], "k": np.full(x.shape, k), "t": np.full(x.shape, k * dt),
                            "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": sigma[mask],
                            "phi": phi_v(state[0], state[1], p)[mask],
                            "kappa_v": (p["m"] * state[3] ** 2 / 2)[mask]})  # fmt: skip

    if record_every is not None:
        record(0, np.ones(n, bool))
    with np.errstate(all="ignore"):  # non-finite states are expected of diverging robots
        for k in range(1, n_steps + 1):
            new = rk4_step(state, theta_of(sigma, p["theta1"], p["theta2"]), p, decouple, dt)
            running = ~diverged
            state = (
                new
                if running.all()
                else tuple(np.where(running, a, b) for a, b in zip(new, state, strict=True))
            )
            finite = np.logical_and.reduce([np.isfinite(s) for s in state])
            diverged |= running & ~finite
            live = running & finite
            x, y, theta, v, w = state
            phi = phi_v(x, y, p)
            kappa_v = p["m"] * v**2 / 2
            inside = phi <= delta_o2
            enter_k = np.where(live & inside & (enter_k < 0), k, enter_k)
            enter_k = np.where(live & ~inside, -1, enter_k)

            switch, premise, dist_old = supervise(k, sigma, k_last, x, y, phi, kappa_v, p, supervisor)
            switch &= live
            if switch.any():
                j = np.flatnonzero(switch)
                new_sigma = 3 - sigma[j]
                theta_new = theta_of(new_sigma, p["theta1"][j], p["theta2"][j])
                dist_new = distance_to_m(x[j], y[j], theta_new, p["x_d"][j], p["y_d"][j])
                ratio = dist_new / np.sqrt(phi[j])
                out = phi[j] > delta_o2[j]
                phi_decreasing[j] &= ~out | (phi[j] < last_phi_out[j])
                last_phi_out[j] = np.where(out, phi[j], last_phi_out[j])
                ratio_min[j] = np.where(out, np.minimum(ratio_min[j], ratio), ratio_min[j])
                n_outside[j] += out
                n_inside[j] += ~out
                premise_all[j] &= premise[j]
                n_switch[j] += 1
                k_last[j] = k
                sigma[j] = new_sigma  # in effect from step k + 1
                keep = n_switch[j] <= log_switches
                jk = j[keep]
                switch_chunks.append({"robot": jk, "i": n_switch[jk], "k": np.full(jk.shape, k),
                                      "t": np.full(jk.shape, k * dt), "sigma": new_sigma[keep],
                                      "x": x[jk], "y": y[jk], "phi": phi[jk], "kappa_v": kappa_v[jk],
                                      "dist": dist_old[jk], "ratio": ratio[keep],
                                      "premise": premise[jk]})  # fmt: skip
            if record_every is not None and k % record_every == 0:
                record(k, live)

        x, y, theta, v, w = state
        outputs = {
            "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": sigma,
            "phi": phi_v(x, y, p), "kappa_v": p["m"] * v**2 / 2,
            "n_switch": n_switch, "n_switch_inside": n_inside,
            "t_last_switch": np.where(n_switch > 0, k_last * dt, np.nan),
            "t_enter": np.where(~diverged & (enter_k >= 0), enter_k * dt, np.nan),
            "c_m": c_m, "kappa_max": p["kappa_max"],
            "phi_decreasing": phi_decreasing, "premise_all": premise_all,
            "ratio_min": np.where(n_outside > 0, ratio_min, np.nan),
            "status": np.array(["diverged" if dv else "ok" for dv in diverged], dtype=object),
        }  # fmt: skip
    switches = _concat(switch_chunks, _SWITCH_DTYPES)
    trajectory = None if record_every is None else _concat(traj_chunks, _TRAJ_DTYPES)
    return _result.build(columns, outputs, switches, trajectory)
