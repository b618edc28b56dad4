"""The on-disk dataset of a sweep, and `load` to read it back.

    DIR/sweep.toml                    the spec in canonical form, and a [run] table (versions, start)
    DIR/robots/part-A-B.parquet       robots A..B-1: ids, inputs, summary and bound columns
    DIR/switches/part-A-B.parquet     their switch log (the first log_switches switches of each)

A chunk is written to a hidden temporary file and renamed into place (switches first, robots
last), so a reader never sees a partial file and a chunk is finished exactly when its robots part
exists. Readers that list the directories (pandas, pyarrow, polars, duckdb with `*.parquet`)
ignore the hidden temporaries. Every part carries the spec and the run metadata in its parquet
key-value metadata (`passwmr.spec`, `passwmr.run`).

A team sweep (team.py; its sweep.toml has a [team] table) has the same layout with teams/ in place
of robots/ (one row per team), written by the same code (`TeamStore`); `load` reads either kind.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import InvalidInputError
from . import sampling
from .spec import Spec, parse

SPEC_FILE = "sweep.toml"
_PART = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")


def part_name(start: int, stop: int) -> str:
    return f"part-{start:012d}-{stop:012d}.parquet"


class Store:
    """Reads and writes the files of one sweep directory."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.robots_dir = self.root / "robots"
        self.switches_dir = self.root / "switches"

    def read_spec(self) -> tuple[Spec, dict] | None:
        """The stored spec and run metadata, None for a directory that holds no sweep yet."""
        path = self.root / SPEC_FILE
        if not path.exists():
            if self.root.exists() and any(self.root.iterdir()):
                raise InvalidInputError(
                    f"{self.root}: not empty and holds no {SPEC_FILE}; choose another --out"
                )
            return None
        text = path.read_text()
        if _is_team(text):
            raise InvalidInputError(f"{self.root} holds a team sweep; use another --out or remove it")
        return parse(text), _run_table(text)

    def initialize(self, spec: Spec, run: dict) -> None:
        self.robots_dir.mkdir(parents=True, exist_ok=True)
        self.switches_dir.mkdir(exist_ok=True)
        if not (self.root / SPEC_FILE).exists():
            _atomic_write(self.root / SPEC_FILE, spec.to_toml(run).encode())

    def clean(self) -> None:
        """Drop temporaries of an interrupted write and switch parts whose robots part is missing."""
        for folder in (self.robots_dir, self.switches_dir):
            for path in folder.glob(".*.tmp"):
                path.unlink()
        finished = {p.name for p in self.robots_dir.glob("part-*.parquet")}
        for path in self.switches_dir.glob("part-*.parquet"):
            if path.name not in finished:
                path.unlink()

    def finished(self) -> list[tuple[int, int]]:
        out = []
        for path in self.robots_dir.glob("part-*.parquet"):
            match = _PART.match(path.name)
            if match:
                out.append((int(match[1]), int(match[2])))
        return sorted(out)

    def write(self, start: int, stop: int, robots: pd.DataFrame, switches: pd.DataFrame, meta: dict) -> None:
        name = part_name(start, stop)
        _write_parquet(self.switches_dir / name, switches, meta)
        _write_parquet(self.robots_dir / name, robots, meta)


class TeamStore(Store):
    """The files of a team sweep: the parts of teams/ play the role of robots/ (a chunk is finished
    exactly when its teams part exists), and sweep.toml holds a team spec."""

    def __init__(self, root: str | Path):
        super().__init__(root)
        self.robots_dir = self.root / "teams"

    def read_spec(self):
        path = self.root / SPEC_FILE
        if path.exists() and not _is_team(path.read_text()):
            raise InvalidInputError(
                f"{self.root} holds a sweep of single robots; use another --out or remove it"
            )
        if not path.exists():
            return super().read_spec()  # None, or the refusal of a non-empty directory
        from .team import parse as parse_team

        text = path.read_text()
        return parse_team(text), _run_table(text)


def _is_team(text: str) -> bool:
    from .team import is_team_spec

    return is_team_spec(text)


def metadata(spec: Spec, run: dict) -> dict[bytes, bytes]:
    return {
        b"passwmr.spec": spec.to_toml().encode(),
        b"passwmr.run": json.dumps(run, sort_keys=True).encode(),
    }


