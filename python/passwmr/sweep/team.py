"""A sweep of teams (Sec. V, docs/team.md): team size, graph, gains and initial spread, run through
the machinery of single-robot sweeps (the Store's atomic parts, resume, the refusal of a different
spec, `load`, `passwmr summarize`).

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
    [bounds]   factor, theta_tol, as for single robots

Teams are numbered as robots are (sampling.py), with arms = graph x supervisor x decouple:

    team = (sample * replicates + replicate) * n_arms + arm,   sample = draw * n_grid + grid_point

A team's values are a function of (seed, team id) only, so the dataset does not depend on the
chunk size, the thread count or interruptions (the core runs every team alone):

- size, spread and [params] form the single-robot design (sampling.Design and sampling.columns on
  a Spec whose params they are), [initial] its per-replicate part;
- robot k of a team draws its start and its [robots] values from `counter_uniforms` with the
  counter (draw * replicates + replicate, k, column): every grid point and arm of one draw and
  replicate starts from the same robots, whatever its size. A team of 4 is the first 4 robots of
  the team of 8 beside it, and a larger spread the same team scaled (common random numbers:
  comparisons across sizes, spreads, graphs and supervisors are paired).

The dataset is DIR/sweep.toml, DIR/teams/part-A-B.parquet (teams A..B-1: ids, inputs, summary,
claims) and DIR/switches/part-A-B.parquet, written by the single-robot Store (dataset.TeamStore).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .._bounds import cm_bound
from .._simulate import MAX_THREADS, integer
from ..errors import InvalidInputError, compact_numbers, value_text
from ..team import simulate_team
from ..team._columns import TEAM_LEVEL
from . import sampling
from .dataset import Lock, TeamStore, schemas
from .distributions import Distribution, Entry, Fixed, Grid, parse_entry
from .progress import Progress
from .runner import prepare, report_moved
from .spec import Spec, dumps, read_file, tomllib
from .spec import _refuse_unknown as refuse_unknown
from .spec import parse as parse_sweep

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

_ROBOT_STREAM = 5  # sampling.py uses streams 1-4
_LANES = ("radius", "angle", *ROBOT_KEYS)  # one counter lane per drawn quantity of a robot
_BASE = {"initial": {"x0": 0.0, "y0": 0.0, "theta0": 0.0}}  # what spec.parse needs besides [sweep]
_BLOCK = 1 << 14  # teams per call when validating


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


def is_team_spec(text: str | dict) -> bool:
    """Whether TOML text (or parsed data) is a team spec: it has a [team] table."""
    if isinstance(text, dict):
        return "team" in text
    try:
        return "team" in tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return False  # let the parser say what is wrong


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


# --- sampling ---------------------------------------------------------------------------------


def ids(spec: TeamSpec, start: int, stop: int) -> sampling.Ids:
    """The design coordinates of teams start..stop-1 (the `robot` field holds the team id)."""
    if not 0 <= start <= stop <= spec.n_teams:
        raise IndexError(f"teams {start}..{stop}: the sweep has {spec.n_teams}")
    team = np.arange(start, stop, dtype=np.int64)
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
    where = ids(spec, start, stop)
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


# --- a chunk ----------------------------------------------------------------------------------


def simulate_chunk(
    spec: TeamSpec,
    start: int,
    stop: int,
    design: sampling.Design | None = None,
    *,
    threads: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The teams and switches tables of teams start..stop-1: one simulate_team call per arm and run time."""
    where, cols = teams(spec, start, stop, design)
    t_end = spec.t_end_of(cols["size"])
    team_frames, switch_frames = [], []
    for arm, (graph, supervisor, decouple) in enumerate(spec.arms):
        for horizon in np.unique(t_end[where.arm == arm]):
            mask = (where.arm == arm) & (t_end == horizon)
            long = members(spec, where, cols, mask)
            result = simulate_team(
                long, graph=graph, dt=spec.dt, t_end=float(horizon), supervisor=supervisor, decouple=decouple,
                log_switches=spec.log_switches, threads=threads,
            )  # fmt: skip
            head = {
                "team": where.robot[mask], "sample": where.sample[mask], "draw": where.draw[mask],
                "grid_point": where.grid_point[mask], "replicate": where.replicate[mask],
                "arm": where.arm[mask], "graph": graph, "supervisor": supervisor, "decouple": decouple,
            }  # fmt: skip
            team_frames.append(
                _team_frame(spec, head, cols["spread"][mask], horizon, long, result, graph, decouple)
            )
            switch_frames.append(result.switches)
    frame = pd.concat(team_frames, ignore_index=True).sort_values("team", kind="stable", ignore_index=True)
    for column in ("graph", "supervisor"):
        frame[column] = frame[column].astype("str")
    switches = pd.concat(switch_frames, ignore_index=True).sort_values(
        ["team", "i"], kind="stable", ignore_index=True
    )
    return frame, switches


