"""The sweep engine: one plan, resume, validation and writer for every kind of sweep.

A kind of sweep (robots: runner.ROBOTS; teams: team.TEAMS) is the small protocol `Kind`: how its
spec is parsed, how many items a spec has and their ids, the calls of the core that compute a
chunk of them, the store of its parts and the columns of its claims. The engine knows nothing else
of it. `run(kind, spec, out)`:

1. refuses a directory that holds a different sweep, naming every key that differs (or a
   version of passwmr, numpy or scipy that differs, since those could change the numbers);
2. validates the whole design through the Rust core for one step (`validate`), so that a value
   the core would refuse (a gain <= 0, sigma0 = 3, a bound (15) <= 0 under the theorem
   supervisor, ...) stops the sweep before anything runs, with the spec key named;
3. runs the chunks not yet finished, each written as one part of items and one of switches.

`plan` does steps 1 and 2 and lists the chunks left; `write` writes computed chunks with the
progress line. `run` computes the chunks here; distributed.py computes them on a Dask cluster and
hands them to the same `write`, so the two make the same dataset.

A chunk's numbers depend only on the spec and the item ids (sampling.py, team_sampling.py), and
each item is integrated alone by the core, so the dataset is the same for any chunk size, thread
count, or number of interruptions.
"""

from __future__ import annotations

import datetime as _dt
import itertools
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pandas as pd
import pyarrow as pa

from .._core import __version__
from .._simulate import MAX_THREADS, integer
from ..errors import InvalidInputError
from . import sampling
from .dataset import Lock, Store, metadata, schemas
from .progress import Progress
from .spec import differences

MAX_CHUNK = 1 << 24  # items per part

Table = pa.Table | pd.DataFrame  # a chunk's rows: Arrow from the robot kind, pandas from the team kind


@dataclass(frozen=True)
class Call:
    """One call of the core over some items of a chunk: `run(threads)` gives its result, `rows`
    reads it into (items, switches) tables, `named` turns the core's refusal into one naming the
    spec key and the item."""

    run: Callable[[int | None], Any]
    rows: Callable[[Any], tuple[Table, Table]]
    named: Callable[[InvalidInputError], InvalidInputError]


class Kind(Protocol):
    """What the engine needs of one kind of sweep item (a robot, a team)."""

    noun: str  # what a row is, plural: the parts' folder ("robots", "teams")
    id_column: str  # the column numbering the rows ("robot", "team")
    claims: tuple[str, ...]  # the boolean columns of Theorem 1's claims per row
    block: int  # items per call of the core when validating
    dataset: type  # what a sweep of this kind is read back as (dataset.Dataset, team.TeamDataset)

    def parse(self, text: str | dict, *, default_name: str = "sweep") -> Any:
        """The validated spec of TOML text (or its tables as dictionaries)."""

    def chunk(self, spec) -> int:
        """Items per chunk by default: the unit of resume and of writing."""

    def count(self, spec) -> int:
        """How many items the spec has."""

    def ids(self, spec, start: int, stop: int) -> sampling.Ids:
        """The design coordinates of items start..stop-1."""

    def design(self, spec) -> sampling.Design:
        """What the sampling of every chunk shares (drawn once per run)."""

    def calls(self, spec, start: int, stop: int, design: sampling.Design, *, probe: bool) -> Iterable[Call]:
        """The calls of the core that compute items start..stop-1 (`probe`: for one step, no switch log)."""

    def one_step(self, spec) -> Any:
        """The spec run for one step (dt): the probe of the parts' schemas."""

    def parts(self, root) -> Store:
        """The store of a directory of this kind's parts."""

    def robots(self, spec) -> np.ndarray | None:
        """Robots per item, by item id, for the progress line (None: one each)."""


def versions() -> dict[str, str]:
    """What could change the numbers of a chunk, recorded in the run metadata."""
    import scipy

    return {"passwmr": __version__, "numpy": np.__version__, "scipy": scipy.__version__}


def simulate_chunk(
    kind: Kind,
    spec,
    start: int,
    stop: int,
    design: sampling.Design | None = None,
    *,
    threads: int | None = None,
) -> tuple[Table, Table]:
    """The items and switches tables of items start..stop-1, in id order: Arrow tables where the
    kind's calls give Arrow tables (robots), frames where they give frames (teams)."""
    design = kind.design(spec) if design is None else design
    items, switches = [], []
    for call in kind.calls(spec, start, stop, design, probe=False):
        rows, log = call.rows(call.run(threads))
        items.append(rows)
        switches.append(log)
    key = kind.id_column
    if isinstance(items[0], pa.Table):
        return _in_order(items, (key,)), _in_order(switches, ("i", key))
    items = pd.concat(items, ignore_index=True).sort_values(key, kind="stable", ignore_index=True)
    switches = pd.concat(switches, ignore_index=True).sort_values(
        [key, "i"], kind="stable", ignore_index=True
    )
    return items, switches


