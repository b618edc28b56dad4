"""passwmr: massive Monte Carlo simulation of D. J. Lee's passivity-based switching control
for the posture stabilization of a wheeled mobile robot, with a Rust core.

    passwmr.simulate(robots, ...)        many robots at once: a Result (summary, switches, trajectory)
    passwmr.simulate_team(robots, ...)   many teams (Sec. V): a TeamResult
    passwmr.cm_bound(...)                the bound (15) on c_m
    passwmr.presets.get("fig4")          the paper's simulations; .run() gives their Result
    passwmr.sweep.run(spec, out)         a Monte Carlo sweep into a parquet dataset
    passwmr.load(out)                    a sweep read back (robots, switches, spec)
    passwmr.plot.path / series / quantiles   figures of any Result
    passwmr.falsify(spec, claim=...)     a counterexample search for a claim of Theorem 1

The documentation site (linked from the package metadata) defines every column.
"""

from __future__ import annotations

import importlib
import os

from . import _core, _docs
from ._bounds import cm_bound
from ._result import Result
from ._robots import COLUMNS, DEFAULTS, REQUIRED
from ._simulate import simulate
from ._world import SphereWorld
from .errors import InvalidInputError, PasswmrError
from .sweep import load
from .team import TeamResult, simulate_team

__version__ = _core.__version__

# The full help() of functions whose modules keep a short docstring (see _docs.py).
simulate.__doc__ = _docs.SIMULATE
simulate_team.__doc__ = _docs.SIMULATE_TEAM
cm_bound.__doc__ = _docs.CM_BOUND

# rayon's global pool does not survive fork(); a forked child builds its own pool.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_core._after_fork)

# Submodules loaded on first touch, so that `import passwmr` stays light (matplotlib loads with plot).
_SUBMODULES = ("presets", "rotating", "reference", "plot", "figures", "sweep", "team", "errors", "falsify")


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_SUBMODULES})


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
