"""The numba team kernel of the throughput benchmark: docs/team.md's law as a user would write it.

One team per `prange` iteration, its robots' state in small per-team arrays, scalar math
(`math.sin`/`math.cos`, libm), no fast-math. It implements docs/team.md with `decouple=True` and
either supervisor: each robot's plant (1)-(2) under (6) with its second term replaced by (16), the
potentials' gradients as rows of the graph Laplacian (a sum over the neighbours, as the core does:
O(n) per robot on the complete graph), classical RK4 of the whole team with sigma held over a
step, and after every step the divergence check, the level set {phi_bar_v <= delta_o^2}, and the
centralized supervisor (c1 on kappa_bar_v, c2 on dist(p_e, T_sigma), c3, the dwell) with
docs/team.md's kappa_max and team bound on c_m (closed forms: lambda = 2 + 2 cos(pi/n), a_hi = 1
for the chain, n / (2 - 2 cos(pi/n)) for the complete graph).

Teams are given as contiguous runs of rows (team t is rows start[t] .. start[t] + count[t] - 1, in
chain order); team-level values are read from a team's first row.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numba_kernel import cm_bound, switch_now

GRAPHS = {"chain": 0, "complete": 1}
RULES = {"theorem": 0, "dwell": 1}
ROBOT_INPUTS = ("x0", "y0", "theta0", "v0", "w0", "m", "inertia", "d")
TEAM_INPUTS = ("sigma0", "b", "b_w", "k_w", "k_v", "k_theta", "theta1", "theta2", "delta_o", "delta_m",
               "tau_d", "c_m")  # fmt: skip


@njit(fastmath=False, cache=False)
def laplacian_row(q, n, k, graph):
    """sum over the neighbours j of k of (q_k - q_j)."""
    if graph == 0:
        before = q[k] - q[k - 1] if k > 0 else 0.0
        after = q[k] - q[k + 1] if k + 1 < n else 0.0
        return before + after
    total = 0.0
    for j in range(n):
        if j != k:
            total += q[k] - q[j]
    return total


@njit(fastmath=False, cache=False)
def edge_sum(p, q, n, graph):
    """sum over the edges (i, j) of (p_i - p_j)^2 + (q_i - q_j)^2."""
    total = 0.0
    if graph == 0:
        for j in range(1, n):
            dp, dq = p[j - 1] - p[j], q[j - 1] - q[j]
            total += dp * dp + dq * dq
        return total
    for i in range(n):
        for j in range(i + 1, n):
            dp, dq = p[i] - p[j], q[i] - q[j]
            total += dp * dp + dq * dq
    return total


@njit(fastmath=False, cache=False)
def derivative(s, out, n, theta_s, m, inertia, d, b, b_w, k_w, k_v, k_theta, graph):
    """The team's closed loop: out[c, k] = d/dt of component c (x, y, theta, v, w) of robot k."""
    x, y, th, v, w = s[0], s[1], s[2], s[3], s[4]
    for k in range(n):
        cos_t, sin_t = math.cos(th[k]), math.sin(th[k])
        gx = k_v * laplacian_row(x, n, k, graph)  # d phi_bar_v / dx_k
        gy = k_v * laplacian_row(y, n, k, graph)
        gw = k_theta * laplacian_row(th, n, k, graph)  # d phi_bar_w / d theta_k
        mdk = m[k] * d[k]
        u_v = -mdk * w[k] * w[k] - (b * v[k] + gx * cos_t + gy * sin_t)  # (16)
        u_w = mdk * w[k] * v[k] - (b_w * w[k] + gw + k_w * (th[k] - theta_s))
        out[0, k] = v[k] * cos_t
        out[1, k] = v[k] * sin_t
        out[2, k] = w[k]
        out[3, k] = (u_v + mdk * w[k] * w[k]) / m[k]  # m v' = u_v + m d w w (2)
        out[4, k] = (u_w - mdk * w[k] * v[k]) / inertia[k]


@njit(fastmath=False, cache=False)
def dist_to(x, y, n, c, s):
    """dist(p_e, T_sigma) = sqrt(sum_k ((x_k - x_{k+1}) c + (y_k - y_{k+1}) s)^2)."""
    total = 0.0
    for k in range(n - 1):
        proj = (x[k] - x[k + 1]) * c + (y[k] - y[k + 1]) * s
        total += proj * proj
    return math.sqrt(total)


