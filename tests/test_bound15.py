"""(15) => (13) against the geometry, for the core's and the reference's bound (and the team's).

(13): for (x, y) outside L = {phi_v <= delta_o^2} in the strip of width delta_m about M_i,
dist((x, y), strip of M_j) >= c_m sqrt(phi_v). The strip of M_old outside L is sampled densely and
the smallest ratio compared with the bound: never below it, and equal to it (to 1e-6) at the worst
point, the corner where the strip's edge leaves L. A bound 12 % too large (sin psi_o for
sin(psi_o - dpsi)) fails the first check, a needlessly small one the second.
"""

from __future__ import annotations

import numpy as np
import pytest

import passwmr
from passwmr import reference
from passwmr.team import reference as team_reference
from passwmr.team import simulate_team

BOUNDS = {"core": passwmr.cm_bound, "reference": reference.cm_bound}


def sampled_minimum(k_v, theta_old, theta_new, delta_o, delta_m):
    """min over the strip of M_old outside L of dist(p, strip of M_new)/sqrt(phi_v), by sampling
    p = t u + s n_old: a grid across the strip, geometric along it from L's boundary out."""
    alpha = np.sqrt(2 / k_v)
    n_old = np.array([np.cos(theta_old), np.sin(theta_old)])
    n_new = np.array([np.cos(theta_new), np.sin(theta_new)])
    u = np.array([-n_old[1], n_old[0]])
    s = delta_m * np.linspace(-1, 1, 65)[:, None]
    t = np.sqrt((alpha * delta_o) ** 2 - s**2) * 1.02 ** np.arange(400)[None, :]
    worst = np.inf
    for sign in (1, -1):
        p = sign * t[..., None] * u + s[..., None] * n_old
        phi = k_v / 2 * (p**2).sum(-1)
        assert (phi >= delta_o**2 * (1 - 1e-12)).all()  # outside L, or on its edge
        to_strip = np.maximum(np.abs(p @ n_new) - delta_m, 0)
        worst = min(worst, (to_strip / np.sqrt(phi)).min())
    return worst


@pytest.mark.parametrize("impl", BOUNDS)
def test_the_bound_15_is_the_worst_ratio_of_13_outside_the_level_set(impl):
    rng = np.random.default_rng(15)
    n = 150
    k_v = rng.uniform(0.2, 5, n)
    theta1 = rng.uniform(-3.2, 3.2, n)
    theta2 = theta1 + rng.uniform(0.2, 2.9, n) + np.where(rng.random(n) < 0.3, np.pi, 0)
    delta_o = rng.uniform(0.05, 0.5, n)
    delta_m = np.sqrt(2 / k_v) * delta_o * rng.uniform(0.005, 0.3, n)
    bound = np.asarray(BOUNDS[impl](k_v, theta1, theta2, delta_o, delta_m))
    checked = 0
    for i in np.flatnonzero(bound > 0):
        for old, new in ((theta1[i], theta2[i]), (theta2[i], theta1[i])):  # (i, j) = (1, 2), (2, 1)
            worst = sampled_minimum(k_v[i], old, new, delta_o[i], delta_m[i])
            assert worst >= bound[i] * (1 - 1e-9), (i, worst, bound[i])
            assert worst <= bound[i] * (1 + 1e-6), (i, worst, bound[i])
        checked += 1
    assert checked > 80


def team_positions(ex, ey):
    """Positions (n,) whose chain differences p_k - p_{k+1} are ex, ey (n - 1,)."""
    return np.r_[0.0, -np.cumsum(ex)], np.r_[0.0, -np.cumsum(ey)]


def team_phi(x, y, k_v, graph):
    n = len(x)
    edges = [(k, k + 1) for k in range(n - 1)] if graph == "chain" else \
        [(i, j) for i in range(n) for j in range(i + 1, n)]  # fmt: skip
    return k_v / 2 * sum((x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 for i, j in edges)


def team_dist(x, y, theta):
    return np.sqrt((((x[:-1] - x[1:]) * np.cos(theta) + (y[:-1] - y[1:]) * np.sin(theta)) ** 2).sum())


@pytest.mark.parametrize("impl", ["core", "reference"])
@pytest.mark.parametrize("graph", ["chain", "complete"])
def test_the_team_bound_holds_over_the_strip_of_t_old_and_is_attained(impl, graph):
    """docs/team.md: c_m = cm_bound(k_v a_hi, ...) makes (13) hold in p_e space; the worst point is
    the planar corner of (15) along the stiffest direction of phi_bar_v."""
    rng = np.random.default_rng(17)
    simulate = simulate_team if impl == "core" else team_reference.simulate_team
    k_v, theta1, theta2, delta_o, delta_m = 1.7, 0.2, 1.6, 0.2, 0.004
    for n in (2, 3, 5):
        teams = {"team": 0, "x0": np.arange(n) * 1.0, "y0": 0.0, "theta0": 0.0, "k_v": k_v,
                 "theta1": theta1, "theta2": theta2, "delta_o": delta_o, "delta_m": delta_m}  # fmt: skip
        c_m = simulate(teams, graph=graph, t_end=0.002, dt=1e-3).summary["c_m"].iloc[0]
        assert c_m > 0
        # A of phi_bar_v = k_v/2 p_e^T (A (x) I_2) p_e, from the potential itself
        eye = np.eye(n - 1)
        q = [[2 * team_phi(*team_positions(eye[i] + eye[j], 0 * eye[0]), k_v, graph) / k_v
              for j in range(n - 1)] for i in range(n - 1)]  # fmt: skip
        a = np.array([[(q[i][j] - q[i][i] / 4 - q[j][j] / 4) / 2 for j in range(n - 1)]
                      for i in range(n - 1)])  # fmt: skip
        eigenvalues, vectors = np.linalg.eigh(a)
        w = vectors[:, -1]
        alpha = np.sqrt(2 / (k_v * eigenvalues[-1]))
        n1, u1 = np.array([np.cos(theta1), np.sin(theta1)]), np.array([-np.sin(theta1), np.cos(theta1)])
        ratios = []
        for sign in (1, -1):  # the corners of the strip of T_1 on L's boundary
            e = sign * np.sqrt((alpha * delta_o) ** 2 - delta_m**2) * u1 + delta_m * n1
            x, y = team_positions(e[0] * w, e[1] * w)
            phi = team_phi(x, y, k_v, graph)
            assert phi == pytest.approx(delta_o**2, rel=1e-9)
            assert team_dist(x, y, theta1) == pytest.approx(delta_m, rel=1e-9)
            ratios.append(max(team_dist(x, y, theta2) - delta_m, 0) / np.sqrt(phi))
        assert min(ratios) == pytest.approx(c_m, rel=1e-9)
        # random points of the strip of T_1 outside L: (13) holds at every one
        for _ in range(300):
            ex, ey = rng.uniform(-1, 1, n - 1), rng.uniform(-1, 1, n - 1)
            along = ex * n1[0] + ey * n1[1]
            keep = rng.uniform(0, 1e-3)
            ex, ey = ex - along * (1 - keep) * n1[0], ey - along * (1 - keep) * n1[1]
            scale = delta_o / np.sqrt(team_phi(*team_positions(ex, ey), k_v, graph)) * rng.uniform(1, 3)
            x, y = team_positions(ex * scale, ey * scale)
            phi = team_phi(x, y, k_v, graph)
            if phi <= delta_o**2 or team_dist(x, y, theta1) > delta_m:
                continue
            assert max(team_dist(x, y, theta2) - delta_m, 0) / np.sqrt(phi) >= c_m * (1 - 1e-9)
