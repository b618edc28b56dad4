"""Sweeps of teams (Sec. V, docs/team.md): the team kind of the sweep engine (`TEAMS`, engine.py's
protocol), run through the machinery of single-robot sweeps (the Store's atomic parts, resume, the
refusal of a different spec, `load`, `passwmr summarize`).

The spec is team_spec.py's, the values of each team team_sampling.py's, the figures team_plots.py's.
A chunk of teams is one call of `simulate_team` per arm (graph x supervisor x decouple) and run time.

The dataset is DIR/sweep.toml, DIR/teams/part-A-B.parquet (teams A..B-1: ids, inputs, summary,
claims) and DIR/switches/part-A-B.parquet, written by the single-robot Store's code (`TeamStore`).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .._bounds import cm_bound
from ..errors import InvalidInputError, compact_numbers, value_text
from ..team import simulate_team
from . import engine, sampling
from .dataset import (
    SPEC_FILE,
    Store,
    _parse_stored,
    _read_text,
    _repr,
    _repr_html,
    _run_table,
    _switch_count,
)
from .engine import Call, Plan
from .estimate import CALIBRATION_STEPS, size_of
from .spec import is_team_spec
from .team_plots import plot_all
from .team_sampling import _BLOCK, members, sizes, teams
from .team_sampling import ids as team_ids
from .team_spec import (
    BOUNDS_KEYS,
    CLAIM_COLUMNS,
    GRAPHS,
    ID_COLUMNS,
    INITIAL,
    INPUT_COLUMNS,
    MAX_SIZE,
    PARAMS,
    ROBOT_KEYS,
    SWEEP_KEYS,
    TABLES,
    TEAM_KEYS,
    TeamSpec,
    arm_name,
    describe,
    parse,
    parse_file,
)  # fmt: skip

ids = team_ids
__all__ = [
    "BOUNDS_KEYS", "CLAIM_COLUMNS", "GRAPHS", "ID_COLUMNS", "INITIAL", "INPUT_COLUMNS", "MAX_SIZE", "PARAMS",
    "ROBOT_KEYS", "SWEEP_KEYS", "TABLES", "TEAMS", "TEAM_KEYS", "TeamDataset", "TeamSpec", "TeamStore",
    "arm_name", "describe", "estimate", "ids", "is_team_spec", "members", "parse", "parse_file", "plan",
    "plot_all", "run", "simulate_chunk", "sizes", "teams", "validate",
]  # fmt: skip


class TeamStore(Store):
    """The files of a team sweep: the parts of teams/ play the role of robots/ (a chunk is finished
    exactly when its teams part exists), and sweep.toml holds a team spec."""

    noun, id_column = "teams", "team"

    def __init__(self, root: str | Path):
        super().__init__(root)
        self.robots_dir = self.root / "teams"

    def read_spec(self):
        path = self.root / SPEC_FILE
        if not path.exists() or self.root.is_file():
            return super().read_spec()  # None, or the refusal of a non-empty directory or a file
        text = _read_text(path)
        if not is_team_spec(text):
            raise InvalidInputError(
                f"{self.root} holds a sweep of single robots; use another --out or remove it"
            )
        return _parse_stored(path, text, parse), _run_table(text)


@dataclass(frozen=True)
class TeamDataset:
    """A team sweep read back: `teams` (one row per team, by team id), `switches`, and the `spec`."""

    root: Path
    spec: TeamSpec
    run: dict
    teams: pd.DataFrame
    switches: pd.DataFrame

    @property
    def complete(self) -> bool:
        return len(self.teams) == self.spec.n_teams

    def inputs(self, team: int) -> tuple[dict, dict]:
        """The `simulate_team` input (the long table) of one team and its settings, from the spec."""
        where, cols = teams(self.spec, team, team + 1)
        graph, supervisor, decouple = self.spec.arms[int(where.arm[0])]
        settings = {
            "graph": graph,
            "dt": self.spec.dt,
            "t_end": float(self.spec.t_end_of(cols["size"][0])),
            "supervisor": supervisor,
            "decouple": decouple,
        }
        return members(self.spec, where, cols), settings

    def rerun(self, team: int, *, log_switches: int | None = None, record_every: int | None = None):
        """Simulate one team of the sweep again, e.g. to look at a violation `summarize` names;
        `log_switches=None` logs every switch (as many as the sweep counted)."""
        team = int(team)
        robots, settings = self.inputs(team)
        if log_switches is None:
            log_switches = _switch_count(self.teams, "team", team, settings["t_end"] / settings["dt"])
        return simulate_team(robots, **settings, log_switches=log_switches, record_every=record_every)

    def __repr__(self) -> str:
        return _repr(self, "teams", self.teams, self.spec.n_teams, self._arm_name)

    def _repr_html_(self) -> str:
        return _repr_html(self, "teams", self.teams, self.spec.n_teams, self._arm_name)

    def _arm_name(self, arm: int) -> str:
        return arm_name(self.spec, arm)


class Teams:
    """The team kind: one row per team, parts in DIR/teams/; the progress line counts robots."""

    noun, id_column, block = "teams", "team", _BLOCK
    claims = CLAIM_COLUMNS
    dataset = TeamDataset

    @staticmethod
    def parse(text, *, default_name: str = "sweep") -> TeamSpec:
        return parse(text, default_name=default_name)

    def chunk(self, spec: TeamSpec) -> int:
        return 64

    def count(self, spec: TeamSpec) -> int:
        return spec.n_teams

    def ids(self, spec: TeamSpec, start: int, stop: int) -> sampling.Ids:
        return team_ids(spec, start, stop)

    def design(self, spec: TeamSpec) -> sampling.Design:
        return sampling.Design(spec.design)

    def one_step(self, spec: TeamSpec) -> TeamSpec:
        return replace(spec, design=replace(spec.design, t_end=spec.dt))

    def parts(self, root) -> TeamStore:
        return TeamStore(root)

    def robots(self, spec: TeamSpec) -> np.ndarray:
        return sizes(spec)

    def calls(
        self, spec: TeamSpec, start: int, stop: int, design: sampling.Design, *, probe: bool
    ) -> Iterable[Call]:
        """One call of `simulate_team` per arm and run time among teams start..stop-1 (per arm, for one
        step, when probing)."""
        return calls_of(spec, *teams(spec, start, stop, design), probe=probe)


def calls_of(spec: TeamSpec, where: sampling.Ids, cols: dict, *, probe: bool = False) -> Iterable[Call]:
    """The calls of `Teams.calls` for the teams `where` (with their columns `cols`), in any order."""
    t_end = np.full(where.robot.size, spec.dt) if probe else spec.t_end_of(cols["size"])
    for arm, (graph, supervisor, decouple) in enumerate(spec.arms):
        for horizon in np.unique(t_end[where.arm == arm]):
            mask = (where.arm == arm) & (t_end == horizon)
            long = members(spec, where, cols, mask)
            settings = {
                "graph": graph, "dt": spec.dt, "t_end": float(horizon), "supervisor": supervisor,
                "decouple": decouple, "log_switches": 0 if probe else spec.log_switches,
            }  # fmt: skip
            yield _call(spec, where, cols, mask, long, settings)


TEAMS = Teams()


def _call(spec: TeamSpec, where: sampling.Ids, cols: dict, mask, long: dict, settings: dict) -> Call:
    graph, supervisor, decouple = settings["graph"], settings["supervisor"], settings["decouple"]

    def rows(result):
        head = {
            "team": where.robot[mask], "sample": where.sample[mask], "draw": where.draw[mask],
            "grid_point": where.grid_point[mask], "replicate": where.replicate[mask],
            "arm": where.arm[mask], "graph": graph, "supervisor": supervisor, "decouple": decouple,
        }  # fmt: skip
        frame = _team_frame(
            spec, head, cols["spread"][mask], settings["t_end"], long, result, graph, decouple
        )
        for column in ("graph", "supervisor"):
            frame[column] = frame[column].astype("str")
        return frame, result.switches

    return Call(
        lambda threads: simulate_team(long, **settings, threads=threads),
        rows,
        lambda exc: _named(spec, exc, where, long, graph, supervisor),
    )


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


def simulate_chunk(
    spec: TeamSpec,
    start: int,
    stop: int,
    design: sampling.Design | None = None,
    *,
    threads: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The teams and switches tables of teams start..stop-1: one simulate_team call per arm and run time."""
    return engine.simulate_chunk(TEAMS, spec, start, stop, design, threads=threads)


