"""Ready-made team batches. `fig6()` is the paper's Fig. 6: four robots coordinated by (16) and
the centralized supervisor, run by `p.run()` (that is, `simulate_team(p.robots, **p.settings)`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import pandas as pd

from ._columns import TEAM_DEFAULTS

if TYPE_CHECKING:
    from ._result import TeamResult

__all__ = ["TeamPreset", "fig6"]


@dataclass(frozen=True)
class TeamPreset:
    """A named input: the long `robots` table and the keyword settings of `simulate_team`."""

    name: str
    description: str
    robots: pd.DataFrame
    settings: dict = field(default_factory=dict)

    def run(self, *, reference: bool = False, **overrides: Any) -> TeamResult:
        """Simulate the team (settings updated by `overrides`, e.g. t_end=10.0); a TeamResult.

        reference=True uses passwmr.team.reference.simulate_team (pure numpy) instead of the core.
        """
        if reference:
            from .reference import simulate_team
        else:
            from ._simulate import simulate_team
        return simulate_team(self.robots, **{**self.settings, **overrides})


def fig6() -> TeamPreset:
    """Four robots with different plants (m, inertia, d) and headings, spread over a 4.5 m square.

    The switching angles are the paper's first simulation (theta1 = 0, theta2 = pi/2), so T_1 and
    T_2 are orthogonal in every block of p_e: each inter-switching move settles the robots' x (or
    y) coordinates to a common value. The supervisor is Theorem 1's in p_e space with the team
    bound on c_m; the chain potential; a heading loop stiffer than the position loop (k_w = 4,
    b_w = 3) so that the heading settles before the team slows down near T_sigma.
    Outcome (asserted in tests/test_team.py): six switches, the sixth (inside the level set, at
    t = 23.7 s) turning sigma back to 1; the level set phi_bar_v <= delta_o^2 entered at t = 23.0 s
    and not left; at t = 40 s, ||p_e|| = 0.0091 (the level set is ||p_e|| <= sqrt(2/k_v) delta_o
    = 0.1), the robots within 0.01 m of one point, ||theta_e|| < 1e-10, every heading at theta1.
    """
    team_level = {**TEAM_DEFAULTS, "b": 2.0, "b_w": 3.0, "k_w": 4.0, "k_v": 2.0, "k_theta": 1.0,
                  "theta1": 0.0, "theta2": math.pi / 2, "delta_o": 0.1, "delta_m": 0.01}  # fmt: skip
    robots = pd.DataFrame(
        {
            "team": 0,
            "robot": [0, 1, 2, 3],
            "x0": [-2.0, 1.8, 2.3, -1.2],
            "y0": [1.5, 2.2, -1.6, -2.4],
            "theta0": [0.3, -1.0, 2.0, 0.8],
            "v0": 0.0,
            "w0": 0.0,
            "m": [1.0, 1.2, 0.8, 1.1],
            "inertia": [1.0, 0.9, 1.1, 1.0],
            "d": [0.1, 0.2, 0.0, 0.15],
            **team_level,
        }
    )
    settings = {"graph": "chain", "dt": 1e-3, "t_end": 40.0, "supervisor": "theorem", "record_every": 20}
    description = "Fig. 6: four robots coordinated to a common point and heading"
    return TeamPreset("fig6", description, robots, settings)
