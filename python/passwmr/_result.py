"""The outcome of a batch run: a summary per robot, a switch log, and optional trajectories."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from . import _display
from ._frame import frame

SUMMARY_OUTPUTS = (
    "x", "y", "theta", "v", "w", "sigma", "phi", "kappa_v", "n_switch", "n_switch_inside",
    "t_last_switch", "t_enter", "c_m", "kappa_max", "phi_decreasing", "premise_all", "ratio_min",
    "effort", "energy_drift", "t_inaccurate", "margin_phi_decreasing", "margin_at_most_one_inside",
    "margin_premise", "margin_entered", "margin_ratio", "theta_ref", "n_stop", "t_stop", "status",
)  # fmt: skip
SWITCH_COLUMNS = (
    "robot", "i", "k", "t", "sigma", "x", "y", "phi", "kappa_v", "dist", "ratio", "premise",
)  # fmt: skip
TRAJECTORY_COLUMNS = (
    "robot", "k", "t", "x", "y", "theta", "v", "w", "sigma", "phi", "kappa_v", "theta_ref",
)  # fmt: skip


def turning(trajectory: pd.DataFrame) -> bool:
    """Whether the spring reference turned (the rotating supervisor) rather than switched: it took
    more values than the two angles theta_1 and theta_2."""
    return bool(trajectory["theta_ref"].nunique() > 2)


@dataclass(frozen=True)
class Result:
    """What `simulate` reports (the data dictionary and "Semantics" define every column).

    - `summary`: one row per robot, in input order: the inputs, then SUMMARY_OUTPUTS (the final
      state, n_switch, t_enter [s], c_m and kappa_max as used, the claims, effort, status).
    - `switches`: the first `log_switches` switches of each robot (SWITCH_COLUMNS).
    - `trajectory`: with `record_every = N`, the states at t_0 and every N-th step
      (TRAJECTORY_COLUMNS); None otherwise.

    In a notebook a Result shows a card (counts, status, claims at a glance); `passwmr.plot` draws
    a robot's path and time series, and quantile bands over the robots.
    """

    summary: pd.DataFrame
    switches: pd.DataFrame
    trajectory: pd.DataFrame | None = None

    def __repr__(self) -> str:
        return _display.text(self, "Result", "robots")

    def _repr_html_(self) -> str:
        return _display.card(self, "Result", "robots")


def build(inputs: dict, outputs: dict, switches: dict, trajectory: dict | None, *,
          handed_over: bool = False) -> Result:  # fmt: skip
    """Assemble a Result from column dictionaries (input columns, then outputs; c_m as used).

    An input column of one value (a compact default) is spread over the robots here. The inputs
    are copied; the output arrays are too, unless `handed_over` (fresh arrays no one else holds).
    """
    n = len(outputs["status"])
    summary = {k: v for k, v in inputs.items() if k != "c_m"}
    summary.update({k: outputs[k] for k in SUMMARY_OUTPUTS})
    keep = frozenset(SUMMARY_OUTPUTS + SWITCH_COLUMNS + TRAJECTORY_COLUMNS) if handed_over else frozenset()

    def table(columns: dict, names: tuple[str, ...]) -> pd.DataFrame:
        return frame({k: columns[k] for k in names}, len(columns[names[0]]), keep)

    return Result(
        summary=frame(summary, n, keep),
        switches=table(switches, SWITCH_COLUMNS),
        trajectory=None if trajectory is None else table(trajectory, TRAJECTORY_COLUMNS),
    )
