"""passwmr: massive Monte Carlo simulation of D. J. Lee's passivity-based switching control
for the posture stabilization of a wheeled mobile robot, with a Rust core."""

from __future__ import annotations

import os

from . import _core
from ._bounds import cm_bound
from ._result import Result
from ._robots import COLUMNS, DEFAULTS, REQUIRED
from ._simulate import simulate
from ._world import SphereWorld
from .errors import InvalidInputError, PasswmrError
from .sweep import load
from .team import TeamResult, simulate_team

__version__ = _core.__version__

# rayon's global pool does not survive fork(); a forked child builds its own pool.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_core._after_fork)

__all__ = [
    "COLUMNS",
    "DEFAULTS",
    "REQUIRED",
    "InvalidInputError",
    "PasswmrError",
    "Result",
    "SphereWorld",
    "TeamResult",
    "__version__",
    "cm_bound",
    "load",
    "simulate",
    "simulate_team",
]
