"""The design of a sweep: which robot gets which parameters and initial conditions.

Robots are numbered so that neighbours differ first in the arm, then the replicate:

    robot = (sample * replicates + replicate) * n_arms + arm,   sample = draw * n_grid + grid_point

A robot's values depend only on the spec and its number, never on the chunk it runs in or the
thread count, so a sweep can be cut into chunks anywhere and resumed:

- The sampled part of [params] maps unit numbers u in (0, 1) through each distribution's inverse
  CDF. "random" takes u from a counter-based generator (SplitMix64's output function applied to
  seed-keyed counters), so u for draw i is computed directly from (seed, i). "sobol" takes the
  scrambled Sobol' sequence of scipy.stats.qmc and jumps to draw i with `fast_forward`, which is
  exact. "lhs" builds the whole Latin hypercube of `samples` points from the seed (its strata
  depend on their number) once per process and indexes it. "grid" has no sampled part.
- Grid axes form a product with the draws, the last axis varying fastest.
- [initial] entries are drawn per (draw, replicate) from the counter-based generator, so every
  grid point and arm of one draw starts from the same initial conditions (common random numbers:
  the comparisons across a grid axis, a supervisor, decoupling or the controller are paired).
- Sensor noise: unless [params] sets noise_seed, every robot gets noise_seed = its robot number,
  so the noise streams of any two robots of a sweep are independent (docs/semantics.md: the core
  hashes the seed with SplitMix64) and a robot's noise is the same in any chunk or rerun. The arms
  of one draw therefore see different noise, which pairing could not keep anyway: the controller
  measures at states that differ once the arms part. A noise_seed set in [params] is used as given
  (e.g. noise_seed = 7: one stream shared by every robot).
- Derived [params] columns (expressions of other columns) are computed last, from the robot's
  drawn values.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from .._robots import DEFAULTS
from .distributions import Distribution, Fixed, Grid
from .spec import POSITION, Derived, Spec

_PARAMS_STREAM, _INITIAL_STREAM, _SOBOL_STREAM, _LHS_STREAM = 1, 2, 3, 4
_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_TINY = 2.0**-53


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's output function (a bijection of uint64 with good avalanche)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def counter_uniforms(seed: int, stream: int, counters: np.ndarray) -> np.ndarray:
    """Uniform numbers in (0, 1), one per counter, each a function of (seed, stream, counter) only."""
    key = _mix(_mix(np.array([seed], dtype=np.uint64)) + np.array([stream], dtype=np.uint64) * _GAMMA)
    z = _mix(key + (np.asarray(counters, dtype=np.uint64) + np.uint64(1)) * _GAMMA)
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) * _TINY


@dataclass
class Ids:
    """The coordinates of robots in the design (int64 arrays of one length)."""

    robot: np.ndarray
    sample: np.ndarray
    draw: np.ndarray
    grid_point: np.ndarray
    replicate: np.ndarray
    arm: np.ndarray


def ids(spec: Spec, start: int, stop: int) -> Ids:
    robot = np.arange(start, stop, dtype=np.int64)
    n_arms = len(spec.arms)
    arm, rest = robot % n_arms, robot // n_arms
    replicate, sample = rest % spec.replicates, rest // spec.replicates
    return Ids(robot, sample, sample // spec.n_grid, sample % spec.n_grid, replicate, arm)


class Design:
    """The unit-cube points of the sampled part of [params], one row per draw."""

    def __init__(self, spec: Spec):
        self.spec = spec
        self.d = len(spec.sampled)
        self._lhs: np.ndarray | None = None

    def unit(self, draws: np.ndarray) -> np.ndarray:
        spec, n = self.spec, len(draws)
        if self.d == 0 or n == 0:
            return np.empty((n, self.d))
        if spec.method == "random":
            counters = draws[:, None].astype(np.uint64) * np.uint64(self.d) + np.arange(
                self.d, dtype=np.uint64
            )
            return counter_uniforms(spec.seed, _PARAMS_STREAM, counters)
        if spec.method == "sobol":
            lo, hi = int(draws.min()), int(draws.max())
            engine = qmc.Sobol(self.d, scramble=True, rng=np.random.default_rng([spec.seed, _SOBOL_STREAM]))
            if lo:
                engine.fast_forward(lo)
            with warnings.catch_warnings():
                # the balance warning concerns the whole design (Spec.notes), not a chunk of it
                warnings.filterwarnings("ignore", message="The balance properties", category=UserWarning)
                points = engine.random(hi - lo + 1)
            return np.clip(points[draws - lo], _TINY, 1 - _TINY)
        if self._lhs is None:
            engine = qmc.LatinHypercube(self.d, rng=np.random.default_rng([spec.seed, _LHS_STREAM]))
            self._lhs = np.clip(engine.random(spec.samples), _TINY, 1 - _TINY)
        return self._lhs[draws]


def columns(spec: Spec, where: Ids, design: Design) -> dict[str, np.ndarray]:
    """Every column of [params] and [initial] for the robots `where`, as float64 arrays.

    Polar positions are kept (radius, bearing) and also turned into x0, y0 about (x_d, y_d).
    """
    n = len(where.robot)
    out: dict[str, np.ndarray] = {}
    unit = design.unit(where.draw)
    j = 0
    grid_shape = tuple(len(g.values) for _, g in spec.grid_axes)
    grid_index = np.unravel_index(where.grid_point, grid_shape) if grid_shape else ()
    axis = 0
    for key, entry in spec.params.items():
        if isinstance(entry, Distribution):
            out[key] = entry.ppf(unit[:, j])
            j += 1
        elif isinstance(entry, Grid):
            out[key] = np.asarray(entry.values, dtype=np.float64)[grid_index[axis]]
            axis += 1
        elif isinstance(entry, Fixed):
            out[key] = np.full(n, entry.value)
    if "noise_seed" not in spec.params:
        out["noise_seed"] = where.robot.astype(np.float64)  # exact: robot ids stay far below 2^53

    drawn = [k for k, e in spec.initial.items() if isinstance(e, Distribution)]
    if drawn:
        base = (where.draw * spec.replicates + where.replicate).astype(np.uint64) * np.uint64(len(drawn))
        u = counter_uniforms(
            spec.seed, _INITIAL_STREAM, base[:, None] + np.arange(len(drawn), dtype=np.uint64)
        )
    for key, entry in spec.initial.items():
        if isinstance(entry, Fixed):
            out[key] = np.full(n, entry.value)
        else:
            out[key] = entry.ppf(u[:, drawn.index(key)])

    if POSITION[0] in out:
        x_d = out.get("x_d", np.full(n, DEFAULTS["x_d"]))
        y_d = out.get("y_d", np.full(n, DEFAULTS["y_d"]))
        out["x0"] = x_d + out["radius"] * np.cos(out["bearing"])
        out["y0"] = y_d + out["radius"] * np.sin(out["bearing"])
    for key, entry in spec.params.items():
        if isinstance(entry, Derived):
            out[key] = np.broadcast_to(entry.evaluate(out), (n,)).copy()
    return out


def robots(
    spec: Spec, start: int, stop: int, design: Design | None = None
) -> tuple[Ids, dict[str, np.ndarray]]:
    """The ids and input columns of robots start..stop-1."""
    if not 0 <= start <= stop <= spec.n_robots:
        raise IndexError(f"robots {start}..{stop}: the sweep has {spec.n_robots}")
    where = ids(spec, start, stop)
    return where, columns(spec, where, design or Design(spec))


def simulate_inputs(
    cols: dict[str, np.ndarray], mask: np.ndarray | slice = slice(None)
) -> dict[str, np.ndarray]:
    """The columns `passwmr.simulate` takes (the polar position dropped), restricted to `mask`."""
    return {k: np.ascontiguousarray(v[mask]) for k, v in cols.items() if k not in POSITION}


def describe(spec: Spec) -> str:
    """One line: how the robots of the sweep are made up."""
    parts = [f"{spec.samples} draws ({spec.method})" if spec.method != "grid" else "a grid"]
    if spec.grid_axes:
        parts.append(" x ".join(f"{len(g.values)} {k}" for k, g in spec.grid_axes))
    parts.append(f"{spec.replicates} replicates")
    if len(spec.arms) > 1:
        parts.append(f"{len(spec.arms)} arms")
    return f"{spec.n_robots} robots = " + " x ".join(parts) + f" ({spec.n_sets} parameter sets)"
