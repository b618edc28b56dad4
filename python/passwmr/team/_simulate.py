"""`simulate_team`: many teams of robots through the Rust core."""

from __future__ import annotations

import numpy as np

from .._core import simulate_team as _core_simulate_team
from .._simulate import _STATE_BYTES, _SUMMARY_BYTES, check_output, core_errors, settings
from ._columns import to_team_columns
from ._result import TeamResult, build


def simulate_team(
    robots,
    *,
    graph: str = "chain",
    dt: float = 1e-3,
    t_end: float = 30.0,
    supervisor: str = "theorem",
    decouple: bool = True,
    log_switches: int = 64,
    record_every: int | None = None,
    threads: int | None = None,
) -> TeamResult:
    """Integrate every team of `robots` under the coordination control (16) and a centralized
    supervisor, teams in parallel, the interpreter released.

    `robots` is a long table (a DataFrame, or a mapping of column to a scalar or a 1-D array,
    scalars broadcast) with one row per robot: `team` (integer id), `robot` (0..n-1, the place in
    the chain; default: input order within the team), the per-robot columns x0, y0, theta0, v0,
    w0, m, inertia, d, and the team-level columns of `passwmr.team.TEAM_DEFAULTS`, which must hold
    one value per team. A team needs n >= 2 robots.

    `graph` is "chain" (springs between consecutive robots) or "complete" (every pair), for both
    phi_bar_v and phi_bar_w. `supervisor` is "theorem" (conditions 1)-3) in p_e space plus the
    dwell tau_d) or "dwell" (condition 3) and the dwell). `threads=None` uses every core; the
    results do not depend on it. docs/team.md defines every output column; the arguments are
    checked as `passwmr.simulate` checks them (docs/semantics.md, "Limits of a run").
    """
    args = settings(dt, t_end, decouple, log_switches, record_every, threads)
    columns = to_team_columns(robots)
    rows = len(columns["team"])
    teams = int(np.unique(columns["team"]).size)
    check_output(
        teams, args["n_steps"], args["log_switches"], args["record_every"], np.min(columns["tau_d"]),
        args["dt"], summary=_SUMMARY_BYTES + rows / teams * _STATE_BYTES, states=rows,
    )  # fmt: skip
    with core_errors():
        summary, members, switches, trajectory, team_trajectory = _core_simulate_team(
            columns, str(graph), args["dt"], args["t_end"], str(supervisor), args["decouple"],
            args["log_switches"], args["record_every"], args["threads"],
        )  # fmt: skip
    return build(columns, summary, members, switches, trajectory, team_trajectory)
