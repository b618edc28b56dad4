"""The numba kernel of the throughput benchmark: what a competent user would write instead of passwmr.

One robot per `prange` iteration, scalar math (`math.sin`/`math.cos`, libm), no fast-math (so no
reassociation or fused multiply-add: the arithmetic is that of docs/semantics.md, in its order).
It implements docs/semantics.md for the "theorem" supervisor with `decouple=True`, the benchmark's
problem: the plant (1)-(2) under the control (6), classical RK4 with sigma held over a step, and
after every step the divergence check, the level-set bookkeeping and conditions 1)-3) plus the dwell;
and the control effort, the sum over steps of |u|^2 dt with u at the first RK4 stage.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# The per-robot input columns the kernel reads, in its argument order.
INPUTS = ("x0", "y0", "theta0", "v0", "w0", "sigma0", "m", "inertia", "d", "b", "k_v", "b_w", "k_w",
          "theta1", "theta2", "delta_o", "delta_m", "tau_d", "c_m", "x_d", "y_d")  # fmt: skip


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


@njit(parallel=True, fastmath=False, cache=False)
def run(x0, y0, theta0, v0, w0, sigma0, m, inertia, d, b, k_v, b_w, k_w, theta1, theta2,
        delta_o, delta_m, tau_d, c_m_in, x_d, y_d, dt, n_steps):  # fmt: skip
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

        x, y, th, v, w = x0[i], y0[i], theta0[i], v0[i], w0[i]
        sigma = int(sigma0[i])
        k_last = 0
        switches = 0
        inside_switches = 0
        effort = 0.0  # sum over steps of |u|^2 dt, u at the step's first RK4 stage
        enter_k = 0 if kvi / 2 * ((x - xd) ** 2 + (y - yd) ** 2) <= level else -1
        for k in range(1, n_steps + 1):
            ts = th1 if sigma == 1 else th2
            a = closed_loop(x, y, th, v, w, ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)
            effort += (a[5] * a[5] + a[6] * a[6]) * dt
            bb = closed_loop(x + half * a[0], y + half * a[1], th + half * a[2], v + half * a[3],
                             w + half * a[4], ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)  # fmt: skip
            c = closed_loop(x + half * bb[0], y + half * bb[1], th + half * bb[2], v + half * bb[3],
                            w + half * bb[4], ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)  # fmt: skip
            e = closed_loop(x + dt * c[0], y + dt * c[1], th + dt * c[2], v + dt * c[3],
                            w + dt * c[4], ts, mi, ii, di, bi, kvi, bwi, kwi, xd, yd)  # fmt: skip
            x += sixth * (a[0] + 2 * bb[0] + 2 * c[0] + e[0])
            y += sixth * (a[1] + 2 * bb[1] + 2 * c[1] + e[1])
            th += sixth * (a[2] + 2 * bb[2] + 2 * c[2] + e[2])
            v += sixth * (a[3] + 2 * bb[3] + 2 * c[3] + e[3])
            w += sixth * (a[4] + 2 * bb[4] + 2 * c[4] + e[4])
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
            # The supervisor "theorem": conditions 1)-3) of Theorem 1 and the dwell.
            kappa_v = mi * v**2 / 2
            dist_old = abs(ex * nc1 + ey * ns1) if sigma == 1 else abs(ex * nc2 + ey * ns2)
            if (kappa_v <= kappa_max and dist_old <= dm and (phi > level or sigma != 1)
                    and k - k_last >= n_d):  # fmt: skip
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


def simulate(columns: dict[str, np.ndarray], *, dt: float, t_end: float) -> dict[str, np.ndarray]:
    """Run the kernel on `passwmr`-style columns; the summary columns that the benchmark compares."""
    n_steps = math.floor(t_end / dt + 0.5)
    args = [np.ascontiguousarray(columns[c], dtype=np.float64) for c in INPUTS]
    state, sigma, n_switch, n_inside, k_last, enter_k, diverged, effort = run(*args, dt, n_steps)
    out = {name: state[:, j] for j, name in enumerate(("x", "y", "theta", "v", "w"))}
    out.update(sigma=sigma, n_switch=n_switch, n_switch_inside=n_inside,
               t_last_switch=np.where(n_switch > 0, k_last * dt, np.nan),
               t_enter=np.where(enter_k >= 0, enter_k * dt, np.nan),
               status=np.where(diverged, "diverged", "ok"), effort=effort)  # fmt: skip
    return out