def _in_order(tables: list[pa.Table], keys: tuple[str, ...]) -> pa.Table:
    """The tables' rows in one table, sorted by `keys` (the last the primary), stably, as pandas'
    concat and sort_values did. Each numeric or boolean column is scattered by numpy straight
    into its place (Arrow's take of a concatenated table cost ~10x as much), strings are taken."""
    key_columns = [np.concatenate([t.column(k).to_numpy() for t in tables]) for k in keys]
    order = np.lexsort(key_columns)
    if np.array_equal(order, np.arange(len(order))):
        return tables[0] if len(tables) == 1 else pa.concat_tables(tables).combine_chunks()
    place = np.empty_like(order)
    place[order] = np.arange(len(order))  # row r of the concatenation goes to place[r]
    bounds = np.cumsum([0] + [t.num_rows for t in tables])
    targets = [_as_slice(place[a:b]) for a, b in itertools.pairwise(bounds)]
    schema = tables[0].schema
    columns = []
    for j, field in enumerate(schema):
        parts = [t.column(j) for t in tables]
        if _numpy_kind(field.type) and not any(c.null_count for c in parts):
            out = np.empty(len(order), dtype=field.type.to_pandas_dtype())
            for target, c in zip(targets, parts, strict=True):
                out[target] = c.to_numpy()
            columns.append(out)
        else:
            columns.append(pa.chunked_array([c for p in parts for c in p.chunks], field.type).take(order))
    return pa.table(columns, schema=schema)


def _as_slice(where: np.ndarray) -> slice | np.ndarray:
    """Positions as a slice where they step evenly (an arm's robots: every n_arms-th row), which
    numpy copies several times faster than it scatters by an index array."""
    if len(where) < 2:
        return where
    step = int(where[1] - where[0])
    if step > 0 and np.array_equal(where, where[0] + step * np.arange(len(where))):
        return slice(int(where[0]), int(where[-1]) + 1, step)
    return where


def _numpy_kind(kind: pa.DataType) -> bool:
    return pa.types.is_floating(kind) or pa.types.is_integer(kind) or pa.types.is_boolean(kind)


