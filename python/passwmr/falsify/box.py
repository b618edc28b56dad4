"""The search box of a falsification: the sampled columns of a sweep spec as a unit cube.

Each dimension is one column that the spec draws or puts on a grid; a point u in [0, 1]^d maps to
a robot through the spec's own distributions (the inverse CDF, so uniform and loguniform bounds are
the box's faces, and a uniformly drawn u is exactly the spec's random sampling). Fixed columns stay
fixed; a normal distribution is searched over mean +- 4 std; a choice or a grid axis maps u to one
of its values. Columns that are expressions of others, and the polar start (radius, bearing), are
computed as the sweep computes them (python/passwmr/sweep/sampling.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from .._robots import DEFAULTS
from ..errors import InvalidInputError
from ..sweep.distributions import Distribution, Fixed, Grid
from ..sweep.spec import POSITION, Arm, Derived, Spec

_NORMAL_REACH = 4.0  # a normal column is searched within mean +- 4 std


@dataclass(frozen=True)
class Box:
    spec: Spec
    arm: Arm
    names: tuple[str, ...]  # the searched columns, in the order of the unit point's coordinates

    @property
    def dim(self) -> int:
        return len(self.names)

    def entry(self, name: str):
        return self.spec.params.get(name) or self.spec.initial[name]

    def columns(self, u: np.ndarray, first: int) -> dict[str, np.ndarray]:
        """The simulate() columns of the robots at unit points u (n x dim); robot j's noise
        stream is its simulation index first + j unless the spec sets noise_seed."""
        u = np.atleast_2d(np.asarray(u, dtype=np.float64))
        n = len(u)
        out: dict[str, np.ndarray] = {}
        for table in (self.spec.params, self.spec.initial):
            for key, entry in table.items():
                if isinstance(entry, Fixed):
                    out[key] = np.full(n, entry.value)
                elif not isinstance(entry, Derived):
                    out[key] = _value(entry, u[:, self.names.index(key)])
        if "noise_seed" not in self.spec.params:
            out["noise_seed"] = np.arange(first, first + n, dtype=np.float64)
        if POSITION[0] in out:
            x_d = out.get("x_d", np.full(n, DEFAULTS["x_d"]))
            y_d = out.get("y_d", np.full(n, DEFAULTS["y_d"]))
            out["x0"] = x_d + out["radius"] * np.cos(out["bearing"])
            out["y0"] = y_d + out["radius"] * np.sin(out["bearing"])
        for key, entry in self.spec.params.items():
            if isinstance(entry, Derived):
                out[key] = np.broadcast_to(entry.evaluate(out), (n,)).copy()
        return out

    def inside(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """Which robots' searched columns (those given) lie in the box (for shrunk points, which move)."""
        n = len(next(iter(values.values())))
        ok = np.ones(n, dtype=bool)
        for name in (k for k in self.names if k in values):
            low, high = _range(self.entry(name))
            ok &= (values[name] >= low) & (values[name] <= high)
        return ok

    def settings(self) -> dict:
        arms = self.spec.arm_settings
        return self.spec.settings(arms.index(self.arm))


def _value(entry, u: np.ndarray) -> np.ndarray:
    if isinstance(entry, Grid):
        index = np.minimum((u * len(entry.values)).astype(np.int64), len(entry.values) - 1)
        return np.asarray(entry.values, dtype=np.float64)[index]
    if entry.dist == "normal":
        lo, hi = ndtr(-_NORMAL_REACH), ndtr(_NORMAL_REACH)
        return entry.ppf(lo + np.clip(u, 0.0, 1.0) * (hi - lo))
    return entry.ppf(np.clip(u, 0.0, 1.0))


def _range(entry) -> tuple[float, float]:
    if isinstance(entry, Grid):
        return min(entry.values), max(entry.values)
    if entry.dist == "choice":
        return min(entry.values), max(entry.values)
    if entry.dist == "normal":
        return entry.a - _NORMAL_REACH * entry.b, entry.a + _NORMAL_REACH * entry.b
    return entry.a, entry.b


def box(spec: Spec, supervisor: str | None = None, decouple: bool | None = None) -> Box:
    """The box of `spec` for one arm: the spec's, or the one `supervisor` and `decouple` pick."""
    arms = [a for a in spec.arm_settings if a.controller == "switching"]
    if not arms:
        raise InvalidInputError(
            "sweep.controller: falsify tests Theorem 1, which is about the switching law; the spec runs"
            " only the polar baseline"
        )
    if supervisor is not None:
        arms = [a for a in arms if a.supervisor == supervisor]
        if not arms:
            raise InvalidInputError(
                f"supervisor = {supervisor!r}: not an arm of the spec (sweep.supervisor ="
                f" {list(spec.supervisors)})"
            )
    if decouple is not None:
        arms = [a for a in arms if a.decouple == decouple]
        if not arms:
            raise InvalidInputError(f"decouple = {decouple}: not an arm of the spec")
    if len(arms) > 1:
        listed = ", ".join(f"{a.supervisor}/decouple {str(a.decouple).lower()}" for a in arms)
        raise InvalidInputError(
            f"sweep.supervisor: the spec runs {len(arms)} arms ({listed}); falsify searches one: pass"
            " --supervisor (and --decouple)"
        )
    names = tuple(
        k
        for table in (spec.params, spec.initial)
        for k, e in table.items()
        if isinstance(e, (Distribution, Grid))
    )
    if not names:
        raise InvalidInputError("spec: nothing to search; give at least one column a dist or a grid")
    return Box(spec, arms[0], names)
