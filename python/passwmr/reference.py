"""Pure-Python/numpy reference integrator: an independent check of the Rust core.

It implements docs/semantics.md step by step, robustness options included, and shares no numerical
code with `rust/core`. Written for clarity, vectorized over robots: one float64 array per state
component, every robot steps together, and a robot that diverged is frozen by masking. Equation
numbers are the paper's (D. J. Lee, "Passivity-Based Switching Control for Stabilization of Wheeled
Mobile Robots").

The robustness options (docs/semantics.md, "Robustness options"), each off at its default:
- the controller's estimates m_hat, inertia_hat, d_hat (NaN: the true value);
- the wheel-torque limit tau_max, with wheel_r, wheel_c (Sec. II);
- seeded sensor noise noise_x..noise_w from the counter-based stream of noise_seed;
- sampled-data control with period t_c (zero-order hold; the supervisor runs at the samples only);
- the baseline controller="polar" (Aicardi et al. 1995 with an inner velocity loop).
"""

from __future__ import annotations

import math

import numpy as np

from . import _result
from ._robots import to_columns

__all__ = [
    "box_muller",
    "cm_bound",
    "control_law",
    "estimate",
    "measurement_error",
    "phi_v",
    "plant",
    "polar_law",
    "rk4_step",
    "saturate",
    "simulate",
    "splitmix64",
    "supervise",
    "uniform",
    "wrap",
]

STATE = ("x", "y", "theta", "v", "w")
NOISE = ("noise_x", "noise_y", "noise_theta", "noise_v", "noise_w")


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


BETA_FLOOR = 1e-300


def beta(x, y, world):
    """The sphere world's obstacle function (R^2 - |q - c|^2) prod_i (|q - o_i|^2 - r_i^2) and its
    gradient: positive exactly in the free space."""
    (cx, cy), radius = world["center"], world["radius"]
    b = radius**2 - ((x - cx) ** 2 + (y - cy) ** 2)
    bx, by = -2 * (x - cx), -2 * (y - cy)
    for ox, oy, r in world["obstacles"]:
        b_i = (x - ox) ** 2 + (y - oy) ** 2 - r * r
        bx, by = bx * b_i + 2 * (x - ox) * b, by * b_i + 2 * (y - oy) * b  # product rule
        b = b * b_i
    return b, bx, by


def phi_v(x, y, p):
    """Navigation potential: k_v/2*((x - x_d)^2 + (y - y_d)^2) (Sec. III), or with a world the
    Rimon-Koditschek function s gamma / (gamma^kappa + beta)^(1/kappa) of ref. [14]."""
    gamma = (x - p["x_d"]) ** 2 + (y - p["y_d"]) ** 2
    world = p.get("world")
    if world is None:
        return p["k_v"] / 2 * gamma
    kappa = world["kappa"]
    # beta floored where the potential is evaluated: past a wall (an RK4 stage may step there)
    # it stays finite, and the clearance, not a NaN, ends the run as "collided"
    b = np.maximum(beta(x, y, world)[0], BETA_FLOOR)
    return p["scale"] * gamma / (gamma**kappa + b) ** (1 / kappa)


def grad_phi_v(x, y, p):
    """(d phi_v/dx, d phi_v/dy)."""
    ex, ey = x - p["x_d"], y - p["y_d"]
    world = p.get("world")
    if world is None:
        return p["k_v"] * ex, p["k_v"] * ey
    kappa = world["kappa"]
    gamma = ex**2 + ey**2
    b, bx, by = beta(x, y, world)
    b = np.maximum(b, BETA_FLOOR)
    factor = p["scale"] * (gamma**kappa + b) ** (-1 - 1 / kappa)
    return factor * (b * 2 * ex - gamma / kappa * bx), factor * (b * 2 * ey - gamma / kappa * by)


def estimate(p, name):
    """The controller's estimate of `name` (m, inertia, d): the column name_hat, the truth where NaN."""
    hat = p.get(name + "_hat")
    return p[name] if hat is None else np.where(np.isnan(hat), p[name], hat)


# ---------------------------------------------------------------------------------------------
# The controllers, on the state as measured.


def control_law(state, theta_sigma, p, decouple):
    """Control (6): the decoupling term (Q_hat nu, if decouple) minus damping, potential and spring.

    The decoupling term uses the estimates m_hat, d_hat; (6) never uses the inertia.
    """
    x, y, theta, v, w = state
    m_hat, d_hat = estimate(p, "m"), estimate(p, "d")
    gx, gy = grad_phi_v(x, y, p)
    on = 1.0 if decouple else 0.0
    u_v = -m_hat * d_hat * w * w * on - (p["b"] * v + gx * np.cos(theta) + gy * np.sin(theta))
    u_w = m_hat * d_hat * w * v * on - (p["b_w"] * w + p["k_w"] * (theta - theta_sigma))
    return u_v, u_w


