"""Margins: how far each robot was from breaking each claim of Theorem 1 (docs/semantics.md,
"Margins"), from a run's summary and its switch log.

Each margin is a signed number, continuous in the robot's switches, zero on the claim's boundary,
positive where the claim holds and negative where it fails (at exactly zero the claim's own
inequality decides: a strict decrease fails, a non-strict bound holds). A claim with nothing to
measure (no switch, fewer than two switches outside L) has margin +inf, except the decrease of
phi_v, whose largest value is 1.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

# claim -> (its margin column, the summary's own verdict as a function of the summary)
CLAIMS = {
    "phi_decreasing": "margin_phi_decreasing",
    "at_most_one_inside": "margin_at_most_one_inside",
    "premise_all": "margin_premise",
    "entered": "margin_entered",
    "ratio_min_over_c_m": "margin_ratio",
}
MARGINS = tuple(CLAIMS.values())


def violated(claim: str, summary: pd.DataFrame) -> np.ndarray:
    """Where `claim` fails, by the summary's own columns (not by the margin)."""
    s = summary
    with np.errstate(invalid="ignore"):
        out = {
            "phi_decreasing": lambda: ~s["phi_decreasing"].to_numpy(bool),
            "at_most_one_inside": lambda: s["n_switch_inside"].to_numpy() > 1,
            "premise_all": lambda: ~s["premise_all"].to_numpy(bool),
            "entered": lambda: ~(s["phi"].to_numpy() <= s["delta_o"].to_numpy() ** 2),
            "ratio_min_over_c_m": lambda: s["ratio_min"].to_numpy() < s["c_m"].to_numpy(),
        }[claim]()
    return np.asarray(out, dtype=bool)


def _share(drop: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """drop / (|drop| + kappa_v(t_i)): the sign of the drop of phi_v, scaled by the kinetic energy
    the switch started with (by (11), drop >= -kappa_v(t_i) + the energy dissipated; Lemma 1's
    claim is that the dissipation beats kappa_v(t_i)). In [-1, 1]; 0 where nothing moved."""
    scale = np.abs(drop) + kappa
    return np.divide(drop, scale, out=np.zeros_like(drop), where=scale > 0)


def margins(summary: pd.DataFrame, switches: pd.DataFrame) -> pd.DataFrame:
    """The MARGINS of every robot of `summary` (indexed as it), from its switch log `switches`
    (robot = the 0-based row of summary). A robot whose log was cut short (n_switch > the switches
    logged) gets NaN for the margins that need every switch."""
    n = len(summary)
    level = summary["delta_o"].to_numpy() ** 2
    robot = switches["robot"].to_numpy(np.int64)
    logged = np.bincount(robot, minlength=n)
    whole = logged == summary["n_switch"].to_numpy()
    phi = switches["phi"].to_numpy()
    outside = phi > level[robot]

    decrease = np.ones(n)  # the least decrease of phi_v between outside switches, over the energy spent
    second = np.full(n, np.inf)  # the second smallest phi_v at a switch to sigma = 1, / delta_o^2 - 1
    premise = np.full(n, np.inf)  # the least slack of conditions 1)-2) over switches
    # condition 1) as Theorem 1's premise states it, with the true m (the supervisor's uses m_hat)
    kappa_max = (
        2 * summary["b"] ** 2 * summary["c_m"] ** 2 * summary["delta_o"] ** 2 / summary["m"]
    ).to_numpy()[robot]
    delta_m = summary["delta_m"].to_numpy()[robot]
    with np.errstate(invalid="ignore", divide="ignore"):
        slack = np.minimum(1.0 - switches["kappa_v"].to_numpy() / kappa_max,
                           1.0 - switches["dist"].to_numpy() / delta_m)  # fmt: skip
        np.minimum.at(premise, robot, np.where(np.isnan(slack), -np.inf, slack))
        # consecutive outside switches of one robot (the log is in order of robot, then i)
        o = np.flatnonzero(outside)
        pair = robot[o][1:] == robot[o][:-1]
        drop = phi[o][:-1][pair] - phi[o][1:][pair]
        kappa = switches["kappa_v"].to_numpy()[o][:-1][pair]
        np.minimum.at(decrease, robot[o][1:][pair], _share(drop, kappa))
        rel = phi / level[robot] - 1.0
    # only a switch to sigma = 1 can happen inside L (3 b)): the others cannot be a second one there
    to_1 = np.flatnonzero(switches["sigma"].to_numpy() == 1)
    order = to_1[np.lexsort((rel[to_1], robot[to_1]))]
    rank = np.arange(len(order)) - np.searchsorted(robot[order], robot[order])  # 0-based rank per robot
    at = order[rank == 1]
    second[robot[at]] = rel[at]
    premise = np.where(np.isneginf(premise), np.nan, premise)  # c_m unknown: condition 1) has no slack
    with np.errstate(invalid="ignore", divide="ignore"):
        entered = 1.0 - summary["phi"].to_numpy() / level
        ratio = summary["ratio_min"].to_numpy() / summary["c_m"].to_numpy() - 1.0
    ratio = np.where(np.isnan(summary["ratio_min"].to_numpy()), np.inf, ratio)
    cut = ~whole
    out = {
        "margin_phi_decreasing": np.where(cut, np.nan, decrease),
        "margin_at_most_one_inside": np.where(cut, np.nan, second),
        "margin_premise": np.where(cut, np.nan, premise),
        "margin_entered": entered,
        "margin_ratio": ratio,
    }
    return pd.DataFrame(out, index=summary.index)
