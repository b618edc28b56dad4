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


def supervise(k, sigma, k_last, x, y, phi, kappa_v, p, rule):
    """The switching logic of Theorem 1 ("theorem") or dwell time alone ("dwell") at step k, on what
    the supervisor sees (x, y, phi, kappa_v as measured; kappa_v and p["kappa_max"] with m_hat).

    Returns (switch, premise, dist_old) as arrays over robots; premise = conditions 1) and 2).
    """
    dist_old = distance_to_m(x, y, theta_of(sigma, p["theta1"], p["theta2"]), p)
    c1 = kappa_v <= p["kappa_max"]  # 1) kappa_v <= 2 b^2 c_m^2 delta_o^2 / m (NaN: false)
    c2 = dist_old <= p["delta_m"]  # 2) inside the strip of M_sigma(t^-)
    c3 = (phi > p["delta_o"] ** 2) | (sigma != 1)  # 3) a) outside L, or b) inside and sigma != 1
    dwell = k - k_last >= p["n_d"]
    switch = (c1 & c2 & c3 & dwell) if rule == "theorem" else (c3 & dwell)
    return switch, c1 & c2, dist_old


def simulate(robots, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
             log_switches=64, record_every=None, threads=None, controller="switching",
             world=None):  # fmt: skip
    """Reference twin of `passwmr.simulate` (threads is accepted and ignored); the rotating
    supervisor's twin is `passwmr.rotating.simulate`."""
    if supervisor == "rotating" and controller == "switching":
        from . import rotating

        return rotating.simulate(robots, dt=dt, t_end=t_end, decouple=decouple, log_switches=log_switches,
                                 record_every=record_every, controller=controller, world=world)  # fmt: skip
    columns = to_columns(robots)
    from . import _core

    world = None if world is None else world.as_dict()
    _core.validate(columns, dt, t_end, supervisor, log_switches, record_every, threads,
                   controller=controller, world=world)  # fmt: skip
    return _run(columns, dt=dt, t_end=t_end, supervisor=supervisor, decouple=decouple,
                log_switches=log_switches, record_every=record_every, controller=controller,
                world=world)  # fmt: skip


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