def wrap(angle):
    """An angle wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def polar_law(state, p):
    """The baseline: the polar posture law of Aicardi et al. (1995) towards (x_d, y_d) with heading
    theta1, the kinematic commands (v_ref, w_ref) tracked by an inner velocity loop on the plant (2):
    u = Q_hat nu + (m_hat k_inner (v_ref - v), inertia_hat k_inner (w_ref - w)).
    """
    x, y, theta, v, w = state
    m_hat, inertia_hat, d_hat = estimate(p, "m"), estimate(p, "inertia"), estimate(p, "d")
    e_x, e_y = p["x_d"] - x, p["y_d"] - y
    rho = np.sqrt(e_x**2 + e_y**2)  # distance to the goal
    psi = np.arctan2(e_y, e_x)  # bearing of the goal
    alpha = wrap(psi - theta)  # the goal's bearing seen from the robot's heading
    vartheta = wrap(psi - p["theta1"])  # the goal's bearing seen from the target heading
    sinc = np.divide(np.sin(alpha), alpha, out=np.ones_like(alpha), where=alpha != 0)  # sin(a)/a
    v_ref = p["k_rho"] * np.cos(alpha) * rho
    w_ref = p["k_alpha"] * alpha + p["k_rho"] * (np.cos(alpha) * sinc) * (alpha + p["k_beta"] * vartheta)
    u_v = -m_hat * d_hat * w * w + m_hat * p["k_inner"] * (v_ref - v)
    u_w = m_hat * d_hat * w * v + inertia_hat * p["k_inner"] * (w_ref - w)
    return u_v, u_w


def saturate(u, p):
    """The wheels (Sec. II): each wheel torque clipped to [-tau_max, tau_max]; skipped where tau_max is inf.

    tau_r = r/2 (u_v + u_w/c), tau_l = r/2 (u_v - u_w/c); u_v = (tau_r + tau_l)/r, u_w = c (tau_r - tau_l)/r.
    """
    u_v, u_w = u
    r, c, tau_max = p["wheel_r"], p["wheel_c"], p["tau_max"]
    tau_r = np.clip(r / 2 * (u_v + u_w / c), -tau_max, tau_max)
    tau_l = np.clip(r / 2 * (u_v - u_w / c), -tau_max, tau_max)
    limited = np.isfinite(tau_max)
    return np.where(limited, (tau_r + tau_l) / r, u_v), np.where(limited, c * (tau_r - tau_l) / r, u_w)


# ---------------------------------------------------------------------------------------------
# The sensor: SplitMix64 counters and Box-Muller, bit for bit as docs/semantics.md specifies.

_GOLDEN_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def splitmix64(x):
    """The SplitMix64 finalizer h, elementwise on uint64 (wrapping arithmetic, mod 2^64)."""
    x = np.atleast_1d(np.asarray(x, dtype=np.uint64)) + _GOLDEN_GAMMA  # arrays wrap silently
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


def uniform(i):
    """U(i) = (h(i) >> 11) * 2^-53 in [0, 1): the top 53 bits of h(i)."""
    return (splitmix64(i) >> np.uint64(11)).astype(np.float64) * 2.0**-53


def box_muller(u1, u2):
    """A standard normal from two uniforms: sqrt(-2 ln(1 - u1)) cos(2 pi u2)."""
    return np.sqrt(-2.0 * np.log(1.0 - u1)) * np.cos(2.0 * np.pi * u2)


def measurement_error(key, j, p):
    """n_j, the measurement error at measurement j (per robot): component c (x, y, theta, v, w = 0..4)
    is noise_c * sqrt(-2 ln(1 - u1)) cos(2 pi u2), u1 = U(key + 10 j + 2 c), u2 = U(key + 10 j + 2 c + 1).
    """
    base = key + np.uint64(10) * np.asarray(j, dtype=np.uint64)  # key + 10 j
    offsets = np.arange(10, dtype=np.uint64).reshape((10,) + (1,) * base.ndim)  # 2 c and 2 c + 1
    u = uniform(base + offsets)
    u1, u2 = u[0::2], u[1::2]  # row c: the two uniforms of component c
    sd = np.stack([np.broadcast_to(p[name], base.shape) for name in NOISE])
    error = np.where(sd == 0, 0.0, sd * box_muller(u1, u2))  # no noise, no draw
    return tuple(error)


# ---------------------------------------------------------------------------------------------
# The plant, the integrator and the supervisor.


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


def rk4_step(state, field, dt, k1=None, rate=None):
    """One classical Runge-Kutta 4 step of s' = field(s) of length dt (k1 = field(state) if given).
    With `rate`, also the integral of rate(s) over the step with RK4's weights on the same stages."""

    def shifted(h, k):
        return tuple(s + h * ks for s, ks in zip(state, k, strict=True))

    z2 = shifted(dt / 2, k1 := field(state) if k1 is None else k1)
    z3 = shifted(dt / 2, k2 := field(z2))
    z4 = shifted(dt, k3 := field(z3))
    k4 = field(z4)
    new = tuple(
        s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )
    if rate is None:
        return new
    return new, dt / 6 * (rate(state) + 2 * rate(z2) + 2 * rate(z3) + rate(z4))


# The energy balance's tolerance relative to the energy at the start of a segment (semantics.md).
ENERGY_TOLERANCE = 1e-3


def energy(state, theta_sigma, p):
    """kappa + phi_v + k_w/2 (theta - theta_sigma)^2: constant between switches up to what the
    damping dissipates (passivity (3) under (6))."""
    x, y, theta, v, w = state
    e = theta - theta_sigma
    return p["m"] * v * v / 2 + p["inertia"] * w * w / 2 + phi_v(x, y, p) + p["k_w"] * e * e / 2