def _write_parquet(path: Path, frame: pd.DataFrame, meta: dict) -> None:
    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp, compression="zstd")
    _atomic_rename(tmp, path)


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    _atomic_rename(tmp, path)


def _atomic_rename(tmp: Path, path: Path) -> None:
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _run_table(text: str) -> dict:
    from .spec import tomllib

    return dict(tomllib.loads(text).get("run", {}))


@dataclass(frozen=True)
class Dataset:
    """A sweep read back: `robots` (one row per robot, by robot id), `switches`, and the `spec`."""

    root: Path
    spec: Spec
    run: dict
    robots: pd.DataFrame
    switches: pd.DataFrame

    @property
    def complete(self) -> bool:
        return len(self.robots) == self.spec.n_robots

    def inputs(self, robot: int) -> tuple[dict, dict]:
        """The `simulate` input of one robot and its settings, recomputed from the spec."""
        where, cols = sampling.robots(self.spec, robot, robot + 1)
        # every setting of the arm: supervisor, decouple, controller and the world
        return sampling.simulate_inputs(cols), self.spec.settings(int(where.arm[0]))

    def rerun(self, robot: int, *, log_switches: int = 10_000, record_every: int | None = None):
        """Simulate one robot of the sweep again, e.g. to look at a violation `summarize` names."""
        from .._simulate import simulate

        robots, settings = self.inputs(robot)
        return simulate(robots, **settings, log_switches=log_switches, record_every=record_every)


@dataclass(frozen=True)
class TeamDataset:
    """A team sweep read back: `teams` (one row per team, by team id), `switches`, and the `spec`."""

    root: Path
    spec: object  # a team.TeamSpec
    run: dict
    teams: pd.DataFrame
    switches: pd.DataFrame

    @property
    def complete(self) -> bool:
        return len(self.teams) == self.spec.n_teams

    def inputs(self, team: int) -> tuple[dict, dict]:
        """The `simulate_team` input (the long table) of one team and its settings, from the spec."""
        from .team import members, teams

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

    def rerun(self, team: int, *, log_switches: int = 10_000, record_every: int | None = None):
        """Simulate one team of the sweep again, e.g. to look at a violation `summarize` names."""
        from ..team import simulate_team

        robots, settings = self.inputs(team)
        return simulate_team(robots, **settings, log_switches=log_switches, record_every=record_every)


def load(root: str | Path) -> Dataset | TeamDataset:
    """Read the sweep in directory `root` (finished chunks only, if it is still running); a team
    sweep gives a TeamDataset."""
    path = Path(root) / SPEC_FILE
    if path.exists() and _is_team(path.read_text()):
        return _load_teams(TeamStore(root))
    store = Store(root)
    if not (store.root / SPEC_FILE).exists():
        raise InvalidInputError(f"{store.root}: no {SPEC_FILE}; not a sweep directory")
    spec, run = store.read_spec()
    parts = store.finished()
    if not parts:
        raise InvalidInputError(f"{store.root}: no finished chunk yet")
    robots = _read(store.robots_dir, parts).sort_values("robot", kind="stable", ignore_index=True)
    switches = _read(store.switches_dir, parts).sort_values(["robot", "i"], kind="stable", ignore_index=True)
    if not np.array_equal(robots["robot"].to_numpy(), np.unique(robots["robot"].to_numpy())):
        raise InvalidInputError(
            f"{store.root}/robots: a robot appears twice; the directory was tampered with"
        )
    return Dataset(store.root, spec, run, robots, switches)


def _load_teams(store: TeamStore) -> TeamDataset:
    spec, run = store.read_spec()
    parts = store.finished()
    if not parts:
        raise InvalidInputError(f"{store.root}: no finished chunk yet")
    teams = _read(store.robots_dir, parts).sort_values("team", kind="stable", ignore_index=True)
    switches = _read(store.switches_dir, parts).sort_values(["team", "i"], kind="stable", ignore_index=True)
    if not np.array_equal(teams["team"].to_numpy(), np.unique(teams["team"].to_numpy())):
        raise InvalidInputError(f"{store.robots_dir}: a team appears twice; the directory was tampered with")
    return TeamDataset(store.root, spec, run, teams, switches)


def _read(folder: Path, parts: list[tuple[int, int]]) -> pd.DataFrame:
    tables = [pq.read_table(folder / part_name(a, b)) for a, b in parts]
    return pa.concat_tables(tables).to_pandas()
