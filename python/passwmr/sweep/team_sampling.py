"""Which team of a team sweep gets which values: a function of (seed, team id) only, so the dataset
does not depend on the chunk size, the thread count or interruptions (the core runs every team alone):

- size, spread and [params] form the single-robot design (sampling.Design and sampling.columns on
  a Spec whose params they are), [initial] its per-replicate part;
- robot k of a team draws its start and its [robots] values from `counter_uniforms` with the
  counter (draw * replicates + replicate, k, column): every grid point and arm of one draw and
  replicate starts from the same robots, whatever its size. A team of 4 is the first 4 robots of
  the team of 8 beside it, and a larger spread the same team scaled (common random numbers:
  comparisons across sizes, spreads, graphs and supervisors are paired).
"""

from __future__ import annotations

import numpy as np

from . import sampling
from .distributions import Fixed
from .team_spec import INITIAL, MAX_SIZE, PARAMS, ROBOT_KEYS, TeamSpec

_ROBOT_STREAM = 5  # sampling.py uses streams 1-4
_LANES = ("radius", "angle", *ROBOT_KEYS)  # one counter lane per drawn quantity of a robot
_BLOCK = 1 << 14  # teams per call when validating


def ids(spec: TeamSpec, start: int, stop: int) -> sampling.Ids:
    """The design coordinates of teams start..stop-1 (the `robot` field holds the team id)."""
    if not 0 <= start <= stop <= spec.n_teams:
        raise IndexError(f"teams {start}..{stop}: the sweep has {spec.n_teams}")
    return ids_of(spec, np.arange(start, stop, dtype=np.int64))


def ids_of(spec: TeamSpec, team: np.ndarray) -> sampling.Ids:
    """The design coordinates of the teams `team` (any ids, e.g. a random sample of the sweep)."""
    team = np.asarray(team, dtype=np.int64)
    arm, rest = team % len(spec.arms), team // len(spec.arms)
    replicate, sample = rest % spec.replicates, rest // spec.replicates
    return sampling.Ids(
        robot=team, sample=sample, draw=sample // spec.n_grid, grid_point=sample % spec.n_grid,
        replicate=replicate, arm=arm,
    )  # fmt: skip


def teams(
    spec: TeamSpec, start: int, stop: int, design: sampling.Design | None = None
) -> tuple[sampling.Ids, dict[str, np.ndarray]]:
    """The ids and team-level columns (size, spread, [params], [initial]) of teams start..stop-1."""
    return teams_of(spec, ids(spec, start, stop), design)


def teams_of(
    spec: TeamSpec, where: sampling.Ids, design: sampling.Design | None = None
) -> tuple[sampling.Ids, dict[str, np.ndarray]]:
    """`where` and the team-level columns of its teams."""
    return where, sampling.columns(spec.design, where, design or sampling.Design(spec.design))


def members(spec: TeamSpec, where: sampling.Ids, cols: dict, mask=slice(None)) -> dict[str, np.ndarray]:
    """The long-format input of `simulate_team` for the teams `where[mask]`: one row per robot."""
    team, n = where.robot[mask], cols["size"][mask].astype(np.int64)
    of = np.repeat(np.arange(team.size), n)
    k = np.arange(of.size) - np.repeat(np.cumsum(n) - n, n)
    slot = (where.draw[mask] * spec.replicates + where.replicate[mask])[of].astype(np.uint64)
    slot = slot * np.uint64(MAX_SIZE) + k.astype(np.uint64)
    lanes = np.uint64(len(_LANES)) * slot[:, None] + np.arange(len(_LANES), dtype=np.uint64)
    u = sampling.counter_uniforms(spec.seed, _ROBOT_STREAM, lanes)
    radius = cols["spread"][mask][of] * np.sqrt(u[:, 0])  # uniform in the disc
    angle = 2.0 * np.pi * u[:, 1]
    out = {"team": team[of], "robot": k, "x0": radius * np.cos(angle), "y0": radius * np.sin(angle)}
    for key, entry in spec.robots.items():
        if isinstance(entry, Fixed):
            out[key] = np.full(of.size, entry.value)
        else:
            out[key] = entry.ppf(u[:, _LANES.index(key)])
    for key in (*PARAMS, *INITIAL):
        if key in cols:
            out[key] = cols[key][mask][of]
    return {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in out.items()}


def sizes(spec: TeamSpec) -> np.ndarray:
    """The size of every team of the sweep, by team id."""
    design = sampling.Design(spec.design)
    parts = [
        teams(spec, a, min(a + _BLOCK, spec.n_teams), design)[1]["size"]
        for a in range(0, spec.n_teams, _BLOCK)
    ]
    return np.concatenate(parts).astype(np.int64)
