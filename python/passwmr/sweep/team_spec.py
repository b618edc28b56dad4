"""The spec of a sweep of teams (Sec. V, docs/team.md): team size, graph, gains and initial spread.


A team spec is a sweep spec with a [team] table:

    [sweep]    as for single robots: name, description, samples, replicates, method, seed,
               supervisor, decouple, dt, t_end, log_switches
    [team]     size         robots per team: an integer >= 2, a grid of them, or dist = "choice"
               spread       each robot starts uniformly in the disc of this radius about the team
                            centre (the origin: the potentials see only differences); a number, a
                            grid or a distribution, > 0
               graph        "chain" or "complete", or a list of both: arms, like sweep.supervisor
               t_end_power  a team of n robots runs for sweep.t_end * (n/2)^t_end_power (default 0;
                            the chain's slowest consensus mode decays like 1/n^2, docs/team.md)
    [params]   team-level columns (b b_w k_w k_v k_theta theta1 theta2 delta_o delta_m tau_d c_m):
               a number, a distribution or a grid, per parameter set, as for single robots
    [robots]   per-robot columns (theta0, required; v0 w0 m inertia d): a number or a distribution,
               drawn for every robot
    [initial]  sigma0: a number or a distribution, drawn per replicate

Teams are numbered as robots are (sampling.py), with arms = graph x supervisor x decouple:

    team = (sample * replicates + replicate) * n_arms + arm,   sample = draw * n_grid + grid_point

team_sampling.py says which team gets which values; team.py runs them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..team._columns import TEAM_LEVEL
from .distributions import Distribution, Entry, Fixed, Grid, parse_entry
from .spec import Spec, dumps, is_team_spec, read_file, tomllib
from .spec import _refuse_unknown as refuse_unknown
from .spec import parse as parse_sweep

__all__ = ["TeamSpec", "arm_name", "describe", "is_team_spec", "parse", "parse_file"]

TABLES = ("sweep", "team", "params", "robots", "initial", "bounds", "run")
# The keys of [sweep] and [bounds] a team sweep reads (the single-robot parser checks their values);
# any other key, e.g. a single robot's controller, is refused rather than ignored.
SWEEP_KEYS = (
    "name", "description", "samples", "replicates", "method", "seed", "supervisor", "decouple", "dt",
    "t_end", "log_switches",
)  # fmt: skip
BOUNDS_KEYS = ("factor", "theta_tol")
TEAM_KEYS = ("size", "spread", "graph", "t_end_power")
GRAPHS = ("chain", "complete")
PARAMS = tuple(c for c in TEAM_LEVEL if c != "sigma0")
ROBOT_KEYS = ("theta0", "v0", "w0", "m", "inertia", "d")
INITIAL = ("sigma0",)
MAX_SIZE = 1 << 16  # robots per team the counters leave room for
ID_COLUMNS = ("team", "sample", "draw", "grid_point", "replicate", "arm", "graph", "supervisor", "decouple")
INPUT_COLUMNS = ("n", "spread", "t_end", "p_e_norm0", "phi_v0", "cm_bound")
CLAIM_COLUMNS = ("theta_err_max", "decoupled", "hypothesis_ok", "entered", "at_most_one_inside", "settled")

_BASE = {"initial": {"x0": 0.0, "y0": 0.0, "theta0": 0.0}}  # what spec.parse needs besides [sweep]


@dataclass(frozen=True)
class TeamSpec:
    """A validated team sweep. `design` is the single-robot Spec of the team-level design: [sweep]
    and [bounds] as parsed for single robots, params = size, spread and [params], initial = [initial]."""

    design: Spec
    graphs: tuple[str, ...]
    t_end_power: float
    robots: dict[str, Entry]
    size: Entry = field(init=False)
    spread: Entry = field(init=False)
    params: dict[str, Entry] = field(init=False)

    def __post_init__(self):
        p = self.design.params
        object.__setattr__(self, "size", p["size"])
        object.__setattr__(self, "spread", p["spread"])
        object.__setattr__(self, "params", {k: e for k, e in p.items() if k not in ("size", "spread")})

    name = property(lambda self: self.design.name)
    description = property(lambda self: self.design.description)
    samples = property(lambda self: self.design.samples)
    replicates = property(lambda self: self.design.replicates)
    method = property(lambda self: self.design.method)
    seed = property(lambda self: self.design.seed)
    supervisors = property(lambda self: self.design.supervisors)
    decouples = property(lambda self: self.design.decouples)
    dt = property(lambda self: self.design.dt)
    t_end = property(lambda self: self.design.t_end)
    log_switches = property(lambda self: self.design.log_switches)
    factor = property(lambda self: self.design.factor)
    theta_tol = property(lambda self: self.design.theta_tol)
    initial = property(lambda self: self.design.initial)
    n_grid = property(lambda self: self.design.n_grid)
    n_sets = property(lambda self: self.design.n_sets)

    @property
    def arms(self) -> list[tuple[str, str, bool]]:
        """(graph, supervisor, decouple) triples run on the same teams, in the order listed."""
        return [(g, s, d) for g in self.graphs for s in self.supervisors for d in self.decouples]

    @property
    def n_teams(self) -> int:
        return self.n_sets * self.replicates * len(self.arms)

    @property
    def sizes(self) -> tuple[int, ...]:
        """Every team size the spec can give, ascending."""
        entry = self.size
        values = (entry.value,) if isinstance(entry, Fixed) else entry.values
        return tuple(sorted({int(v) for v in values}))

    def t_end_of(self, n):
        """The run time of a team of n robots: sweep.t_end * (n/2)^t_end_power."""
        return self.t_end * (np.asarray(n, dtype=np.float64) / 2.0) ** self.t_end_power

    def notes(self) -> list[str]:
        return self.design.notes()

    def canonical(self) -> dict:
        base = self.design.canonical()
        team = {
            "size": _integers(self.size.canonical()), "spread": self.spread.canonical(),
            "graph": list(self.graphs), "t_end_power": self.t_end_power,
        }  # fmt: skip
        return {
            "sweep": {k: v for k, v in base["sweep"].items() if k in SWEEP_KEYS},
            "team": team,
            "params": {k: e.canonical() for k, e in self.params.items()},
            "robots": {k: e.canonical() for k, e in self.robots.items()},
            "initial": base["initial"],
            "bounds": {k: v for k, v in base["bounds"].items() if k in BOUNDS_KEYS},
        }

    def to_toml(self, run: dict | None = None) -> str:
        data = self.canonical()
        if run:
            data["run"] = run
        return dumps(data)


def _integers(value):
    """Team sizes as TOML integers (the entries hold floats) in the canonical spec."""
    if isinstance(value, float):
        return int(value)
    if isinstance(value, list):
        return [_integers(v) for v in value]
    if isinstance(value, dict):
        return {k: _integers(v) if k in ("grid", "values") else v for k, v in value.items()}
    return value


def parse_file(path: str | Path) -> TeamSpec:
    """Read and validate a team spec file; `sweep.name` defaults to the file's stem."""
    text, name = read_file(path)
    return parse(text, default_name=name)