@njit(parallel=True, fastmath=False, cache=False)
def run(start, count, robot_in, team_in, graph, rule, dt, n_steps):
    """Every team over n_steps steps. robot_in: (8, rows) of ROBOT_INPUTS; team_in: (12, rows) of
    TEAM_INPUTS. Returns (state (5, rows), sigma, n_switch, n_switch_inside, k_last, enter_k, diverged)."""
    n_teams = start.shape[0]
    rows = robot_in.shape[1]
    final = np.empty((5, rows))
    sigma_out = np.empty(n_teams, np.int64)
    n_switch = np.zeros(n_teams, np.int64)
    n_inside = np.zeros(n_teams, np.int64)
    k_last_out = np.zeros(n_teams, np.int64)
    enter_out = np.empty(n_teams, np.int64)
    diverged = np.zeros(n_teams, np.bool_)
    half = dt / 2
    sixth = dt / 6
    for t in prange(n_teams):
        r0, n = start[t], count[t]
        m = robot_in[5, r0 : r0 + n]
        inertia = robot_in[6, r0 : r0 + n]
        d = robot_in[7, r0 : r0 + n]
        sigma = int(team_in[0, r0])
        b, b_w, k_w, k_v, k_theta = (team_in[1, r0], team_in[2, r0], team_in[3, r0], team_in[4, r0],
                                     team_in[5, r0])  # fmt: skip
        th1, th2, delta_o, delta_m = team_in[6, r0], team_in[7, r0], team_in[8, r0], team_in[9, r0]
        tau_d, c_m = team_in[10, r0], team_in[11, r0]
        lam = 2.0 + 2.0 * math.cos(math.pi / n)
        a_hi = 1.0 if graph == 0 else n / (2.0 - 2.0 * math.cos(math.pi / n))
        if math.isnan(c_m):
            c_m = cm_bound(k_v * a_hi, th1, th2, delta_o, delta_m)
        if not c_m > 0:
            c_m = math.nan  # condition 1) never holds
        m_min = m.min()
        kappa_max = 2 * b**2 * c_m**2 * delta_o**2 / (lam * m_min)
        level = delta_o**2
        n_d = math.floor(tau_d / dt + 0.5)
        nc1, ns1, nc2, ns2 = math.cos(th1), math.sin(th1), math.cos(th2), math.sin(th2)

        s = np.empty((5, n))
        for c in range(5):
            s[c] = robot_in[c, r0 : r0 + n]
        z = np.empty((5, n))
        k1, k2, k3, k4 = np.empty((5, n)), np.empty((5, n)), np.empty((5, n)), np.empty((5, n))
        k_last = 0
        switches = 0
        inside_switches = 0
        enter_k = 0 if k_v / 2 * edge_sum(s[0], s[1], n, graph) <= level else -1
        for k in range(1, n_steps + 1):
            ts = th1 if sigma == 1 else th2
            derivative(s, k1, n, ts, m, inertia, d, b, b_w, k_w, k_v, k_theta, graph)
            for c in range(5):
                for j in range(n):
                    z[c, j] = s[c, j] + half * k1[c, j]
            derivative(z, k2, n, ts, m, inertia, d, b, b_w, k_w, k_v, k_theta, graph)
            for c in range(5):
                for j in range(n):
                    z[c, j] = s[c, j] + half * k2[c, j]
            derivative(z, k3, n, ts, m, inertia, d, b, b_w, k_w, k_v, k_theta, graph)
            for c in range(5):
                for j in range(n):
                    z[c, j] = s[c, j] + dt * k3[c, j]
            derivative(z, k4, n, ts, m, inertia, d, b, b_w, k_w, k_v, k_theta, graph)
            finite = True
            for c in range(5):
                for j in range(n):
                    s[c, j] += sixth * (k1[c, j] + 2 * k2[c, j] + 2 * k3[c, j] + k4[c, j])
                    finite = finite and math.isfinite(s[c, j])
            if not finite:
                diverged[t] = True
                enter_k = -1
                break
            phi = k_v / 2 * edge_sum(s[0], s[1], n, graph)
            if phi > level:
                enter_k = -1
            elif enter_k < 0:
                enter_k = k
            kappa = 0.0
            for j in range(n):
                kappa += m[j] * s[3, j] ** 2 / 2
            if sigma == 1:
                dist_old = dist_to(s[0], s[1], n, nc1, ns1)
            else:
                dist_old = dist_to(s[0], s[1], n, nc2, ns2)
            if switch_now(rule, kappa, kappa_max, dist_old, delta_m, phi, level, sigma, k, k_last, n_d):
                sigma = 3 - sigma  # in effect from step k + 1
                k_last = k
                switches += 1
                if phi <= level:
                    inside_switches += 1
        for c in range(5):
            final[c, r0 : r0 + n] = s[c]
        sigma_out[t] = sigma
        n_switch[t] = switches
        n_inside[t] = inside_switches
        k_last_out[t] = k_last
        enter_out[t] = enter_k
    return final, sigma_out, n_switch, n_inside, k_last_out, enter_out, diverged


def simulate_team(columns: dict[str, np.ndarray], *, graph: str, dt: float, t_end: float,
                  supervisor: str = "theorem") -> tuple[dict, dict]:  # fmt: skip
    """Run the kernel on a long table whose rows are grouped by team (ascending ids) in chain order, every
    column given. Returns (per-team summary columns, per-robot final state columns)."""
    team = np.asarray(columns["team"], dtype=np.int64)
    if np.any(np.diff(team) < 0):
        raise ValueError("rows must be grouped by ascending team id")
    ids, start, count = np.unique(team, return_index=True, return_counts=True)
    robot_in = np.stack([np.asarray(columns[c], dtype=np.float64) for c in ROBOT_INPUTS])
    team_in = np.stack([np.asarray(columns[c], dtype=np.float64) for c in TEAM_INPUTS])
    n_steps = math.floor(t_end / dt + 0.5)
    final, sigma, n_switch, n_inside, k_last, enter_k, diverged = run(
        start.astype(np.int64), count.astype(np.int64), robot_in, team_in, GRAPHS[graph],
        RULES[supervisor], dt, n_steps,
    )  # fmt: skip
    summary = {"team": ids, "sigma": sigma, "n_switch": n_switch, "n_switch_inside": n_inside,
               "t_last_switch": np.where(n_switch > 0, k_last * dt, np.nan),
               "t_enter": np.where(enter_k >= 0, enter_k * dt, np.nan),
               "status": np.where(diverged, "diverged", "ok")}  # fmt: skip
    robots = {name: final[j] for j, name in enumerate(("x", "y", "theta", "v", "w"))}
    return summary, robots
