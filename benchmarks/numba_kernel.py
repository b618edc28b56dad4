"""The numba kernel of the throughput benchmark: what a competent user would write instead of passwmr.

One robot per `prange` iteration, scalar math (`math.sin`/`math.cos`, libm), no fast-math (so no
reassociation or fused multiply-add: the arithmetic is that of docs/semantics.md, in its order).
It implements docs/semantics.md with `decouple=True` and either supervisor ("theorem": conditions
1)-3) plus the dwell; "dwell": condition 3) and the dwell): the plant (1)-(2) under the control
(6), classical RK4 with sigma held over a step, and after every step the divergence check, the
level-set bookkeeping and the supervisor; and the control effort, the sum over steps of |u|^2 dt
with u at the first RK4 stage.

With `noisy=True` it also implements the Measurement section (t_c = 0, no estimates, no torque
limit): the controller at an RK4 stage state z sees z + n_k, the supervisor at step k sees
s_k + n_k, with n_k drawn from the same counter-based SplitMix64 streams as the core
(`uniforms` here equals `passwmr.reference.uniform` bit for bit) through Box-Muller with libm's
log and cos. The noisy kernel is compiled apart (the flag is a compile-time constant), so the
noiseless one carries no noise code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# The per-robot input columns the kernel reads, in its argument order.
INPUTS = ("x0", "y0", "theta0", "v0", "w0", "sigma0", "m", "inertia", "d", "b", "k_v", "b_w", "k_w",
          "theta1", "theta2", "delta_o", "delta_m", "tau_d", "c_m", "x_d", "y_d")  # fmt: skip
NOISE = ("noise_x", "noise_y", "noise_theta", "noise_v", "noise_w")
RULES = {"theorem": 0, "dwell": 1}

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TEN, _ONE, _TWO = np.uint64(10), np.uint64(1), np.uint64(2)


@njit(fastmath=False, cache=False)
def splitmix64(x):
    """The SplitMix64 finalizer h of docs/semantics.md, on uint64 (wrapping)."""
    z = x + _GAMMA
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(fastmath=False, cache=False)
def uniform(i):
    """U(i) = (h(i) >> 11) * 2^-53."""
    return np.float64(splitmix64(i) >> _S11) * (1.0 / 9007199254740992.0)


@njit(fastmath=False, cache=False)
def measurement_error(key, j, sd, out):
    """n_j into out[0:5]: component c is sd_c sqrt(-2 ln(1 - u1)) cos(2 pi u2), u1 = U(key + 10 j + 2 c),
    u2 = U(key + 10 j + 2 c + 1); 0 without a draw where sd_c = 0."""
    base = key + _TEN * np.uint64(j)
    for c in range(5):
        if sd[c] == 0.0:
            out[c] = 0.0
        else:
            i = base + _TWO * np.uint64(c)
            u1, u2 = uniform(i), uniform(i + _ONE)
            out[c] = sd[c] * math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


@njit(fastmath=False, cache=False)
def uniforms(i):
    """U(i) for a uint64 array (to check the stream against passwmr.reference.uniform)."""
    out = np.empty(i.shape[0])
    for j in range(i.shape[0]):
        out[j] = uniform(i[j])
    return out


@njit(fastmath=False, cache=False)
def errors(keys, j, sd):
    """n_j of every robot (rows: robots; sd: (robots, 5)), to check the draws against the reference's."""
    out = np.empty((keys.shape[0], 5))
    for r in range(keys.shape[0]):
        measurement_error(keys[r], j, sd[r], out[r])
    return out


@njit(fastmath=False, cache=False)
def cm_bound(k_v, theta1, theta2, delta_o, delta_m):
    """The bound (15): alpha*(sin(psi_o - asin s) - sin(asin s)), NaN if s = delta_m/(alpha*delta_o) > 1."""
    alpha = math.sqrt(2.0 / k_v)
    big_d = (theta2 - theta1) % math.pi  # Python's mod: in [0, pi)
    psi_o = min(big_d, math.pi - big_d)
    s = delta_m / (alpha * delta_o)
    if s > 1.0:
        return math.nan
    dpsi = math.asin(s)
    return alpha * (math.sin(psi_o - dpsi) - math.sin(dpsi))


@njit(fastmath=False, cache=False)
def switch_now(rule, kappa_v, kappa_max, dist_old, delta_m, phi, level, sigma, k, k_last, n_d):
    """The supervisor at step k: "theorem" (rule 0) on c1, c2, c3 and the dwell; "dwell" (1) on c3 and
    the dwell (docs/semantics.md; docs/team.md with the team's quantities)."""
    c3 = phi > level or sigma != 1
    dwell = k - k_last >= n_d
    if rule == 0:
        return kappa_v <= kappa_max and dist_old <= delta_m and c3 and dwell
    return c3 and dwell


