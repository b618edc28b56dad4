"""Pure-Python/numpy reference integrator for teams: an independent check of the Rust core.

It implements docs/team.md step by step and shares no numerical code with `rust/core`: every
robot of every team is one entry of flat float64 arrays, the graph is a list of edges between
those entries, sums over a team or over edges are `np.bincount`s, and the constants of the
supervisor come from eigenvalues computed here with numpy rather than from the closed forms the
core uses. A team that diverged is frozen by masking. Equation numbers are the paper's.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from .. import reference as single
from .._core import validate_team as _core_validate_team
from ._columns import ROBOT_COLUMNS, TEAM_LEVEL, to_team_columns
from ._result import build

__all__ = ["constants", "simulate_team"]


@cache
def constants(graph: str, n: int) -> tuple[float, float]:
    """(lambda, a_hi) for a team of n: lambda_max(E^T E) of the chain incidence E (so that
    ||v_e||^2 <= lambda sum v_k^2), and lambda_max of the matrix A with sum_edges ||p_i - p_j||^2
    = p_e^T (A (x) I) p_e, computed as (E^+)^T L E^+ from the graph Laplacian L."""
    incidence = np.eye(n - 1, n) - np.eye(n - 1, n, k=1)  # row k: robot k minus robot k+1
    if graph == "complete":
        adjacency = np.ones((n, n)) - np.eye(n)
    else:
        adjacency = np.eye(n, k=1) + np.eye(n, k=-1)
    laplacian = np.diag(adjacency.sum(axis=1)) - adjacency
    pinv = np.linalg.pinv(incidence)
    lam = float(np.linalg.eigvalsh(incidence.T @ incidence).max())
    a_hi = float(np.linalg.eigvalsh(pinv.T @ laplacian @ pinv).max())
    return lam, a_hi


class _Teams:
    """The layout of a batch: robots sorted by (team, robot), edges, per-team constants."""

    def __init__(self, columns, graph):
        team = columns["team"].astype(np.int64)
        robot = columns["robot"].astype(np.int64)
        self.order = np.lexsort((robot, team))  # sorted rows: team, then chain position
        ids, start, count = np.unique(team[self.order], return_index=True, return_counts=True)
        self.ids, self.start, self.count = ids, start, count
        self.n_teams, self.n_robots = ids.size, team.size
        self.tix = np.repeat(np.arange(ids.size), count)  # team index of every (sorted) robot
        self.robot = robot[self.order]
        self.first_row = np.minimum.reduceat(self.order, start)

        # p_e: consecutive robots of one team; the potential's edges: the same, or every pair.
        same = self.tix[1:] == self.tix[:-1]
        self.ci = np.flatnonzero(same)
        self.cj = self.ci + 1
        if graph == "chain":
            self.ei, self.ej = self.ci, self.cj
        else:
            ei, ej = [], []
            for n in np.unique(count):
                iu, ju = np.triu_indices(n, 1)
                s = start[count == n][:, None]
                ei.append((s + iu).ravel())
                ej.append((s + ju).ravel())
            self.ei, self.ej = np.concatenate(ei), np.concatenate(ej)
        self.etix, self.ctix = self.tix[self.ei], self.tix[self.ci]

        robot_level = {c: columns[c][self.order] for c in ROBOT_COLUMNS}
        team_level = {c: columns[c][self.order][start] for c in TEAM_LEVEL}
        self.r, self.t = robot_level, team_level
        lam, a_hi = np.array([constants(graph, int(n)) for n in count]).T
        bound = single.cm_bound(team_level["k_v"] * a_hi, team_level["theta1"], team_level["theta2"],
                                team_level["delta_o"], team_level["delta_m"])  # fmt: skip
        c_m = np.where(np.isnan(team_level["c_m"]), bound, team_level["c_m"])
        self.c_m = np.where(c_m > 0, c_m, np.nan)  # not > 0: "dwell" runs with c_m = NaN
        m_min = np.minimum.reduceat(robot_level["m"], start)
        # condition 1) in p_e space: 2 b^2 c_m^2 delta_o^2 / (lambda m_min)
        self.kappa_max = 2 * team_level["b"] ** 2 * self.c_m**2 * team_level["delta_o"] ** 2 / (lam * m_min)

    def per_team(self, values):
        """Sum of a per-robot array over each team."""
        return np.bincount(self.tix, weights=values, minlength=self.n_teams)

    def laplacian(self, q):
        """sum over the neighbours j of k of (q_k - q_j), for every robot k."""
        d = q[self.ei] - q[self.ej]
        return np.bincount(self.ei, d, self.n_robots) - np.bincount(self.ej, d, self.n_robots)

    def edge_sum(self, q1, q2=None):
        """sum over each team's edges of (q1_i - q1_j)^2 (+ (q2_i - q2_j)^2)."""
        d = (q1[self.ei] - q1[self.ej]) ** 2
        if q2 is not None:
            d = d + (q2[self.ei] - q2[self.ej]) ** 2
        return np.bincount(self.etix, d, self.n_teams)

    def chain_sum(self, values):
        return np.bincount(self.ctix, values, self.n_teams)

    def phi_v(self, x, y):
        """phi_bar_v = k_v/2 sum_edges ||p_i - p_j||^2 per team."""
        return self.t["k_v"] / 2 * self.edge_sum(x, y)

    def phi_w(self, theta):
        """phi_bar_w = k_theta/2 sum_edges (theta_i - theta_j)^2 per team."""
        return self.t["k_theta"] / 2 * self.edge_sum(theta)

    def p_e_norm(self, x, y):
        dx, dy = x[self.ci] - x[self.cj], y[self.ci] - y[self.cj]
        return np.sqrt(self.chain_sum(dx**2 + dy**2))

    def theta_e_norm(self, theta):
        return np.sqrt(self.chain_sum((theta[self.ci] - theta[self.cj]) ** 2))

    def dist(self, x, y, theta_s):
        """dist(p_e, T_sigma) = ||x_e cos theta_s + y_e sin theta_s|| per team."""
        c, s = np.cos(theta_s)[self.ctix], np.sin(theta_s)[self.ctix]
        proj = (x[self.ci] - x[self.cj]) * c + (y[self.ci] - y[self.cj]) * s
        return np.sqrt(self.chain_sum(proj**2))

    def kappa_v(self, v):
        """kappa_bar_v = sum_k m_k v_k^2 / 2 per team."""
        return self.per_team(self.r["m"] * v**2 / 2)