def _per_energy(e):
    """1/E where E > 0, else 0 (a robot at rest: its drift is then 0, whatever the rounding)."""
    return np.where(e > 0, 1 / np.where(e > 0, e, 1), 0.0)


def dissipation(state, p):
    """b v^2 + b_w w^2, the rate at which (6)'s damping takes energy out."""
    return p["b"] * state[3] ** 2 + p["b_w"] * state[4] ** 2


def theta_of(sigma, theta1, theta2):
    """theta_sigma: theta1 if sigma == 1, else theta2."""
    return np.where(sigma == 1, theta1, theta2)


def distance_to_m(x, y, theta_s, p):
    """Distance of (x, y) to M_sigma = {grad phi_v . (cos theta_s, sin theta_s) = 0}: the line
    {(x - x_d) cos theta_s + (y - y_d) sin theta_s = 0} for the quadratic potential; with a world,
    to first order |g| / |grad g|, g = grad phi_v . n, grad g by central differences."""
    c, s = np.cos(theta_s), np.sin(theta_s)
    if p.get("world") is None:
        return np.abs((x - p["x_d"]) * c + (y - p["y_d"]) * s)

    def g(x, y):
        gx, gy = grad_phi_v(x, y, p)
        return gx * c + gy * s

    h = 1e-6 * (1 + np.abs(x) + np.abs(y))
    dgx = (g(x + h, y) - g(x - h, y)) / (2 * h)
    dgy = (g(x, y + h) - g(x, y - h)) / (2 * h)
    return np.abs(g(x, y)) / np.sqrt(dgx**2 + dgy**2)


# A located switch: each condition located just inside its bound, by this fraction of it, so that RK4's
# state at the instant meets it despite the dense output's O(dt^4) error (the core's LOCATE_INSIDE)
LOCATE_INSIDE = 1e-6


def supervise(dwelt, sigma, x, y, phi, kappa_v, p, rule, phi_last=np.inf):
    """The switching logic of Theorem 1 ("theorem"), dwell time alone ("dwell"), or Theorem 1's
    with condition 4) ("strict", docs/falsification.md), on what the supervisor sees (x, y, phi,
    kappa_v as measured; kappa_v and p["kappa_max"] with m_hat), with `dwelt` whether the dwell has
    passed and `phi_last` phi_v as seen at the last switch (inf before the first).

    Returns (switch, premise, dist_old) as arrays over robots; premise = conditions 1) and 2).
    """
    dist_old = distance_to_m(x, y, theta_of(sigma, p["theta1"], p["theta2"]), p)
    c1 = kappa_v <= p["kappa_max"]  # 1) kappa_v <= 2 b^2 c_m^2 delta_o^2 / m (NaN: false)
    c2 = dist_old <= p["delta_m"]  # 2) inside the strip of M_sigma(t^-)
    c3 = (phi > p["delta_o"] ** 2) | (sigma != 1)  # 3) a) outside L, or b) inside and sigma != 1
    c4 = (kappa_v + phi < phi_last) | (rule != "strict")  # 4) below phi_v at the last switch
    switch = (c1 & c2 & c3 & c4 & dwelt) if rule != "dwell" else (c3 & dwelt)
    return switch, c1 & c2, dist_old


# ---------------------------------------------------------------------------------------------
# Event location (docs/semantics.md, "Switching instants"): the step's dense output and a root finder.


def hermite(s0, f0, s1, f1, h, tau):
    """The cubic Hermite interpolant of a step of length h (end states s0, s1, derivatives f0, f1) at
    tau in [0, h], componentwise, in powers of u = tau/h."""
    u = tau / h
    out = []
    for a, fa, b, fb in zip(s0, f0, s1, f1, strict=True):
        d = b - a
        out.append(a + u * (h * fa + u * ((3 * d - h * (2 * fa + fb)) + u * (h * (fa + fb) - 2 * d))))
    return tuple(out)


def first_true(g, h):
    """Per robot, the instant in [0, h] where g (an array function of tau) goes from > 0 to <= 0, by
    bisection to the last bit: the end of the final bracket where g <= 0 (0 where g(0) <= 0)."""
    lo, hi = np.zeros_like(h), np.array(h, dtype=float)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        holds = ~(g(mid) > 0)
        hi, lo = np.where(holds, mid, hi), np.where(holds, lo, mid)
    return np.where(~(g(np.zeros_like(h)) > 0), 0.0, hi)


def simulate(robots, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
             log_switches=64, record_every=None, threads=None, controller="switching",
             world=None, switching="grid"):  # fmt: skip
    """Reference twin of `passwmr.simulate` (threads is accepted and ignored); the rotating
    supervisor's twin is `passwmr.rotating.simulate`."""
    if supervisor == "rotating" and controller == "switching":
        from . import rotating

        return rotating.simulate(robots, dt=dt, t_end=t_end, decouple=decouple, log_switches=log_switches,
                                 record_every=record_every, controller=controller, world=world,
                                 switching=switching)  # fmt: skip
    columns = to_columns(robots)
    from . import _core

    world = None if world is None else world.as_dict()
    _core.validate(columns, dt, t_end, supervisor, log_switches, record_every, threads,
                   controller=controller, world=world, switching=switching)  # fmt: skip
    return _run(columns, dt=dt, t_end=t_end, supervisor=supervisor, decouple=decouple,
                log_switches=log_switches, record_every=record_every, controller=controller,
                world=world, switching=switching)  # fmt: skip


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
                "sigma": _I, "phi": _F, "kappa_v": _F, "theta_ref": _F}  # fmt: skip


