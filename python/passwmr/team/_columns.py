"""The long-format `robots` table of a team batch: one row per robot, its columns and defaults,
and the conversion to the float64 columns that the Rust core and the reference both take.

Rows are grouped by `team` (an integer id) and ordered within a team by `robot` (0..n-1, the
robot's place in the chain p_e = (p_1 - p_2, ..., p_{n-1} - p_n)); without a `robot` column the
rows of a team are taken in input order. Team-level columns must hold one value per team; the
core checks that, and every value, and names the column, row, team and robot when one is wrong.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from .. import _core
from .._robots import read_table


class TeamColumn(NamedTuple):
    """One column of the core's team table (rust/core/src/columns.rs): a column and its level,
    "id" (team, robot), "robot" (may differ along a team) or "team" (one value per team)."""

    name: str
    default: float | None  # None: required, but for `robot` (absent: the input order in the team)
    unit: str
    rule: str
    doc: str
    level: str


# The core's table: the columns shared with a single robot are that robot's column.
COLUMNS: Mapping[str, TeamColumn] = MappingProxyType({c[0]: TeamColumn(*c) for c in _core.TEAM_COLUMNS})
REQUIRED: tuple[str, ...] = tuple(n for n, c in COLUMNS.items() if c.default is None and n != "robot")
# Per-robot columns: they may differ between the robots of a team.
ROBOT_COLUMNS: tuple[str, ...] = tuple(n for n, c in COLUMNS.items() if c.level == "robot")
# Team-level columns: one value per team (repeat it on every row of the team, or give a scalar).
TEAM_LEVEL: tuple[str, ...] = tuple(n for n, c in COLUMNS.items() if c.level == "team")
ROBOT_DEFAULTS: Mapping[str, float] = MappingProxyType(
    {n: d for n in ROBOT_COLUMNS if (d := COLUMNS[n].default) is not None}
)
# c_m = NaN: the team bound (docs/team.md)
TEAM_DEFAULTS: Mapping[str, float] = MappingProxyType(
    {n: d for n in TEAM_LEVEL if (d := COLUMNS[n].default) is not None}
)
DEFAULTS: Mapping[str, float] = MappingProxyType({**ROBOT_DEFAULTS, **TEAM_DEFAULTS})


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