def parse(text: str | dict, *, default_name: str = "sweep") -> TeamSpec:
    """Validate TOML text (or parsed data) into a TeamSpec; every message names the spec key."""
    try:
        data = text if isinstance(text, dict) else tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"spec: not valid TOML ({exc})") from None
    for table, value in data.items():
        if table not in TABLES:
            raise InvalidInputError(
                f"{table}: unknown table; a team spec's tables are {', '.join(TABLES[:-1])}"
            )
        if not isinstance(value, dict):
            raise InvalidInputError(f"{table}: expected a table [{table}]")
    if "team" not in data:
        raise InvalidInputError("team: missing table [team]; without it the spec is one of single robots")
    if "sweep" not in data:
        raise InvalidInputError("sweep: missing table [sweep]")
    refuse_unknown("sweep", data["sweep"], SWEEP_KEYS)
    refuse_unknown("bounds", data.get("bounds", {}), BOUNDS_KEYS)
    if "rotating" in _listed("sweep.supervisor", data["sweep"].get("supervisor", "theorem")):
        raise InvalidInputError(
            'sweep.supervisor = "rotating": a team\'s supervisor switches; expected "theorem" or "dwell"'
        )
    # [sweep] and [bounds] are checked by the single-robot parser, so their rules live in one place
    base = parse_sweep(
        {"sweep": data["sweep"], "bounds": data.get("bounds", {}), **_BASE}, default_name=default_name
    )

    team = data["team"]
    refuse_unknown("team", team, TEAM_KEYS)
    for key in ("size", "spread"):
        if key not in team:
            raise InvalidInputError(f"team.{key}: missing; give a number, a grid or a distribution")
    size = _size(parse_entry("team.size", team["size"]))
    spread = _spread(parse_entry("team.spread", team["spread"]))
    graphs = tuple(_graph(g) for g in _listed("team.graph", team.get("graph", "chain")))
    power = team.get("t_end_power", 0.0)
    if isinstance(power, bool) or not isinstance(power, (int, float)) or not 0 <= power < math.inf:
        raise InvalidInputError(f"team.t_end_power = {power!r}: expected a number >= 0")

    params = _entries("params", data.get("params", {}), PARAMS)
    robots = _entries("robots", data.get("robots", {}), ROBOT_KEYS)
    initial = _entries("initial", data.get("initial", {}), INITIAL)
    for table, entries in (("robots", robots), ("initial", initial)):
        for key, entry in entries.items():
            if isinstance(entry, Grid):
                raise InvalidInputError(
                    f"{table}.{key}: a grid axis belongs in [params] or [team]; {table} values are drawn"
                )
    if "theta0" not in robots:
        raise InvalidInputError("robots.theta0: missing; give the robots' initial heading (a number or dist)")
    design_params = {"size": size, "spread": spread, **params}
    if base.method == "grid":
        for key, entry in design_params.items():
            if isinstance(entry, Distribution):
                where = "team" if key in ("size", "spread") else "params"
                raise InvalidInputError(
                    f'{where}.{key}: method = "grid" takes numbers and grid axes only,'
                    f' not dist = "{entry.dist}"'
                )
    design = replace(base, params=design_params, initial=initial, heatmap=None)
    return TeamSpec(design, graphs, float(power), robots)