def _closed_loop(state, theta_s, teams, decouple):
    """The plants (1)-(2) under (6) with its second term replaced by (16), theta_s per robot."""
    x, y, theta, v, w = state
    t = {k: val[teams.tix] for k, val in teams.t.items()}  # team-level values per robot
    gx = t["k_v"] * teams.laplacian(x)  # d phi_bar_v / dx_k
    gy = t["k_v"] * teams.laplacian(y)  # d phi_bar_v / dy_k
    gw = t["k_theta"] * teams.laplacian(theta)  # d phi_bar_w / d theta_k
    m, d = teams.r["m"], teams.r["d"]
    on = 1.0 if decouple else 0.0
    u_v = -m * d * w * w * on - (t["b"] * v + gx * np.cos(theta) + gy * np.sin(theta))  # (16)
    u_w = m * d * w * v * on - (t["b_w"] * w + gw + t["k_w"] * (theta - theta_s))  # (16)
    return single.plant(state, (u_v, u_w), teams.r)


def _rk4_step(state, theta_s, teams, decouple, dt):
    """One classical Runge-Kutta 4 step with theta_sigma held over the step."""

    def shifted(h, k):
        return tuple(s + h * ks for s, ks in zip(state, k, strict=True))

    k1 = _closed_loop(state, theta_s, teams, decouple)
    k2 = _closed_loop(shifted(dt / 2, k1), theta_s, teams, decouple)
    k3 = _closed_loop(shifted(dt / 2, k2), theta_s, teams, decouple)
    k4 = _closed_loop(shifted(dt, k3), theta_s, teams, decouple)
    return tuple(
        s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )


def simulate_team(robots, *, graph="chain", dt=1e-3, t_end=30.0, supervisor="theorem", decouple=True,
                  log_switches=64, record_every=None, threads=None):  # fmt: skip
    """Reference twin of `passwmr.team.simulate_team` (threads is accepted and ignored)."""
    columns = to_team_columns(robots)
    _core_validate_team(columns, graph, dt, t_end, supervisor, log_switches, record_every, threads)
    return _run(columns, graph=graph, dt=dt, t_end=t_end, supervisor=supervisor, decouple=decouple,
                log_switches=log_switches, record_every=record_every)  # fmt: skip


