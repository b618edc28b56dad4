"""The long-format `robots` table of a team batch: one row per robot, its columns and defaults,
and the conversion to the float64 columns that the Rust core and the reference both take.

Rows are grouped by `team` (an integer id) and ordered within a team by `robot` (0..n-1, the
robot's place in the chain p_e = (p_1 - p_2, ..., p_{n-1} - p_n)); without a `robot` column the
rows of a team are taken in input order. Team-level columns must hold one value per team; the
core checks that, and every value, and names the column, row, team and robot when one is wrong.
"""

from __future__ import annotations

import math

import numpy as np

from .._robots import read_table

REQUIRED = ("team", "x0", "y0", "theta0")

# Per-robot columns: they may differ between the robots of a team.
ROBOT_DEFAULTS: dict[str, float] = {
    "v0": 0.0,
    "w0": 0.0,
    "m": 1.0,
    "inertia": 1.0,
    "d": 0.0,
}

# Team-level columns: one value per team (repeat it on every row of the team, or give a scalar).
TEAM_DEFAULTS: dict[str, float] = {
    "sigma0": 1.0,
    "b": 1.0,
    "b_w": 1.0,
    "k_w": 1.0,
    "k_v": 1.0,
    "k_theta": 1.0,
    "theta1": 0.0,
    "theta2": math.pi / 2,
    "delta_o": 0.1,
    "delta_m": 0.01,
    "tau_d": 0.0,
    "c_m": math.nan,  # NaN: the team bound (docs/team.md)
}

DEFAULTS: dict[str, float] = {**ROBOT_DEFAULTS, **TEAM_DEFAULTS}
ROBOT_COLUMNS: tuple[str, ...] = ("x0", "y0", "theta0", *ROBOT_DEFAULTS)
TEAM_LEVEL: tuple[str, ...] = tuple(TEAM_DEFAULTS)
COLUMNS: tuple[str, ...] = ("team", "robot", *ROBOT_COLUMNS, *TEAM_LEVEL)


def appearance_order(team: np.ndarray) -> np.ndarray:
    """For every row, how many earlier rows have the same team: the default robot index."""
    order = np.argsort(team, kind="stable")
    sorted_team = team[order]
    starts = np.r_[True, sorted_team[1:] != sorted_team[:-1]]
    first_of_group = np.maximum.accumulate(np.where(starts, np.arange(team.size), 0))
    rank = np.empty(team.size, dtype=np.float64)
    rank[order] = np.arange(team.size) - first_of_group
    return rank


def to_team_columns(robots) -> dict[str, np.ndarray]:
    """Every column of COLUMNS as a contiguous float64 array of one common length."""
    arrays, n = read_table(robots, COLUMNS, REQUIRED)

    columns = {}
    for name in COLUMNS:
        if name == "robot" and name not in arrays:
            team = np.broadcast_to(arrays["team"], (n,))
            # Non-finite ids are refused by the core; rank them anyway so that it can say so.
            value = appearance_order(np.where(np.isfinite(team), team, 0.0))
        else:
            value = arrays.get(name, DEFAULTS.get(name))
        columns[name] = np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)))
    return columns