def _kappa_max(p, c_m, m):
    """Condition 1)'s threshold 2 b^2 c_m^2 delta_o^2 / m (with the true m, or the estimate m_hat)."""
    return 2 * p["b"] ** 2 * c_m**2 * p["delta_o"] ** 2 / m


class _Margins:
    """The margins of docs/semantics.md ("Margins"), kept switch by switch as the run goes (the
    falsifier's passwmr.falsify.margins computes them from the switch log instead)."""

    def __init__(self, n, p, c_m):
        self.p, self.c_m = p, c_m
        self.kappa_max = _kappa_max(p, c_m, p["m"])  # the premise's, with the true m
        self.last_phi = np.full(n, np.nan)  # phi_v and kappa_v at the last switch outside L
        self.last_kappa = np.full(n, np.nan)
        self.decrease = np.ones(n)
        self.lowest = np.full((2, n), np.inf)  # the two smallest phi_v / delta_o^2 - 1 at a switch to 1
        self.premise = np.full(n, np.inf)

    def switch(self, j, phi, kappa_v, dist, out, to_1):
        """Switches of robots j, with their phi_v, kappa_v, dist_old (true state), outside L, and
        whether the new signal is 1 (only those can happen inside L)."""
        p = self.p
        slack = np.minimum(1 - kappa_v / self.kappa_max[j], 1 - dist / p["delta_m"][j])
        self.premise[j] = np.minimum(self.premise[j], np.where(np.isnan(slack), -np.inf, slack))
        drop = self.last_phi[j] - phi
        scale = np.abs(drop) + self.last_kappa[j]
        share = np.where(scale > 0, drop / np.where(scale > 0, scale, 1.0), 0.0)
        pair = out & ~np.isnan(self.last_phi[j])
        self.decrease[j] = np.where(pair, np.minimum(self.decrease[j], share), self.decrease[j])
        self.last_phi[j] = np.where(out, phi, self.last_phi[j])
        self.last_kappa[j] = np.where(out, kappa_v, self.last_kappa[j])
        rel = np.where(to_1, phi / p["delta_o"][j] ** 2 - 1, np.inf)
        low, high = self.lowest[0, j], self.lowest[1, j]
        self.lowest[1, j] = np.where(rel < low, low, np.minimum(high, rel))
        self.lowest[0, j] = np.minimum(low, rel)

    def columns(self, phi_end, ratio_min):
        return {
            "margin_phi_decreasing": self.decrease,
            "margin_at_most_one_inside": self.lowest[1],
            "margin_premise": np.where(np.isneginf(self.premise), np.nan, self.premise),
            "margin_entered": 1 - phi_end / self.p["delta_o"] ** 2,
            "margin_ratio": np.where(np.isnan(ratio_min), np.inf, ratio_min / self.c_m - 1),
        }


def _run(columns, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True, log_switches=64,
         record_every=None, controller="switching", world=None, switching="grid"):  # fmt: skip
    """The batch run on validated columns (from `to_columns`); no validation here."""
    run = _Batch(columns, dt, supervisor, decouple, log_switches, controller, world, switching)
    n_steps = math.floor(t_end / dt + 0.5)
    if record_every is not None:
        run.record(0, np.ones(run.n, bool))
    with np.errstate(all="ignore"):  # non-finite states are expected of diverging robots
        for k in range(1, n_steps + 1):
            run.step(k)
            run.supervise(k)
            run.track(k)
            run.switch_at_end(k)
            run.hold(k)
            if record_every is not None and k % record_every == 0:
                run.record(k, run.live)
        outputs = run.outputs()
    switches = _concat(run.switch_chunks, _SWITCH_DTYPES)
    trajectory = None if record_every is None else _concat(run.traj_chunks, _TRAJ_DTYPES)
    outputs.update(run.margins.columns(outputs["phi"], outputs["ratio_min"]))  # docs/semantics.md, "Margins"
    return _result.build(columns, outputs, switches, trajectory)