def _team_frame(spec, head, spread, t_end, long, result, graph, decouple) -> pd.DataFrame:
    summary = result.summary
    n = summary["n"].to_numpy()
    if not np.array_equal(summary["team"].to_numpy(), head["team"]):
        raise AssertionError("simulate_team returned the teams in another order")
    first = np.cumsum(n) - n
    dx, dy = np.diff(long["x0"]), np.diff(long["y0"])
    within = np.ones(len(long["x0"]), dtype=bool)
    within[first] = False
    p_e_sq = np.add.reduceat(np.r_[0.0, np.where(within[1:], dx * dx + dy * dy, 0.0)], first)
    k_v = summary["k_v"].to_numpy()
    if graph == "chain":
        phi0 = k_v / 2 * p_e_sq
    else:  # sum over pairs of ||p_j - p_k||^2 = n sum_k ||p_k - mean||^2
        mx, my = (np.add.reduceat(long[c], first) / n for c in ("x0", "y0"))
        spread_sq = np.add.reduceat(
            (long["x0"] - np.repeat(mx, n)) ** 2 + (long["y0"] - np.repeat(my, n)) ** 2, first
        )
        phi0 = k_v / 2 * n * spread_sq
    a_hi = np.ones(n.size) if graph == "chain" else n / (2 - 2 * np.cos(np.pi / n))
    s = {k: summary[k].to_numpy() for k in summary.columns}
    inputs = {
        "n": n, "spread": spread, "t_end": np.full(n.size, float(t_end)), "p_e_norm0": np.sqrt(p_e_sq),
        "phi_v0": phi0,
        "cm_bound": np.asarray(cm_bound(k_v * a_hi, s["theta1"], s["theta2"], s["delta_o"], s["delta_m"])),
    }  # fmt: skip
    theta = result.robots["theta"].to_numpy()
    with np.errstate(invalid="ignore"):
        theta_err = np.maximum.reduceat(np.abs(theta - np.repeat(s["theta1"], n)), first)
        d_max = np.maximum.reduceat(np.abs(long["d"]), first) if "d" in long else np.zeros(n.size)
        decoupled = np.full(n.size, decouple) | (d_max == 0)  # d = 0: nothing to decouple
        entered = s["phi_v"] <= s["delta_o"] ** 2
        claims = {
            "theta_err_max": theta_err,
            "decoupled": decoupled,
            "hypothesis_ok": (s["c_m"] > 0)
            & (s["c_m"] * s["delta_o"] >= spec.factor * s["delta_m"])
            & decoupled,
            "entered": entered,
            "at_most_one_inside": s["n_switch_inside"] <= 1,
            "settled": entered & (s["sigma"] == 1) & (theta_err <= spec.theta_tol),
        }
    rest = summary.drop(columns=["team", "n"])
    return pd.concat([pd.DataFrame(head), pd.DataFrame(inputs), rest, pd.DataFrame(claims)], axis=1)


# --- the run ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Plan:
    """A team sweep directory made ready: the spec checked against it, and the chunks still to run."""

    spec: TeamSpec
    store: TeamStore
    run: dict  # the [run] table of sweep.toml
    meta: dict[bytes, bytes]
    todo: list[tuple[int, int]]
    lock: Lock
    moved: tuple[str, ...]  # parts found damaged and moved to DIR/damaged/
    sizes: np.ndarray  # robots per team, by team id

    def robots(self, start: int, stop: int) -> int:
        return int(self.sizes[start:stop].sum())

    def close(self) -> None:
        self.lock.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def plan(spec: TeamSpec, out, *, chunk: int = 64, threads: int | None = None) -> Plan:
    """As runner.plan: refuse a directory holding another sweep, validate every team through the core
    for one step, verify the parts there, then list the chunks (of `chunk` teams) not yet finished;
    the plan holds the directory's lock until closed."""
    chunk = integer("chunk", chunk, 1, 1 << 24)
    store = TeamStore(out)
    probe = replace(spec, design=replace(spec.design, t_end=spec.dt))  # one step of team 0
    ready = prepare(
        spec, store, spec.n_teams, chunk, lambda: validate(spec, threads=threads),
        lambda: schemas(*simulate_chunk(probe, 0, 1, threads=threads)),
    )  # fmt: skip
    try:
        return Plan(spec, store, *ready, sizes(spec))
    except BaseException:
        ready[3].release()
        raise


