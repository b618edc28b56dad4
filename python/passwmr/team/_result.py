"""The outcome of a team batch: a summary per team, the robots' final states, a switch log, and
optional trajectories (docs/team.md defines every column)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import _display
from ._columns import ROBOT_COLUMNS, TEAM_LEVEL

SUMMARY_OUTPUTS = (
    "sigma", "p_e_norm", "theta_e_norm", "phi_v", "phi_w", "kappa_v", "dist", "n_switch",
    "n_switch_inside", "t_last_switch", "t_enter", "c_m", "kappa_max", "phi_decreasing",
    "premise_all", "ratio_min", "status",
)  # fmt: skip
ROBOT_OUTPUTS = ("x", "y", "theta", "v", "w")
SWITCH_COLUMNS = (
    "team", "i", "k", "t", "sigma", "p_e_norm", "theta_e_norm", "phi_v", "kappa_v", "dist", "ratio",
    "premise",
)  # fmt: skip
TRAJECTORY_COLUMNS = ("team", "robot", "k", "t", "x", "y", "theta", "v", "w", "sigma")
TEAM_TRAJECTORY_COLUMNS = (
    "team", "k", "t", "sigma", "p_e_norm", "theta_e_norm", "phi_v", "phi_w", "kappa_v",
)  # fmt: skip


@dataclass(frozen=True)
class TeamResult:
    """What `simulate_team` reports.

    - `summary`: one row per team, in ascending team id: team, n, the team-level inputs, then
      SUMMARY_OUTPUTS (c_m as used).
    - `robots`: one row per robot, in team then chain order: team, robot, row (the input row),
      the per-robot inputs, then the final state x, y, theta, v, w.
    - `switches`: the first `log_switches` switches of each team.
    - `trajectory` (per robot) and `team_trajectory` (per team): with `record_every = N`, the
      states at t_0 and every N-th step; None otherwise.
    """

    summary: pd.DataFrame
    robots: pd.DataFrame
    switches: pd.DataFrame
    trajectory: pd.DataFrame | None = None
    team_trajectory: pd.DataFrame | None = None

    def __repr__(self) -> str:
        return _display.text(self, "TeamResult", "teams")

    def _repr_html_(self) -> str:
        return _display.card(self, "TeamResult", "teams")


def build(inputs: dict, summary: dict, robots: dict, switches: dict, trajectory: dict | None,
          team_trajectory: dict | None) -> TeamResult:  # fmt: skip
    """Assemble a TeamResult from column dictionaries (the inputs as from `to_team_columns`)."""
    first = np.asarray(summary["first_row"], dtype=np.int64)
    teams = {"team": summary["team"], "n": summary["n"]}
    teams.update({k: inputs[k][first] for k in TEAM_LEVEL if k != "c_m"})
    teams.update({k: summary[k] for k in SUMMARY_OUTPUTS})
    row = np.asarray(robots["row"], dtype=np.int64)
    members = {"team": robots["team"], "robot": robots["robot"], "row": row}
    members.update({k: inputs[k][row] for k in ROBOT_COLUMNS})
    members.update({k: robots[k] for k in ROBOT_OUTPUTS})

    def frame(table, columns):
        return None if table is None else pd.DataFrame({k: table[k] for k in columns})

    return TeamResult(
        summary=pd.DataFrame(teams),
        robots=pd.DataFrame(members),
        switches=pd.DataFrame({k: switches[k] for k in SWITCH_COLUMNS}),
        trajectory=frame(trajectory, TRAJECTORY_COLUMNS),
        team_trajectory=frame(team_trajectory, TEAM_TRAJECTORY_COLUMNS),
    )