def validate(kind: Kind, spec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every item of the design (or items 0..stop-1) through the core for one step; name the
    spec key of a refusal."""
    design = kind.design(spec)
    stop = kind.count(spec) if stop is None else stop
    for start in range(0, stop, kind.block):
        for call in kind.calls(spec, start, min(start + kind.block, stop), design, probe=True):
            try:
                call.run(threads)
            except InvalidInputError as exc:
                raise call.named(exc) from None


@dataclass(frozen=True)
class Plan:
    """A sweep directory made ready: the spec checked against it, and the chunks still to run.

    It holds the directory's lock (dataset.Lock) until closed: use it as a context manager."""

    spec: Any
    store: Store
    run: dict  # the [run] table of sweep.toml: versions, seed, start
    meta: dict[bytes, bytes]  # the key-value metadata of every part
    todo: list[tuple[int, int]]
    lock: Lock | None = None
    moved: tuple[str, ...] = ()  # parts found damaged and moved to DIR/damaged/, one line each
    sizes: np.ndarray | None = None  # robots per item, by item id (None: one each)

    def robots(self, start: int, stop: int) -> int:
        """Robots of items start..stop-1: what the progress line counts."""
        return stop - start if self.sizes is None else int(self.sizes[start:stop].sum())

    @property
    def total(self) -> int:
        """Robots of the whole sweep."""
        return self.spec.n_robots if self.sizes is None else int(self.sizes.sum())

    @property
    def done(self) -> int:
        """Robots finished by earlier runs."""
        return self.total - sum(self.robots(a, b) for a, b in self.todo)

    def close(self) -> None:
        if self.lock is not None:
            self.lock.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def plan(kind: Kind, spec, out, *, chunk: int | None = None, threads: int | None = None) -> Plan:
    """Steps 1 and 2 of the module docstring, then the chunks not yet finished, in id order; the
    plan holds the directory's lock until closed.

    Under the lock: refuse a store holding another sweep, validate the whole design, record the
    spec, verify the parts there (moving damaged ones aside, against the schemas of one step of
    item 0), and list the unfinished chunks."""
    chunk = integer("chunk", kind.chunk(spec) if chunk is None else chunk, 1, MAX_CHUNK)
    store = kind.parts(out)
    total = kind.count(spec)
    stored = store.read_spec()  # a file or a foreign directory refused before the lock is made in it
    if stored is not None:
        _refuse_other(store, spec, *stored)
    validate(kind, spec, threads=threads)  # the spec only: nothing is created for a spec the core refuses
    created = not store.root.exists()
    lock = store.lock().acquire()
    try:
        stored = store.read_spec()  # again, under the lock: another run may have begun meanwhile
        if stored is not None:
            _refuse_other(store, spec, *stored)
        run_meta = stored[1] if stored else {**versions(), "seed": spec.seed, "started": _now()}
        meta = metadata(spec, run_meta)
        store.initialize(spec, run_meta)
        store.clean()
        probe = (
            schemas(*simulate_chunk(kind, kind.one_step(spec), 0, 1, threads=threads))
            if store.finished()
            else None
        )
        moved = store.repair(total, meta, probe)
        gaps = _gaps(store.finished(), total)
        sizes = kind.robots(spec)
    except BaseException:
        lock.release()
        if created:
            try:
                store.root.rmdir()  # only if it holds nothing: ours, made a moment ago
            except OSError:
                pass
        raise
    todo = [(a, min(a + chunk, stop)) for start, stop in gaps for a in range(start, stop, chunk)]
    return Plan(spec, store, run_meta, meta, todo, lock, tuple(moved), sizes)


def write(
    plan: Plan, chunks: Iterable[tuple[int, int, Any, Any]], *, progress=True, stream=None, bar=None
) -> Store:
    """Write each (start, stop, items, switches) as it comes, counting robots on the progress line
    (`bar`: any object with update(n) and close(), e.g. tqdm's); the one writer of a sweep,
    whichever way its chunks were computed.

    A chunk is written on a second thread while the next is computed (parquet encoding holds no
    GIL; the core releases it), one chunk at a time and in order. Whatever stops the loop (Ctrl-C
    in the core, a refusal, a full disk) first waits for the write in flight, so every chunk
    computed before it is on disk and the lock is released only after the last write."""
    from concurrent.futures import ThreadPoolExecutor

    report_moved(plan.moved, stream)
    if bar is None and progress:
        bar = Progress(plan.total, plan.done, label=plan.spec.name, stream=stream)

    def put(a, b, items, switches):
        plan.store.write(a, b, items, switches, plan.meta)
        if bar is not None:
            bar.update(plan.robots(a, b))

    pending = None
    try:
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="passwmr-writer") as writer:
            try:
                for chunk in chunks:
                    if pending is not None:
                        pending.result()  # the previous write's error stops the sweep here
                    pending = writer.submit(put, *chunk)
            except BaseException:
                if pending is not None:
                    _settle(pending)
                raise
            if pending is not None:
                pending.result()
    finally:
        if bar is not None:
            bar.close()
    return plan.store


def _settle(pending) -> None:
    """Wait for the write in flight, whatever it raised (the error on its way out is the one
    reported); a second Ctrl-C does not cut the wait short, which is one chunk's write."""
    while True:
        try:
            pending.exception()
            return
        except KeyboardInterrupt:
            continue


def run(kind: Kind, spec, out, *, chunk=None, threads=None, progress=True, stream=None, bar=None) -> Store:
    """Run (or finish) `spec` into directory `out`; returns the Store of the finished sweep."""
    threads = None if threads is None else integer("threads", threads, 1, MAX_THREADS)
    with plan(kind, spec, out, chunk=chunk, threads=threads) as ready:
        design = kind.design(spec)
        chunks = ((a, b, *simulate_chunk(kind, spec, a, b, design, threads=threads)) for a, b in ready.todo)
        return write(ready, chunks, progress=progress, stream=stream, bar=bar)


def report_moved(moved, stream=None) -> None:
    """Say which parts a resume moved to DIR/damaged/ (their chunks run again)."""
    for line in moved:
        print(f"note: moved aside, its chunk runs again: {line}", file=stream or sys.stderr)


def _refuse_other(store: Store, spec, stored, run: dict) -> None:
    diffs = differences(stored.canonical(), spec.canonical())
    diffs += [
        f"run.{k} = {run.get(k, '(absent)')!r} there, {v!r} here"
        for k, v in versions().items()
        if run.get(k) != v
    ]
    if diffs:
        raise InvalidInputError(
            f"{store.root} holds a different sweep; use another --out or remove it. Differences: "
            + "; ".join(diffs)
        )


def _gaps(finished: list[tuple[int, int]], total: int) -> list[tuple[int, int]]:
    gaps, at = [], 0
    for a, b in sorted(finished):
        if a > at:
            gaps.append((at, a))
        at = max(at, b)
    if at < total:
        gaps.append((at, total))
    return gaps


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