def run(
    spec: TeamSpec,
    out,
    *,
    chunk: int = 64,
    threads: int | None = None,
    progress: bool | None = True,
    stream=None,
) -> TeamStore:
    """Run (or finish) the team sweep `spec` into directory `out`; the progress line counts robots."""
    threads = None if threads is None else integer("threads", threads, 1, MAX_THREADS)
    with plan(spec, out, chunk=chunk, threads=threads) as ready:
        report_moved(ready.moved, stream)
        design = sampling.Design(spec.design)
        total = int(ready.sizes.sum())
        done = total - sum(ready.robots(a, b) for a, b in ready.todo)
        bar = Progress(total, done, label=spec.name, stream=stream) if progress else None
        for a, b in ready.todo:
            frame, switches = simulate_chunk(spec, a, b, design, threads=threads)
            ready.store.write(a, b, frame, switches, ready.meta)
            if bar:
                bar.update(ready.robots(a, b))
        if bar:
            bar.close()
        return ready.store


def estimate(spec: TeamSpec, chunk: int = 64):
    """The sweep's size (robots, robot-steps), and its disk and time from running its first teams
    for a short while, as runner.estimate does for robots."""
    import time

    from .runner import CALIBRATION_STEPS, _size

    n = sizes(spec)
    steps = np.floor(spec.t_end_of(n) / spec.dt + 0.5)
    k = min(4, spec.n_teams)
    ran_steps = max(1, min(int(steps[:k].max()), CALIBRATION_STEPS // int(n[:k].sum())))
    scale = steps[:k].max() / ran_steps
    short = replace(spec, design=replace(spec.design, t_end=max(spec.t_end / scale, spec.dt)))
    validate(spec, threads=1, stop=k)  # a refusal of these teams named by its spec key
    simulate_chunk(replace(spec, design=replace(spec.design, t_end=spec.dt)), 0, 1, threads=1)
    start = time.perf_counter()
    frame, switches = simulate_chunk(short, 0, k, threads=1)
    seconds = time.perf_counter() - start
    ran = float((n[:k] * np.floor(short.t_end_of(n[:k]) / spec.dt + 0.5)).sum())
    out = _size(spec.n_teams, float((n * steps).sum()), ran, seconds, frame, switches, scale,
                spec.log_switches, k, chunk)  # fmt: skip
    return replace(out, robots=int(n.sum()))


def validate(spec: TeamSpec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every team of the design (or teams 0..stop-1) through the core for one step; name the
    spec key of a refusal."""
    design = sampling.Design(spec.design)
    stop = spec.n_teams if stop is None else stop
    for start in range(0, stop, _BLOCK):
        where, cols = teams(spec, start, min(start + _BLOCK, stop), design)
        for arm, (graph, supervisor, decouple) in enumerate(spec.arms):
            mask = where.arm == arm
            if not mask.any():
                continue
            long = members(spec, where, cols, mask)
            try:
                simulate_team(
                    long, graph=graph, dt=spec.dt, t_end=spec.dt, supervisor=supervisor, decouple=decouple,
                    log_switches=0, threads=threads,
                )  # fmt: skip
            except InvalidInputError as exc:
                raise _named(spec, exc, where, long, graph, supervisor) from None


def _named(
    spec: TeamSpec, exc: InvalidInputError, where: sampling.Ids, long: dict, graph: str, supervisor: str
):
    message = compact_numbers(str(exc))
    if exc.row is None:  # a setting, not one robot's value
        return InvalidInputError(f"spec: {message}", column=exc.column, value=exc.value, reason=exc.reason)
    column, row = exc.column, exc.row
    team = int(long["team"][row])
    # the core's index is the row of the long table: name the robot by its place in the team
    message = f"{column}[{int(long['robot'][row])}] = {value_text(exc.value)}: {exc.reason}"
    what = {"column": column, "row": int(long["robot"][row]), "value": exc.value, "reason": exc.reason}
    i = int(np.searchsorted(where.robot, team))
    n = int((long["team"] == team).sum())
    at = f"team {team} (n = {n}, graph {graph}, sample {where.sample[i]}, replicate {where.replicate[i]})"
    if column == "c_m" and "c_m" not in spec.params:
        return InvalidInputError(
            f'sweep.supervisor = "{supervisor}": {at}: {message}; the team bound shrinks with n for the'
            " complete graph: keep it > 0 over the swept sizes (a smaller params.delta_m), set params.c_m,"
            ' or use supervisor "dwell"',
            **what,
        )
    if column in ("x0", "y0"):
        key = "team.spread"
    elif column in ROBOT_KEYS:
        key = f"robots.{column}"
    elif column in INITIAL:
        key = f"initial.{column}"
    else:
        key = f"params.{column}"  # set by the spec, or a default it did not override
    return InvalidInputError(f"{key}: {at}: {message}", **what)


# --- figures ------------------------------------------------------------------------------------


def arm_name(spec: TeamSpec, arm: int) -> str:
    """A short label of one arm that tells it from the others of this sweep."""
    graph, supervisor, decouple = spec.arms[arm]
    parts = [graph] + ([supervisor] if len(spec.supervisors) > 1 else [])
    parts += [f"decouple {str(decouple).lower()}"] if len(spec.decouples) > 1 else []
    return ", ".join(parts)


def plot_all(data, folder) -> list[Path]:
    """settled.png (fractions settled and entered against team size, per arm) and t_enter.png
    (time to enter L and switch count against team size, median and quartiles, with t_end(n)):
    one column of panels per spread when the spread is a grid axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    spec, frame = data.spec, data.teams
    spreads = list(spec.spread.values) if isinstance(spec.spread, Grid) else [None]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    sizes = np.asarray(spec.sizes)

    def panels(rows: int):
        fig, axes = plt.subplots(
            rows, len(spreads), figsize=(4.6 * len(spreads) + 0.6, 3.6 * rows + 0.4), squeeze=False,
            sharex=True, constrained_layout=True,
        )  # fmt: skip
        return fig, axes

    def groups(spread):
        for arm in range(len(spec.arms)):
            mask = frame["arm"].to_numpy() == arm
            if spread is not None:
                mask &= frame["spread"].to_numpy() == spread
            yield arm, frame.loc[mask].groupby("n")

    def title(ax, spread):
        ax.set_title(f"spread {spread:g} m" if spread is not None else "", fontsize=9)
        ax.set_xscale("log")
        ax.set_xticks(sizes, [str(n) for n in sizes])
        ax.minorticks_off()
        ax.grid(alpha=0.3)

    fig, axes = panels(1)
    for col, spread in enumerate(spreads):
        ax = axes[0, col]
        for arm, by_n in groups(spread):
            at, count = np.asarray(list(by_n.groups)), by_n.size().to_numpy()
            for metric, style in (("settled", "o-"), ("entered", "s--")):
                p = by_n[metric].mean().to_numpy()
                err = np.sqrt(p * (1 - p) / count)  # binomial standard error
                ax.errorbar(at, p, err, fmt=style, color=colors[arm % len(colors)], ms=4, capsize=2,
                            label=f"{arm_name(spec, arm)}: {metric}")  # fmt: skip
        title(ax, spread)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("team size n")
        ax.set_ylabel("fraction of teams at t_end")
        ax.legend(fontsize=7, loc="lower left")
    horizon = f"{spec.t_end:g} s" + (f" (n/2)^{spec.t_end_power:g}" if spec.t_end_power else "")
    fig.suptitle(f"{spec.name}: {len(frame)} teams, t_end = {horizon}; settled = in L, sigma = 1,"
                 " headings at theta1", fontsize=10)  # fmt: skip
    fig.savefig(folder / "settled.png", dpi=110)
    plt.close(fig)

    fig, axes = panels(2)
    for col, spread in enumerate(spreads):
        for row, metric in enumerate(("t_enter", "n_switch")):
            ax = axes[row, col]
            for arm, by_n in groups(spread):
                color, name = colors[arm % len(colors)], arm_name(spec, arm)
                q = by_n[metric].quantile([0.25, 0.5, 0.75]).unstack()
                ax.plot(q.index, q[0.5], "o-", color=color, ms=4, label=f"{name}: median")
                ax.fill_between(q.index, q[0.25], q[0.75], color=color, alpha=0.2, label=f"{name}: quartiles")
            if metric == "t_enter":
                ax.plot(sizes, spec.t_end_of(sizes), "k--", lw=1, label="t_end(n)")
                ax.set_yscale("log")
                ax.set_ylabel("time to enter L [s]\n(teams that entered)")
            else:
                ax.set_ylabel("switch count")
                ax.set_xlabel("team size n")
            title(ax, spread if row == 0 else None)
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{spec.name}: time to enter the level set and switches, against team size", fontsize=10)
    fig.savefig(folder / "t_enter.png", dpi=110)
    plt.close(fig)
    return [folder / "settled.png", folder / "t_enter.png"]