def _run(columns, *, dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
         log_switches=64, record_every=None, controller="switching", world=None):  # fmt: skip
    """The batch run on validated columns (from `to_columns`); no validation here."""
    p = dict(columns)
    n = p["x0"].shape[0]
    p["world"] = world
    if world is not None:  # phi_v = k_v/2 |q - q_d|^2 + o(|q - q_d|^2) at the goal
        p["scale"] = p["k_v"] / 2 * beta(p["x_d"], p["y_d"], world)[0] ** (1 / world["kappa"])
    n_steps = math.floor(t_end / dt + 0.5)
    p["n_d"] = np.floor(p["tau_d"] / dt + 0.5).astype(np.int64)
    # The bound (15) holds for the quadratic potential only.
    bound = np.nan
    if world is None:
        bound = cm_bound(p["k_v"], p["theta1"], p["theta2"], p["delta_o"], p["delta_m"])
    c_m = np.where(np.isnan(p["c_m"]), bound, p["c_m"])
    c_m = np.where(c_m > 0, c_m, np.nan)  # bound not > 0 (or NaN): "dwell" runs with c_m = NaN
    m_hat = estimate(p, "m")
    kappa_max_true = _kappa_max(p, c_m, p["m"])  # condition 1) as Theorem 1 states it (premise)
    p["kappa_max"] = _kappa_max(p, c_m, m_hat)  # condition 1) as the supervisor runs it
    delta_o2 = p["delta_o"] ** 2
    robot = np.arange(n, dtype=np.int64)
    polar = controller == "polar"

    # The options, robot by robot.
    n_c = np.floor(p["t_c"] / dt + 0.5).astype(np.int64)  # control period in steps; 0: continuous
    sampled = n_c > 0
    noisy = np.logical_or.reduce([p[name] > 0 for name in NOISE])
    key = splitmix64(p["noise_seed"].astype(np.uint64))  # key = h(noise_seed)
    any_noisy, any_sampled = bool(noisy.any()), bool(sampled.any())
    any_limited = bool(np.isfinite(p["tau_max"]).any())

    def measurement_index(k):
        """j of the measurement at step k: k itself (t_c = 0), or k / n_c (at the samples)."""
        return np.where(sampled, k // np.maximum(n_c, 1), k)

    def measured(z, error):
        """y = z + n, what the controller and the supervisor see."""
        return tuple(a + e for a, e in zip(z, error, strict=True)) if any_noisy else z

    def controller_output(y, theta_sigma):
        """The controller on the measured state y, through the wheels' torque limit."""
        u = polar_law(y, p) if polar else control_law(y, theta_sigma, p, decouple)
        return saturate(u, p) if any_limited else u

    def applied_input(z, theta_sigma, error, held):
        """The input the plant receives at (RK4 stage) state z: held by the sampler, or u(z + n_k)."""
        u = controller_output(measured(z, error), theta_sigma)
        if not any_sampled:
            return u
        return tuple(np.where(sampled, h, a) for h, a in zip(held, u, strict=True))

    state = tuple(np.array(p[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
    sigma = p["sigma0"].astype(np.int64)
    k_last = np.zeros(n, np.int64)
    n_switch = np.zeros(n, np.int64)
    n_inside = np.zeros(n, np.int64)
    n_outside = np.zeros(n, np.int64)
    last_phi_out = np.full(n, np.inf)
    margins = _Margins(n, p, c_m)
    phi_decreasing = np.ones(n, bool)
    premise_all = np.ones(n, bool)
    ratio_min = np.full(n, np.inf)
    effort = np.zeros(n)
    diverged = np.zeros(n, bool)  # stopped: non-finite, or left the free space
    collided = np.zeros(n, bool)
    enter_k = np.where(phi_v(state[0], state[1], p) <= delta_o2, 0, -1)  # start of the last run in L
    # The energy balance, on the robots whose input is the law (6) itself.
    checked = ~np.bool_(polar) & ~sampled & ~noisy & ~np.isfinite(p["tau_max"])
    dissipated = np.zeros(n)
    e0 = energy(state, theta_of(sigma, p["theta1"], p["theta2"]), p)
    balance = e0.copy()
    per_energy = _per_energy(e0)
    drift_max = np.zeros(n)
    inaccurate_k = np.full(n, -1)
    switch_chunks, traj_chunks = [], []

    zero = tuple(np.zeros(n) for _ in STATE)
    error = measurement_error(key, measurement_index(0), p) if any_noisy else zero  # n_0
    held = (controller_output(measured(state, error), theta_of(sigma, p["theta1"], p["theta2"]))
            if any_sampled else None)  # fmt: skip

    def record(k, mask):
        x, y, theta, v, w = (s[mask] for s in state)
        traj_chunks.append({"robot": robot[mask], "k": np.full(x.shape, k), "t": np.full(x.shape, k * dt),
                            "x": x, "y": y, "theta": theta, "v": v, "w": w, "sigma": sigma[mask],
                            "phi": phi_v(state[0], state[1], p)[mask],
                            "kappa_v": (p["m"] * state[3] ** 2 / 2)[mask],
                            "theta_ref": theta_of(sigma, p["theta1"], p["theta2"])[mask]})  # fmt: skip

    if record_every is not None:
        record(0, np.ones(n, bool))
    with np.errstate(all="ignore"):  # non-finite states are expected of diverging robots
        for k in range(1, n_steps + 1):
            theta_sigma = theta_of(sigma, p["theta1"], p["theta2"])

            def field(z, theta_sigma=theta_sigma, error=error, held=held):
                return plant(z, applied_input(z, theta_sigma, error, held), p)

            u1 = applied_input(state, theta_sigma, error, held)  # the input at the first RK4 stage
            new, lost = rk4_step(state, field, dt, k1=plant(state, u1, p), rate=lambda z: dissipation(z, p))
            running = ~diverged
            dissipated = np.where(running, dissipated + lost, dissipated)
            effort = np.where(running, effort + (u1[0] * u1[0] + u1[1] * u1[1]) * dt, effort)
            state = (
                new
                if running.all()
                else tuple(np.where(running, a, b) for a, b in zip(new, state, strict=True))
            )
            finite = np.logical_and.reduce([np.isfinite(s) for s in state])
            if world is not None:
                hit = running & finite & ~(beta(state[0], state[1], world)[0] > 0)
                collided |= hit
                finite &= ~hit
            diverged |= running & ~finite
            live = running & finite
            x, y, theta, v, w = state
            phi = phi_v(x, y, p)
            kappa_v = p["m"] * v**2 / 2
            inside = phi <= delta_o2
            enter_k = np.where(live & inside & (enter_k < 0), k, enter_k)
            enter_k = np.where(live & ~inside, -1, enter_k)
            drift = np.abs(energy(state, theta_sigma, p) + dissipated - balance) * per_energy
            drift_max = np.where(live, np.fmax(drift_max, drift), drift_max)
            inaccurate_k = np.where(live & checked & (inaccurate_k < 0) & (drift > ENERGY_TOLERANCE), k,
                                    inaccurate_k)  # fmt: skip

            # The measurement instants: every step, or every n_c steps where the control is sampled.
            instant = ~sampled | (k % np.maximum(n_c, 1) == 0)
            if any_noisy:
                fresh = measurement_error(key, measurement_index(k), p)
                error = tuple(np.where(instant, a, b) for a, b in zip(fresh, error, strict=True))
            seen = measured(state, error)  # y_k
            seen_phi = phi_v(seen[0], seen[1], p)
            seen_kappa_v = m_hat * seen[3] ** 2 / 2
            switch, _, _ = supervise(k, sigma, k_last, seen[0], seen[1], seen_phi, seen_kappa_v, p,
                                     supervisor)  # fmt: skip
            switch &= live & instant & (not polar)
            # Conditions 1) and 2) as they truly held, with the true m on both sides of 1).
            dist_old = distance_to_m(x, y, theta_sigma, p)
            premise = (kappa_v <= kappa_max_true) & (dist_old <= p["delta_m"])
            if switch.any():
                j = np.flatnonzero(switch)
                new_sigma = 3 - sigma[j]
                theta_other = theta_of(3 - sigma, p["theta1"], p["theta2"])
                dist_new = distance_to_m(x, y, theta_other, p)[j]
                ratio = dist_new / np.sqrt(phi[j])
                out = phi[j] > delta_o2[j]
                phi_decreasing[j] &= ~out | (phi[j] < last_phi_out[j])
                last_phi_out[j] = np.where(out, phi[j], last_phi_out[j])
                ratio_min[j] = np.where(out, np.minimum(ratio_min[j], ratio), ratio_min[j])
                n_outside[j] += out
                n_inside[j] += ~out
                premise_all[j] &= premise[j]
                margins.switch(j, phi[j], kappa_v[j], dist_old[j], out, new_sigma == 1)
                n_switch[j] += 1
                k_last[j] = k
                sigma[j] = new_sigma  # in effect from step k + 1
                e_new = energy(state, theta_of(sigma, p["theta1"], p["theta2"]), p)[j]  # a new segment
                balance[j] = e_new + dissipated[j]
                per_energy[j] = _per_energy(e_new)
                keep = n_switch[j] <= log_switches
                jk = j[keep]
                switch_chunks.append({"robot": jk, "i": n_switch[jk], "k": np.full(jk.shape, k),
                                      "t": np.full(jk.shape, k * dt), "sigma": new_sigma[keep],
                                      "x": x[jk], "y": y[jk], "phi": phi[jk], "kappa_v": kappa_v[jk],
                                      "dist": dist_old[jk], "ratio": ratio[keep],
                                      "premise": premise[jk]})  # fmt: skip
            if any_sampled:  # zero-order hold: a new input at the samples, after the supervisor
                sample = sampled & instant & live
                u = controller_output(seen, theta_of(sigma, p["theta1"], p["theta2"]))
                held = tuple(np.where(sample, a, h) for a, h in zip(u, held, strict=True))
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
            "effort": effort,
            "energy_drift": np.where(checked, drift_max, np.nan),
            "t_inaccurate": np.where(inaccurate_k >= 0, inaccurate_k * dt, np.nan),
            # the spring reference; only the rotating supervisor (passwmr.rotating) halts one
            "theta_ref": theta_of(sigma, p["theta1"], p["theta2"]),
            "n_stop": np.zeros(n, np.int64), "t_stop": np.full(n, np.nan),
            "status": np.where(collided, "collided", np.where(diverged, "diverged",
                               np.where(inaccurate_k >= 0, "inaccurate", "ok"))).astype(object),
        }  # fmt: skip
    switches = _concat(switch_chunks, _SWITCH_DTYPES)
    trajectory = None if record_every is None else _concat(traj_chunks, _TRAJ_DTYPES)
    outputs.update(margins.columns(outputs["phi"], outputs["ratio_min"]))  # docs/semantics.md, "Margins"
    return _result.build(columns, outputs, switches, trajectory)
