"""The long-format `robots` table of a team batch: one row per robot, its columns and defaults,
and the conversion to the float64 columns that the Rust core and the reference both take.

Rows are grouped by `team` (an integer id) and ordered within a team by `robot` (0..n-1, the
robot's place in the chain p_e = (p_1 - p_2, ..., p_{n-1} - p_n)); without a `robot` column the
rows of a team are taken in input order. Team-level columns must hold one value per team; the
core checks that, and every value, and names the column, row, team and robot when one is wrong.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import InvalidInputError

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
    if hasattr(robots, "to_dict") and hasattr(robots, "columns"):  # a pandas DataFrame
        items = {str(c): robots[c].to_numpy() for c in robots.columns}
    elif isinstance(robots, Mapping):
        items = {str(k): v for k, v in robots.items()}
    else:
        raise InvalidInputError(
            f"robots: expected a DataFrame or a mapping of column to values, got {type(robots).__name__}"
        )
    unknown = sorted(set(items) - set(COLUMNS))
    if unknown:
        raise InvalidInputError(
            f"robots: unknown column {unknown[0]!r}; the team columns are {', '.join(COLUMNS)}"
        )
    missing = [c for c in REQUIRED if c not in items]
    if missing:
        raise InvalidInputError(f"robots: required column {missing[0]!r} is missing")

    arrays: dict[str, np.ndarray] = {}
    for name, value in items.items():
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name}: not numeric ({exc})") from None
        if arr.ndim > 1:
            raise InvalidInputError(f"{name}: expected a scalar or a 1-D array, got shape {arr.shape}")
        arrays[name] = arr

    lengths = {name: arr.shape[0] for name, arr in arrays.items() if arr.ndim == 1}
    n = max(lengths.values(), default=1)
    for name, length in lengths.items():
        if length != n:
            longest = max(lengths, key=lengths.get)
            raise InvalidInputError(
                f"{name}: has {length} values but {longest} has {n}; arrays must have one length"
            )
    if n == 0:
        raise InvalidInputError("robots: no robots (every array is empty)")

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