def validate(spec: TeamSpec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every team of the design (or teams 0..stop-1) through the core for one step; name the
    spec key of a refusal."""
    engine.validate(TEAMS, spec, threads=threads, stop=stop)


def plan(spec: TeamSpec, out, *, chunk: int = 64, threads: int | None = None) -> Plan:
    """engine.plan for teams: the directory checked and locked, the chunks (of `chunk` teams) left."""
    return engine.plan(TEAMS, spec, out, chunk=chunk, threads=threads)


def run(spec: TeamSpec, out, *, chunk: int = 64, threads: int | None = None, progress=True, stream=None):
    """Run (or finish) the team sweep `spec` into directory `out`; the progress line counts robots."""
    return engine.run(TEAMS, spec, out, chunk=chunk, threads=threads, progress=progress, stream=stream)


def estimate(spec: TeamSpec, chunk: int = 64):
    """The sweep's size (robots, robot-steps), and its disk and time from running its first teams
    for a short while, as runner.estimate does for robots."""
    n = sizes(spec)
    steps = np.floor(spec.t_end_of(n) / spec.dt + 0.5)
    k = min(4, spec.n_teams)
    ran_steps = max(1, min(int(steps[:k].max()), CALIBRATION_STEPS // int(n[:k].sum())))
    scale = steps[:k].max() / ran_steps
    short = replace(spec, design=replace(spec.design, t_end=max(spec.t_end / scale, spec.dt)))
    validate(spec, threads=1, stop=k)  # a refusal of these teams named by its spec key
    simulate_chunk(TEAMS.one_step(spec), 0, 1, threads=1)
    start = time.perf_counter()
    frame, switches = simulate_chunk(short, 0, k, threads=1)
    seconds = time.perf_counter() - start
    ran = float((n[:k] * np.floor(short.t_end_of(n[:k]) / spec.dt + 0.5)).sum())
    out = size_of(spec.n_teams, float((n * steps).sum()), ran, seconds, frame, switches, scale,
                  spec.log_switches, k, chunk)  # fmt: skip
    return replace(out, robots=int(n.sum()))
