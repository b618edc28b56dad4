"""Teams of wheeled mobile robots (Sec. V of the paper): coordination, (p_e, theta_e) -> 0, under
the control (16) with a centralized switching supervisor; many teams in parallel through the Rust
core. See docs/team.md."""

from __future__ import annotations

from ._columns import COLUMNS, DEFAULTS, REQUIRED, ROBOT_COLUMNS, TEAM_DEFAULTS, TEAM_LEVEL
from ._result import TeamResult
from ._simulate import simulate_team

__all__ = [
    "COLUMNS",
    "DEFAULTS",
    "REQUIRED",
    "ROBOT_COLUMNS",
    "TEAM_DEFAULTS",
    "TEAM_LEVEL",
    "TeamResult",
    "simulate_team",
]