@njit(fastmath=False, cache=False)
def closed_loop(x, y, theta, v, w, theta_s, m, inertia, d, b, k_v, b_w, k_w, x_d, y_d):
    """The plant (1)-(2) under the control (6) with decoupling: the time derivative of the state, and u."""
    cos_t = math.cos(theta)
    sin_t = math.sin(theta)
    gx = k_v * (x - x_d)
    gy = k_v * (y - y_d)
    u_v = -m * d * w * w - (b * v + gx * cos_t + gy * sin_t)  # control (6)
    u_w = m * d * w * v - (b_w * w + k_w * (theta - theta_s))
    return (v * cos_t, v * sin_t, w,
            (u_v + m * d * w * w) / m,  # m v' = u_v + m d w w (2)
            (u_w - m * d * w * v) / inertia, u_v, u_w)  # fmt: skip


@njit(fastmath=False, cache=False)
def closed_loop_measured(x, y, theta, v, w, e, theta_s, m, inertia, d, b, k_v, b_w, k_w, x_d, y_d):
    """As closed_loop, the control (6) evaluated on the measurement (x, y, theta, v, w) + e."""
    xm, ym, thm, vm, wm = x + e[0], y + e[1], theta + e[2], v + e[3], w + e[4]
    cos_m = math.cos(thm)
    sin_m = math.sin(thm)
    gx = k_v * (xm - x_d)
    gy = k_v * (ym - y_d)
    u_v = -m * d * wm * wm - (b * vm + gx * cos_m + gy * sin_m)  # control (6) on y = z + n_k
    u_w = m * d * wm * vm - (b_w * wm + k_w * (thm - theta_s))
    return (v * math.cos(theta), v * math.sin(theta), w,
            (u_v + m * d * w * w) / m,  # the plant (2) on the true state
            (u_w - m * d * w * v) / inertia, u_v, u_w)  # fmt: skip