class _Batch:
    """The state of one batch run and its phases, called in this order at every step k: `step` (RK4 on
    every robot), `supervise` (the supervisor on the state at t_k; where switches are located, the
    instant inside the step, the switch there and the rest of the step), `track` (divergence, the
    level set, the energy balance at t_k), `switch_at_end` (switches on the grid), `hold` (the
    sampler); `outputs` assembles the summary."""

    def __init__(self, columns, dt, supervisor, decouple, log_switches, controller, world, switching):
        p = dict(columns)
        self.n = n = p["x0"].shape[0]
        p["world"] = world
        if world is not None:  # phi_v = k_v/2 |q - q_d|^2 + o(|q - q_d|^2) at the goal
            p["scale"] = p["k_v"] / 2 * beta(p["x_d"], p["y_d"], world)[0] ** (1 / world["kappa"])
        p["n_d"] = np.floor(p["tau_d"] / dt + 0.5).astype(np.int64)
        # The bound (15) holds for the quadratic potential only.
        bound = np.nan
        if world is None:
            bound = cm_bound(p["k_v"], p["theta1"], p["theta2"], p["delta_o"], p["delta_m"])
        c_m = np.where(np.isnan(p["c_m"]), bound, p["c_m"])
        self.c_m = np.where(c_m > 0, c_m, np.nan)  # bound not > 0 (or NaN): "dwell" runs with NaN
        self.m_hat = estimate(p, "m")
        self.m_hat_differs = bool((self.m_hat != p["m"]).any())
        self.kappa_max_true = _kappa_max(p, self.c_m, p["m"])  # 1) as Theorem 1 states it (premise)
        p["kappa_max"] = _kappa_max(p, self.c_m, self.m_hat)  # condition 1) as the supervisor runs it
        self.p, self.dt, self.rule, self.decouple = p, dt, supervisor, decouple
        self.log_switches, self.world = log_switches, world
        self.level = p["delta_o"] ** 2
        self.robot = np.arange(n, dtype=np.int64)
        self.polar = controller == "polar"

        # The options, robot by robot.
        self.n_c = np.floor(p["t_c"] / dt + 0.5).astype(np.int64)  # control period in steps; 0: continuous
        self.sampled = self.n_c > 0
        self.noisy = np.logical_or.reduce([p[name] > 0 for name in NOISE])
        self.key = splitmix64(p["noise_seed"].astype(np.uint64))  # key = h(noise_seed)
        self.any_noisy, self.any_sampled = bool(self.noisy.any()), bool(self.sampled.any())
        self.any_limited = bool(np.isfinite(p["tau_max"]).any())
        # Robots whose supervisor sees the continuous state have their events located in the step;
        # the others' supervisor runs on samples, on the grid.
        self.located = (switching == "event") & ~self.noisy & ~self.sampled

        self.state = tuple(np.array(p[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
        self.sigma = p["sigma0"].astype(np.int64)
        self.k_last = np.zeros(n, np.int64)  # grid: the step of the last switch
        self.due = p["tau_d"].astype(float)  # located: the instant the dwell ends
        self.n_switch = np.zeros(n, np.int64)
        self.n_inside = np.zeros(n, np.int64)
        self.n_outside = np.zeros(n, np.int64)
        self.t_last = np.full(n, np.nan)
        self.last_phi_out = np.full(n, np.inf)
        self.phi_last = np.full(n, np.inf)  # phi_v as the supervisor saw it at the last switch: 4)
        self.phi_decreasing = np.ones(n, bool)
        self.premise_all = np.ones(n, bool)
        self.ratio_min = np.full(n, np.inf)
        self.margins = _Margins(n, p, self.c_m)
        self.effort = np.zeros(n)
        self.diverged = np.zeros(n, bool)  # stopped: non-finite, or left the free space
        self.collided = np.zeros(n, bool)
        self.live = np.ones(n, bool)
        self.inside = phi_v(self.state[0], self.state[1], p) <= self.level
        self.t_enter = np.where(self.inside, 0.0, np.nan)  # start of the last stay in L
        # The energy balance, on the robots whose input is the law (6) itself.
        self.checked = ~np.bool_(self.polar) & ~self.sampled & ~self.noisy & ~np.isfinite(p["tau_max"])
        self.dissipated = np.zeros(n)
        e0 = energy(self.state, self.theta_sigma(), p)
        self.balance = e0.copy()
        self.per_energy = _per_energy(e0)
        self.drift_max = np.zeros(n)
        self.inaccurate_k = np.full(n, -1)
        self.switch_chunks, self.traj_chunks = [], []

        zero = tuple(np.zeros(n) for _ in STATE)
        self.error = self.measurement(0) if self.any_noisy else zero  # n_0
        self.held = None
        if self.any_sampled:
            self.held = self.controller_output(self.measured(self.state), self.theta_sigma())

    # -- the closed loop, on every robot or on the robots j ---------------------------------------

    def theta_sigma(self, sigma=None, j=slice(None)):
        sigma = self.sigma[j] if sigma is None else sigma
        return theta_of(sigma, self.p["theta1"][j], self.p["theta2"][j])

    def part(self, j):
        """The columns of the robots j (the world and other settings as they are)."""
        if isinstance(j, slice):
            return self.p
        return {name: (v[j] if isinstance(v, np.ndarray) and v.shape == (self.n,) else v)
                for name, v in self.p.items()}  # fmt: skip

    def measurement(self, k):
        """n_j, the measurement error of step k: j = k (t_c = 0), or k / n_c (at the samples)."""
        return measurement_error(self.key, np.where(self.sampled, k // np.maximum(self.n_c, 1), k), self.p)

    def measured(self, z, j=slice(None)):
        """y = z + n, what the controller and the supervisor see."""
        if not self.any_noisy:
            return z
        return tuple(a + e[j] for a, e in zip(z, self.error, strict=True))

    def controller_output(self, y, theta_sigma, j=slice(None)):
        """The controller on the measured state y, through the wheels' torque limit."""
        p = self.part(j)
        u = polar_law(y, p) if self.polar else control_law(y, theta_sigma, p, self.decouple)
        return saturate(u, p) if self.any_limited else u

    def applied_input(self, z, theta_sigma, j=slice(None)):
        """The input the plant receives at (RK4 stage) state z: held by the sampler, or u(z + n_k)."""
        u = self.controller_output(self.measured(z, j), theta_sigma, j)
        if not self.any_sampled:
            return u
        return tuple(np.where(self.sampled[j], h[j], a) for h, a in zip(self.held, u, strict=True))

    def field(self, theta_sigma, j=slice(None)):
        p = self.part(j)
        return lambda z: plant(z, self.applied_input(z, theta_sigma, j), p)

    def rk4(self, z, theta_sigma, h, j=slice(None)):
        """One RK4 step of the robots j from z over h (an array, or dt): (state, dissipated, u1)."""
        p = self.part(j)
        u1 = self.applied_input(z, theta_sigma, j)  # the input at the first RK4 stage
        new, lost = rk4_step(z, self.field(theta_sigma, j), h, k1=plant(z, u1, p),
                             rate=lambda s: dissipation(s, p))  # fmt: skip
        return new, lost, u1

    # -- the phases of a step ----------------------------------------------------------------------

    def step(self, k):
        """RK4 over (t_{k-1}, t_k] on every robot still running; robots that stopped stay frozen."""
        self.prev = self.state
        self.prev_dissipated, self.prev_effort = self.dissipated, self.effort
        new, lost, u1 = self.rk4(self.state, self.theta_sigma(), self.dt)
        running = ~self.diverged
        self.dissipated = np.where(running, self.dissipated + lost, self.dissipated)
        self.effort = np.where(running, self.effort + (u1[0] * u1[0] + u1[1] * u1[1]) * self.dt, self.effort)
        if not running.all():
            new = tuple(np.where(running, a, b) for a, b in zip(new, self.state, strict=True))
        self.state = new
        self.stop(running)
        self.split = np.zeros(self.n, bool)  # robots whose step was split at a switch
        self.was_inside = self.inside.copy()

    def stop(self, running):
        """Robots whose state stopped being finite, or left the free space, stop here."""
        finite = np.logical_and.reduce([np.isfinite(s) for s in self.state])
        if self.world is not None:
            hit = running & finite & ~(beta(self.state[0], self.state[1], self.world)[0] > 0)
            self.collided |= hit
            finite &= ~hit
        self.diverged |= running & ~finite
        self.live = running & finite

    def supervise(self, k):
        """The supervisor on what it sees at t_k; located switches are carried out at their instant."""
        p, dt = self.p, self.dt
        # The measurement instants: every step, or every n_c steps where the control is sampled.
        self.instant = ~self.sampled | (k % np.maximum(self.n_c, 1) == 0)
        if self.any_noisy:
            fresh = self.measurement(k)
            self.error = tuple(np.where(self.instant, a, b) for a, b in zip(fresh, self.error, strict=True))
        seen = self.measured(self.state)  # y_k
        self.seen = seen
        self.seen_phi = phi_v(seen[0], seen[1], p)
        dwelt = np.where(self.located, k * dt >= self.due, k - self.k_last >= p["n_d"])
        switch, _, _ = supervise(dwelt, self.sigma, seen[0], seen[1], self.seen_phi,
                                 self.m_hat * seen[3] ** 2 / 2, p, self.rule, self.phi_last)  # fmt: skip
        self.switching = switch & self.live & self.instant & (not self.polar)
        j = np.flatnonzero(self.switching & self.located)
        if j.size == 0:
            return
        t0 = (k - 1) * dt
        tau = self.onset(j, t0)
        split = tau < dt  # at tau = dt the switch is the grid's, at the step's end
        j, tau = j[split], tau[split]
        if j.size == 0:
            return
        # the step up to the instant with the old signal, once: the re-check and the switch use it
        first, lost1, u1 = self.first_part(j, tau, lost=True)
        # the switch takes its conditions, and its claims, on the state it switches in (RK4's at the
        # instant, not the dense output's); where rounding misses one, the switch is at t_k
        x, y, _theta, v, _w = first
        p_j = self.part(j)
        kappa_seen = self.m_hat[j] * v**2 / 2
        keep, premise, _ = supervise(True, self.sigma[j], x, y, phi_v(x, y, p_j), kappa_seen, p_j,
                                     self.rule, self.phi_last[j])  # fmt: skip
        if self.m_hat_differs:  # conditions 1)-2) as they truly held, with the true m
            premise = (p_j["m"] * v**2 / 2 <= self.kappa_max_true[j]) & (
                distance_to_m(x, y, self.theta_sigma(j=j), p_j) <= p_j["delta_m"]
            )
        j, tau, premise, lost1 = j[keep], tau[keep], premise[keep], lost1[keep]
        first, u1 = tuple(a[keep] for a in first), tuple(u[keep] for u in u1)
        if j.size == 0:
            return
        self.switching[j] = False
        self.split[j] = True
        old = self.theta_sigma(j=j)
        start = tuple(s[j] for s in self.prev)
        lost1, u1 = np.where(tau > 0, lost1, 0.0), tuple(np.where(tau > 0, u, 0.0) for u in u1)
        dissipated = self.prev_dissipated[j] + lost1
        effort = self.prev_effort[j] + (u1[0] * u1[0] + u1[1] * u1[1]) * tau
        k1_old = plant(first, self.applied_input(first, old, j), self.part(j))
        self.enter_within(j, t0, start, self.field(old, j)(start), first, k1_old, tau)
        self.record_switch(j, k, t0 + tau, first, dissipated, premise)
        # the rest of the step with the new signal
        rest = np.where(tau > 0, dt - tau, dt)
        new, lost2, u2 = self.rk4(first, self.theta_sigma(j=j), rest, j)
        self.dissipated[j] = dissipated + lost2
        self.effort[j] = effort + (u2[0] * u2[0] + u2[1] * u2[1]) * rest
        for s, a in zip(self.state, new, strict=True):
            s[j] = a
        self.split_at = (j, t0 + tau, first, rest)
        self.stop(~self.diverged)

    def first_part(self, j, tau, lost=False):
        """The robots j's step up to tau with the old signal (none where the switch is at the step's
        start): the state there, and with `lost` the dissipation and first-stage input too."""
        start = tuple(s[j] for s in self.prev)
        first, lost1, u1 = self.rk4(start, self.theta_sigma(j=j), tau, j)
        first = tuple(np.where(tau > 0, a, b) for a, b in zip(first, start, strict=True))
        return (first, lost1, u1) if lost else first

    def onset(self, j, t0):
        """The instant (from t0) inside the step at which the conditions of robots j came to hold, each just
        inside its bound: the latest of their crossings on the step's dense output (docs/semantics.md)."""
        p = self.part(j)
        h = np.full(j.shape, self.dt)
        start, end = tuple(s[j] for s in self.prev), tuple(s[j] for s in self.state)
        theta_sigma = self.theta_sigma(j=j)
        field = self.field(theta_sigma, j)
        f0, f1 = field(start), field(end)

        def at(tau):
            return hermite(start, f0, end, f1, h, tau)

        below, above = 1 - LOCATE_INSIDE, 1 + LOCATE_INSIDE

        def c3(tau):  # phi > delta_o^2 (sigma == 1 only)
            x, y, *_ = at(tau)
            return np.where(self.sigma[j] == 1, p["delta_o"] ** 2 * above - phi_v(x, y, p), -1.0)

        def c4(tau):  # kappa_v + phi_v < phi_v(t_last)
            x, y, _theta, v, _w = at(tau)
            return self.m_hat[j] * v**2 / 2 + phi_v(x, y, p) - self.phi_last[j] * below

        conditions = [c3, lambda tau: (self.due[j] - t0) - tau]  # 3) and the dwell
        if self.rule != "dwell":
            conditions += [
                lambda tau: self.m_hat[j] * at(tau)[3] ** 2 / 2 - p["kappa_max"] * below,  # 1)
                lambda tau: distance_to_m(*at(tau)[:2], theta_sigma, p) - p["delta_m"] * below,
            ]  # 2)
        if self.rule == "strict":
            conditions.append(c4)
        return np.max([first_true(g, h) for g in conditions], axis=0)

    def enter_within(self, j, t0, s0, f0, s1, f1, h):
        """The level set's crossings of robots j over a piece [t0, t0 + h] of the step: entering at the
        located crossing of phi_v = delta_o^2, leaving (t_enter = NaN)."""
        p = self.part(j)
        now = phi_v(s1[0], s1[1], p) <= self.level[j]
        was = self.inside[j]
        entering = now & ~was
        if entering.any():

            def g(tau):
                x, y, *_ = hermite(s0, f0, s1, f1, h, tau)
                return phi_v(x, y, p) - self.level[j]

            tau = first_true(g, np.broadcast_to(h, j.shape).astype(float))
            self.t_enter[j] = np.where(entering, t0 + tau, self.t_enter[j])
        self.t_enter[j] = np.where(~now, np.nan, self.t_enter[j])
        self.inside[j] = now

    def record_switch(self, j, k, t, state, dissipated, premise=None):
        """A switch of the robots j at the instants t, in the state `state` (of those robots); `premise`
        where the supervisor judged conditions 1) and 2) on the dense output."""
        p = self.part(j)
        x, y, _theta, v, _w = state
        phi = phi_v(x, y, p)
        kappa_v = p["m"] * v**2 / 2
        dist_old = distance_to_m(x, y, self.theta_sigma(j=j), p)
        if premise is None:  # conditions 1) and 2) as they truly held, with the true m on both sides of 1)
            premise = (kappa_v <= self.kappa_max_true[j]) & (dist_old <= p["delta_m"])
        new_sigma = 3 - self.sigma[j]
        ratio = distance_to_m(x, y, self.theta_sigma(new_sigma, j), p) / np.sqrt(phi)
        out = phi > self.level[j]
        self.phi_decreasing[j] &= ~out | (phi < self.last_phi_out[j])
        self.last_phi_out[j] = np.where(out, phi, self.last_phi_out[j])
        self.ratio_min[j] = np.where(out, np.minimum(self.ratio_min[j], ratio), self.ratio_min[j])
        self.n_outside[j] += out
        self.n_inside[j] += ~out
        self.premise_all[j] &= premise
        self.margins.switch(j, phi, kappa_v, dist_old, out, new_sigma == 1)
        self.n_switch[j] += 1
        self.k_last[j] = k
        self.t_last[j] = t
        self.due[j] = t + p["tau_d"]
        # what the supervisor saw: the measured state at t_k, the continuous one where located
        self.phi_last[j] = np.where(self.located[j], phi, self.seen_phi[j])
        self.sigma[j] = new_sigma  # in effect from here on
        e_new = energy(state, self.theta_sigma(j=j), p)  # a new segment of the balance
        self.balance[j] = e_new + dissipated
        self.per_energy[j] = _per_energy(e_new)
        keep = self.n_switch[j] <= self.log_switches
        jk = j[keep]
        self.switch_chunks.append({"robot": jk, "i": self.n_switch[jk], "k": np.full(jk.shape, k),
                                   "t": np.broadcast_to(t, j.shape)[keep], "sigma": new_sigma[keep],
                                   "x": x[keep], "y": y[keep], "phi": phi[keep], "kappa_v": kappa_v[keep],
                                   "dist": dist_old[keep], "ratio": ratio[keep],
                                   "premise": premise[keep]})  # fmt: skip

    def track(self, k):
        """At t_k: the level set (located robots: the crossing inside the step), the energy balance."""
        p, dt, live = self.p, self.dt, self.live
        x, y, *_ = self.state
        inside = phi_v(x, y, p) <= self.level
        t0 = (k - 1) * dt
        grid = ~self.located
        # the grid: the first state of the final unbroken run of states inside L
        self.t_enter = np.where(grid & live & inside & ~self.inside, k * dt, self.t_enter)
        self.t_enter = np.where(grid & live & ~inside, np.nan, self.t_enter)
        self.inside = np.where(grid & live, inside, self.inside)
        # located: the crossing on the dense output of the step (or of its second part)
        j = np.flatnonzero(self.located & live & (inside != self.inside))
        if j.size:
            end = tuple(s[j] for s in self.state)
            if self.split[j].any():
                sj, ts, first, rest = self.split_at
                pos = np.searchsorted(sj, j)
                pos = np.minimum(pos, len(sj) - 1)
                in_split = self.split[j]
                start = tuple(np.where(in_split, a[pos], b[j]) for a, b in zip(first, self.prev, strict=True))
                t_start = np.where(in_split, ts[pos], t0)
                h = np.where(in_split, rest[pos], dt)
            else:
                start, t_start, h = tuple(s[j] for s in self.prev), t0, np.full(j.shape, dt)
            field = self.field(self.theta_sigma(j=j), j)
            self.enter_within(j, t_start, start, field(start), end, field(end), h)
        drift = (
            np.abs(energy(self.state, self.theta_sigma(), p) + self.dissipated - self.balance)
            * self.per_energy
        )
        self.drift_max = np.where(live, np.fmax(self.drift_max, drift), self.drift_max)
        breaks = live & self.checked & (self.inaccurate_k < 0) & (drift > ENERGY_TOLERANCE)
        self.inaccurate_k = np.where(breaks, k, self.inaccurate_k)

    def switch_at_end(self, k):
        """Switches at t_k itself: on the grid, or located at the step's end."""
        j = np.flatnonzero(self.switching & self.live)
        if j.size:
            self.record_switch(j, k, k * self.dt, tuple(s[j] for s in self.state), self.dissipated[j])

    def hold(self, k):
        """Zero-order hold: a new input at the samples, after the supervisor."""
        if self.any_sampled:
            sample = self.sampled & self.instant & self.live
            u = self.controller_output(self.seen, self.theta_sigma())
            self.held = tuple(np.where(sample, a, h) for a, h in zip(u, self.held, strict=True))

    def record(self, k, mask):
        p, state = self.p, self.state
        x, y, theta, v, w = (s[mask] for s in state)
        self.traj_chunks.append({"robot": self.robot[mask], "k": np.full(x.shape, k),
                                 "t": np.full(x.shape, k * self.dt), "x": x, "y": y, "theta": theta,
                                 "v": v, "w": w, "sigma": self.sigma[mask],
                                 "phi": phi_v(state[0], state[1], p)[mask],
                                 "kappa_v": (p["m"] * state[3] ** 2 / 2)[mask],
                                 "theta_ref": self.theta_sigma()[mask]})  # fmt: skip

    def outputs(self):
        p = self.p
        x, y, theta, v, w = self.state
        return {
            "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": self.sigma,
            "phi": phi_v(x, y, p), "kappa_v": p["m"] * v**2 / 2,
            "n_switch": self.n_switch, "n_switch_inside": self.n_inside,
            "t_last_switch": self.t_last,
            "t_enter": np.where(~self.diverged, self.t_enter, np.nan),
            "c_m": self.c_m, "kappa_max": p["kappa_max"],
            "phi_decreasing": self.phi_decreasing, "premise_all": self.premise_all,
            "ratio_min": np.where(self.n_outside > 0, self.ratio_min, np.nan),
            "effort": self.effort,
            "energy_drift": np.where(self.checked, self.drift_max, np.nan),
            "t_inaccurate": np.where(self.inaccurate_k >= 0, self.inaccurate_k * self.dt, np.nan),
            # the spring reference; only the rotating supervisor (passwmr.rotating) halts one
            "theta_ref": self.theta_sigma(),
            "n_stop": np.zeros(self.n, np.int64), "t_stop": np.full(self.n, np.nan),
            "status": np.where(self.collided, "collided", np.where(self.diverged, "diverged",
                               np.where(self.inaccurate_k >= 0, "inaccurate", "ok"))).astype(object),
        }  # fmt: skip