_I, _F, _B = np.int64, np.float64, np.bool_
_SWITCH = {"team": _I, "i": _I, "k": _I, "t": _F, "sigma": _I, "p_e_norm": _F, "theta_e_norm": _F,
           "phi_v": _F, "kappa_v": _F, "dist": _F, "ratio": _F, "premise": _B}  # fmt: skip
_TRAJ = {"team": _I, "robot": _I, "k": _I, "t": _F, "x": _F, "y": _F, "theta": _F, "v": _F, "w": _F,
         "sigma": _I}  # fmt: skip
_TEAM_TRAJ = {"team": _I, "k": _I, "t": _F, "sigma": _I, "p_e_norm": _F, "theta_e_norm": _F,
              "phi_v": _F, "phi_w": _F, "kappa_v": _F}  # fmt: skip


def _concat(chunks, dtypes, keys):
    """Concatenate per-step chunks, then sort stably by `keys` (time order is kept within)."""
    out = {name: np.concatenate([c[name] for c in chunks]).astype(dt, copy=False) if chunks
           else np.empty(0, dtype=dt) for name, dt in dtypes.items()}  # fmt: skip
    order = np.lexsort([out[k] for k in reversed(keys)])
    return {name: col[order] for name, col in out.items()}


def _run(columns, *, graph, dt, t_end, supervisor, decouple, log_switches, record_every):
    """The batch on validated columns (from `to_team_columns`); no validation here."""
    teams = _Teams(columns, graph)
    tl = teams.t
    n_teams = teams.n_teams
    n_steps = math.floor(t_end / dt + 0.5)
    n_d = np.floor(tl["tau_d"] / dt + 0.5).astype(np.int64)
    level = tl["delta_o"] ** 2
    team_ids = teams.ids

    r = teams.r
    state = tuple(np.array(r[c]) for c in ("x0", "y0", "theta0", "v0", "w0"))
    sigma = tl["sigma0"].astype(np.int64)
    k_last = np.zeros(n_teams, np.int64)
    n_switch = np.zeros(n_teams, np.int64)
    n_inside = np.zeros(n_teams, np.int64)
    n_outside = np.zeros(n_teams, np.int64)
    last_phi_out = np.full(n_teams, np.inf)
    phi_decreasing = np.ones(n_teams, bool)
    premise_all = np.ones(n_teams, bool)
    ratio_min = np.full(n_teams, np.inf)
    diverged = np.zeros(n_teams, bool)
    enter_k = np.where(teams.phi_v(state[0], state[1]) <= level, 0, -1)
    switch_chunks, traj_chunks, team_chunks = [], [], []

    def theta_of(sig):
        return np.where(sig == 1, tl["theta1"], tl["theta2"])

    def record(k, live):
        x, y, theta, v, w = state
        rows = live[teams.tix]
        traj_chunks.append({"team": team_ids[teams.tix][rows], "robot": teams.robot[rows],
                            "k": np.full(rows.sum(), k), "t": np.full(rows.sum(), k * dt),
                            "x": x[rows], "y": y[rows], "theta": theta[rows], "v": v[rows], "w": w[rows],
                            "sigma": sigma[teams.tix][rows]})  # fmt: skip
        team_chunks.append({"team": team_ids[live], "k": np.full(live.sum(), k),
                            "t": np.full(live.sum(), k * dt), "sigma": sigma[live],
                            "p_e_norm": teams.p_e_norm(x, y)[live],
                            "theta_e_norm": teams.theta_e_norm(theta)[live],
                            "phi_v": teams.phi_v(x, y)[live], "phi_w": teams.phi_w(theta)[live],
                            "kappa_v": teams.kappa_v(v)[live]})  # fmt: skip

    if record_every is not None:
        record(0, np.ones(n_teams, bool))
    with np.errstate(all="ignore"):  # non-finite states are expected of diverging teams
        for k in range(1, n_steps + 1):
            new = _rk4_step(state, theta_of(sigma)[teams.tix], teams, decouple, dt)
            running = ~diverged
            if running.all():
                state = new
            else:
                keep = running[teams.tix]
                state = tuple(np.where(keep, a, b) for a, b in zip(new, state, strict=True))
            bad = ~np.logical_and.reduce([np.isfinite(s) for s in state])
            finite = teams.per_team(bad.astype(np.float64)) == 0
            diverged |= running & ~finite
            live = running & finite
            x, y, theta, v, w = state
            phi = teams.phi_v(x, y)
            kappa_v = teams.kappa_v(v)
            inside = phi <= level
            enter_k = np.where(live & inside & (enter_k < 0), k, enter_k)
            enter_k = np.where(live & ~inside, -1, enter_k)

            dist_old = teams.dist(x, y, theta_of(sigma))
            c1 = kappa_v <= teams.kappa_max  # 1) kappa_bar_v small (NaN: false)
            c2 = dist_old <= tl["delta_m"]  # 2) within delta_m of T_sigma(t^-) in p_e space
            c3 = (phi > level) | (sigma != 1)  # 3) a) outside the level set, or b) sigma != 1
            dwell = k - k_last >= n_d
            switch = (c1 & c2 & c3 & dwell) if supervisor == "theorem" else (c3 & dwell)
            switch &= live
            if switch.any():
                j = np.flatnonzero(switch)
                new_sigma = 3 - sigma
                ratio = teams.dist(x, y, theta_of(new_sigma)) / np.sqrt(phi)
                out = phi > level
                phi_decreasing[j] &= ~out[j] | (phi[j] < last_phi_out[j])
                last_phi_out[j] = np.where(out[j], phi[j], last_phi_out[j])
                ratio_min[j] = np.where(out[j], np.minimum(ratio_min[j], ratio[j]), ratio_min[j])
                n_outside[j] += out[j]
                n_inside[j] += ~out[j]
                premise = c1 & c2
                premise_all[j] &= premise[j]
                n_switch[j] += 1
                k_last[j] = k
                sigma[j] = new_sigma[j]  # in effect from step k + 1
                jk = j[n_switch[j] <= log_switches]
                switch_chunks.append({"team": team_ids[jk], "i": n_switch[jk], "k": np.full(jk.shape, k),
                                      "t": np.full(jk.shape, k * dt), "sigma": sigma[jk],
                                      "p_e_norm": teams.p_e_norm(x, y)[jk],
                                      "theta_e_norm": teams.theta_e_norm(theta)[jk], "phi_v": phi[jk],
                                      "kappa_v": kappa_v[jk], "dist": dist_old[jk], "ratio": ratio[jk],
                                      "premise": premise[jk]})  # fmt: skip
            if record_every is not None and k % record_every == 0:
                record(k, live)

        x, y, theta, v, w = state
        summary = {
            "team": team_ids, "n": teams.count.astype(np.int64), "first_row": teams.first_row,
            "sigma": sigma, "p_e_norm": teams.p_e_norm(x, y), "theta_e_norm": teams.theta_e_norm(theta),
            "phi_v": teams.phi_v(x, y), "phi_w": teams.phi_w(theta), "kappa_v": teams.kappa_v(v),
            "dist": teams.dist(x, y, theta_of(sigma)),
            "n_switch": n_switch, "n_switch_inside": n_inside,
            "t_last_switch": np.where(n_switch > 0, k_last * dt, np.nan),
            "t_enter": np.where(~diverged & (enter_k >= 0), enter_k * dt, np.nan),
            "c_m": teams.c_m, "kappa_max": teams.kappa_max,
            "phi_decreasing": phi_decreasing, "premise_all": premise_all,
            "ratio_min": np.where(n_outside > 0, ratio_min, np.nan),
            "status": np.array(["diverged" if dv else "ok" for dv in diverged], dtype=object),
        }  # fmt: skip
    robots = {"team": team_ids[teams.tix], "robot": teams.robot, "row": teams.order,
              "x": x, "y": y, "theta": theta, "v": v, "w": w}  # fmt: skip
    switches = _concat(switch_chunks, _SWITCH, ["team"])
    trajectory = None if record_every is None else _concat(traj_chunks, _TRAJ, ["team", "robot"])
    team_trajectory = None if record_every is None else _concat(team_chunks, _TEAM_TRAJ, ["team"])
    return build(columns, summary, robots, switches, trajectory, team_trajectory)