def _make_run(noisy: bool):
    """The batch kernel, with or without the sensor (a compile-time constant of the closure)."""

    @njit(parallel=True, fastmath=False, cache=False)
    def run(x0, y0, theta0, v0, w0, sigma0, m, inertia, d, b, k_v, b_w, k_w, theta1, theta2,
            delta_o, delta_m, tau_d, c_m_in, x_d, y_d, sd, seed, rule, dt, n_steps):  # fmt: skip
        """Every robot over n_steps steps of dt. Returns (state (n, 5), sigma, n_switch, n_switch_inside,
        k_last (0 if none), enter_k (-1 if the run ends outside L), diverged, effort)."""
        n = x0.shape[0]
        state = np.empty((n, 5))
        sigma_out = np.empty(n, np.int64)
        n_switch = np.zeros(n, np.int64)
        n_inside = np.zeros(n, np.int64)
        k_last_out = np.zeros(n, np.int64)
        enter_out = np.empty(n, np.int64)
        diverged = np.zeros(n, np.bool_)
        effort_out = np.empty(n)
        errors = np.zeros((n, 5))  # n_k of every robot (row i is robot i's)
        half = dt / 2
        sixth = dt / 6
        for i in prange(n):
            mi, ii, di, bi, kvi, bwi, kwi = m[i], inertia[i], d[i], b[i], k_v[i], b_w[i], k_w[i]
            xd, yd, dm, th1, th2 = x_d[i], y_d[i], delta_m[i], theta1[i], theta2[i]
            level = delta_o[i] ** 2
            n_d = math.floor(tau_d[i] / dt + 0.5)
            c_m = c_m_in[i]
            if math.isnan(c_m):
                c_m = cm_bound(kvi, th1, th2, delta_o[i], dm)
            if not c_m > 0:
                c_m = math.nan  # condition 1) never holds
            kappa_max = 2 * bi**2 * c_m**2 * delta_o[i] ** 2 / mi
            # (cos, sin) of theta_1 and theta_2, the normals of M_1 and M_2, once per robot.
            nc1, ns1 = math.cos(th1), math.sin(th1)
            nc2, ns2 = math.cos(th2), math.sin(th2)
            e = errors[i]
            key = splitmix64(seed[i])
            if noisy:
                measurement_error(key, 0, sd[i], e)  # n_0

            x, y, th, v, w = x0[i], y0[i], theta0[i], v0[i], w0[i]
            sigma = int(sigma0[i])
            k_last = 0
            switches = 0
            inside_switches = 0
            effort = 0.0  # sum over steps of |u|^2 dt, u at the step's first RK4 stage
            enter_k = 0 if kvi / 2 * ((x - xd) ** 2 + (y - yd) ** 2) <= level else -1
            for k in range(1, n_steps + 1):
                ts = th1 if sigma == 1 else th2
                if noisy:
                    a = closed_loop_measured(x, y, th, v, w, e, ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)
                    bb = closed_loop_measured(x + half * a[0], y + half * a[1], th + half * a[2],
                                              v + half * a[3], w + half * a[4], e, ts, mi, ii, di, bi,
                                              kvi, bwi, kwi, xd, yd)  # fmt: skip
                    c = closed_loop_measured(x + half * bb[0], y + half * bb[1], th + half * bb[2],
                                             v + half * bb[3], w + half * bb[4], e, ts, mi, ii, di, bi,
                                             kvi, bwi, kwi, xd, yd)  # fmt: skip
                    f = closed_loop_measured(x + dt * c[0], y + dt * c[1], th + dt * c[2], v + dt * c[3],
                                             w + dt * c[4], e, ts, mi, ii, di, bi, kvi, bwi, kwi, xd,
                                             yd)  # fmt: skip
                else:
                    a = closed_loop(x, y, th, v, w, ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)
                    bb = closed_loop(x + half * a[0], y + half * a[1], th + half * a[2], v + half * a[3],
                                     w + half * a[4], ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)  # fmt: skip
                    c = closed_loop(x + half * bb[0], y + half * bb[1], th + half * bb[2],
                                    v + half * bb[3], w + half * bb[4], ts, mi, ii, di, bi, kvi, bwi, kwi,
                                    xd, yd)  # fmt: skip
                    f = closed_loop(x + dt * c[0], y + dt * c[1], th + dt * c[2], v + dt * c[3],
                                    w + dt * c[4], ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)  # fmt: skip
                effort += (a[5] * a[5] + a[6] * a[6]) * dt
                x += sixth * (a[0] + 2 * bb[0] + 2 * c[0] + f[0])
                y += sixth * (a[1] + 2 * bb[1] + 2 * c[1] + f[1])
                th += sixth * (a[2] + 2 * bb[2] + 2 * c[2] + f[2])
                v += sixth * (a[3] + 2 * bb[3] + 2 * c[3] + f[3])
                w += sixth * (a[4] + 2 * bb[4] + 2 * c[4] + f[4])
                if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)
                        and math.isfinite(v) and math.isfinite(w)):  # fmt: skip
                    diverged[i] = True
                    enter_k = -1
                    break
                ex, ey = x - xd, y - yd
                phi = kvi / 2 * (ex**2 + ey**2)
                if phi > level:
                    enter_k = -1
                elif enter_k < 0:
                    enter_k = k
                # What the supervisor sees: the true state, or s_k + n_k.
                sx, sy, sphi, sv = ex, ey, phi, v
                if noisy:
                    measurement_error(key, k, sd[i], e)  # n_k, held over step k + 1
                    sx, sy, sv = (x + e[0]) - xd, (y + e[1]) - yd, v + e[3]
                    sphi = kvi / 2 * (sx**2 + sy**2)
                kappa_v = mi * sv**2 / 2
                dist_old = abs(sx * nc1 + sy * ns1) if sigma == 1 else abs(sx * nc2 + sy * ns2)
                if switch_now(rule, kappa_v, kappa_max, dist_old, dm, sphi, level, sigma, k, k_last, n_d):
                    sigma = 3 - sigma  # in effect from step k + 1
                    k_last = k
                    switches += 1
                    if phi <= level:
                        inside_switches += 1
            state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4] = x, y, th, v, w
            sigma_out[i] = sigma
            n_switch[i] = switches
            n_inside[i] = inside_switches
            k_last_out[i] = k_last
            enter_out[i] = enter_k
            effort_out[i] = effort
        return state, sigma_out, n_switch, n_inside, k_last_out, enter_out, diverged, effort_out

    return run


run = _make_run(False)
run_noisy = _make_run(True)


def simulate(columns: dict[str, np.ndarray], *, dt: float, t_end: float,
             supervisor: str = "theorem") -> dict[str, np.ndarray]:  # fmt: skip
    """Run the kernel on `passwmr`-style columns (defaults for the ones absent); the summary columns
    that the benchmark compares. The noisy kernel runs if any noise column is > 0."""
    import passwmr

    n = len(next(iter(columns.values())))

    def column(name):
        # a fresh writeable C array: numba compiles read-only arrays (a broadcast view) apart
        value = columns[name] if name in columns else passwmr.DEFAULTS[name]
        return np.array(np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)), order="C")

    n_steps = math.floor(t_end / dt + 0.5)
    args = [column(c) for c in INPUTS]
    sd = np.ascontiguousarray(np.stack([column(c) for c in NOISE], axis=1))
    seed = column("noise_seed").astype(np.uint64)
    kernel = run_noisy if bool(np.any(sd > 0)) else run
    state, sigma, n_switch, n_inside, k_last, enter_k, diverged, effort = kernel(
        *args, sd, seed, RULES[supervisor], dt, n_steps
    )
    out = {name: state[:, j] for j, name in enumerate(("x", "y", "theta", "v", "w"))}
    out.update(sigma=sigma, n_switch=n_switch, n_switch_inside=n_inside,
               t_last_switch=np.where(n_switch > 0, k_last * dt, np.nan),
               t_enter=np.where(enter_k >= 0, enter_k * dt, np.nan),
               status=np.where(diverged, "diverged", "ok"), effort=effort)  # fmt: skip
    return out