def _entries(table: str, data: dict, allowed: tuple[str, ...]) -> dict[str, Entry]:
    homes = {
        **{k: "params" for k in PARAMS}, **{k: "robots" for k in ROBOT_KEYS},
        **{k: "initial" for k in INITIAL}, **{k: "team" for k in TEAM_KEYS},
        "x0": "team.spread", "y0": "team.spread",
    }  # fmt: skip
    for key in data:
        if key not in allowed:
            home = homes.get(key)
            hint = (
                f"the positions are drawn about the team centre with {home}"
                if home == "team.spread"
                else f"put it in [{home}]"
                if home
                else f"[{table}] takes {', '.join(allowed)}"
            )
            raise InvalidInputError(f"{table}.{key}: unknown column; {hint}")
    return {key: parse_entry(f"{table}.{key}", data[key]) for key in allowed if key in data}


def _size(entry: Entry) -> Entry:
    if isinstance(entry, Distribution) and entry.dist != "choice":
        raise InvalidInputError(
            f'team.size: dist = "{entry.dist}" draws non-integer sizes; use dist = "choice" or a grid'
        )
    values = (entry.value,) if isinstance(entry, Fixed) else entry.values
    for v in values:
        if not (math.isfinite(v) and v == int(v) and 2 <= v <= MAX_SIZE):
            raise InvalidInputError(f"team.size = {v:g}: a team size must be an integer from 2 to {MAX_SIZE}")
    return entry


def _spread(entry: Entry) -> Entry:
    if isinstance(entry, Distribution):
        if entry.dist == "normal":
            raise InvalidInputError(
                'team.spread: dist = "normal" can draw a spread <= 0; use uniform or loguniform'
            )
        values = entry.values if entry.dist == "choice" else (entry.a,)
    else:
        values = (entry.value,) if isinstance(entry, Fixed) else entry.values
    for v in values:
        if not (math.isfinite(v) and v > 0):
            raise InvalidInputError(
                f"team.spread = {v:g}: the radius of the initial disc must be finite and > 0"
            )
    return entry


def _listed(key: str, value) -> list:
    values = value if isinstance(value, list) else [value]
    if not values:
        raise InvalidInputError(f"{key} = []: give at least one")
    if len(set(map(str, values))) != len(values):
        raise InvalidInputError(f"{key} = {values!r}: listed twice")
    return values


def _graph(value) -> str:
    if value not in GRAPHS:
        raise InvalidInputError(f"team.graph = {value!r}: expected one of {', '.join(GRAPHS)}")
    return value


def arm_name(spec: TeamSpec, arm: int) -> str:
    """A short label of one arm that tells it from the others of this sweep."""
    graph, supervisor, decouple = spec.arms[arm]
    parts = [graph] + ([supervisor] if len(spec.supervisors) > 1 else [])
    parts += [f"decouple {str(decouple).lower()}"] if len(spec.decouples) > 1 else []
    return ", ".join(parts)


def describe(spec: TeamSpec, n_robots: int | None = None) -> str:
    """One line: how the teams of the sweep are made up."""
    parts = [f"{spec.samples} draws ({spec.method})" if spec.method != "grid" else "a grid"]
    axes = [(k, e) for k, e in spec.design.params.items() if isinstance(e, Grid)]
    if axes:
        parts.append(" x ".join(f"{len(g.values)} {k}" for k, g in axes))
    parts.append(f"{spec.replicates} replicates")
    if len(spec.arms) > 1:
        parts.append(f"{len(spec.arms)} arms")
    robots = f" ({n_robots} robots)" if n_robots is not None else ""
    return f"{spec.n_teams} teams{robots} = " + " x ".join(parts) + f" ({spec.n_sets} parameter sets)"
