"""Run a sweep in chunks into a directory, resumably.

`run(spec, out)`:
1. refuses a directory that holds a different sweep, naming every key that differs (or a
   version of passwmr, numpy or scipy that differs, since those could change the numbers);
2. validates the whole design through the Rust core for one step, so that a value the core would
   refuse (a gain <= 0, sigma0 = 3, a bound (15) <= 0 under the theorem supervisor, ...) stops
   the sweep before anything runs, with the spec key named;
3. runs the chunks not yet finished, each written as one robots part and one switches part.

`plan` does steps 1 and 2 and lists the chunks left; `write` writes computed chunks with the
progress line. `run` computes the chunks here; distributed.py computes them on a Dask cluster and
hands them to the same `write`, so the two make the same dataset.

A chunk's numbers depend only on the spec and the robot ids (sampling.py), and each robot is
integrated alone by the core, so the dataset is the same for any chunk size, thread count, or
number of interruptions.
"""

from __future__ import annotations

import datetime as _dt
import io
import math
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import scipy

from .._core import __version__
from .._simulate import MAX_THREADS, integer, simulate, size
from ..errors import InvalidInputError, compact_numbers, value_text
from . import sampling
from .bounds import bound_columns
from .dataset import Lock, Store, metadata, schemas
from .progress import Progress
from .spec import POSITION, Spec, differences

ID_COLUMNS = (
    "robot", "sample", "draw", "grid_point", "replicate", "arm", "supervisor", "decouple", "controller",
)  # fmt: skip
_VALIDATE_CHUNK = 1 << 16
_MAX_CHUNK = 1 << 24  # robots per part


def versions() -> dict[str, str]:
    """What could change the numbers of a chunk, recorded in the run metadata."""
    return {"passwmr": __version__, "numpy": np.__version__, "scipy": scipy.__version__}


@dataclass(frozen=True)
class Plan:
    """A sweep directory made ready: the spec checked against it, and the chunks still to run.

    It holds the directory's lock (dataset.Lock) until closed: use it as a context manager."""

    spec: Spec
    store: Store
    run: dict  # the [run] table of sweep.toml: versions, seed, start
    meta: dict[bytes, bytes]  # the key-value metadata of every part
    todo: list[tuple[int, int]]
    lock: Lock | None = None
    moved: tuple[str, ...] = ()  # parts found damaged and moved to DIR/damaged/, one line each

    @property
    def done(self) -> int:
        """Robots finished by earlier runs."""
        return self.spec.n_robots - sum(b - a for a, b in self.todo)

    def close(self) -> None:
        if self.lock is not None:
            self.lock.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def plan(spec: Spec, out, *, chunk: int = 1024, threads: int | None = None) -> Plan:
    """Steps 1 and 2 of the module docstring, then the chunks not yet finished, in robot order;
    the plan holds the directory's lock until closed."""
    chunk = integer("chunk", chunk, 1, _MAX_CHUNK)
    store = Store(out)
    probe = replace(spec, t_end=spec.dt)  # one step of robot 0: the schema of every part
    ready = prepare(
        spec, store, spec.n_robots, chunk, lambda: validate(spec, threads=threads),
        lambda: schemas(*simulate_chunk(probe, 0, 1, threads=threads)),
    )  # fmt: skip
    return Plan(spec, store, *ready)


def prepare(spec, store, total: int, chunk: int, check, probe) -> tuple:
    """What every plan does, for robots or teams, under the directory's lock: refuse a store
    holding another sweep, `check()` the whole design, record the spec, verify the parts there
    (moving damaged ones aside; `probe()` gives the schemas of the two tables), and list the
    unfinished chunks of `total` items. Returns (run, meta, todo, lock, moved)."""
    stored = store.read_spec()  # a file or a foreign directory refused before the lock is made in it
    if stored is not None:
        _refuse_other(store, spec, *stored)
    check()  # depends on the spec only: nothing is created for a spec the core refuses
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
        moved = store.repair(total, meta, probe() if store.finished() else None)
        gaps = _gaps(store.finished(), total)
    except BaseException:
        lock.release()
        if created:
            try:
                store.root.rmdir()  # only if it holds nothing: ours, made a moment ago
            except OSError:
                pass
        raise
    todo = [(a, min(a + chunk, stop)) for start, stop in gaps for a in range(start, stop, chunk)]
    return run_meta, meta, todo, lock, tuple(moved)


def write(
    plan: Plan, chunks: Iterable[tuple[int, int, pd.DataFrame, pd.DataFrame]], *, progress=True, stream=None
) -> Store:
    """Write each (start, stop, robots, switches) as it comes, with the progress line; the one writer of
    a sweep, whichever way its chunks were computed."""
    spec = plan.spec
    report_moved(plan.moved, stream)
    bar = Progress(spec.n_robots, plan.done, label=spec.name, stream=stream) if progress else None
    for a, b, robots, switches in chunks:
        plan.store.write(a, b, robots, switches, plan.meta)
        if bar:
            bar.update(b - a)
    if bar:
        bar.close()
    return plan.store


def report_moved(moved, stream=None) -> None:
    """Say which parts a resume moved to DIR/damaged/ (their chunks run again)."""
    for line in moved:
        print(f"note: moved aside, its chunk runs again: {line}", file=stream or sys.stderr)


def run(
    spec: Spec,
    out,
    *,
    chunk: int = 1024,
    threads: int | None = None,
    progress: bool | None = True,
    stream=None,
) -> Store:
    """Run (or finish) `spec` into directory `out`; returns the Store of the finished sweep."""
    threads = None if threads is None else integer("threads", threads, 1, MAX_THREADS)
    with plan(spec, out, chunk=chunk, threads=threads) as ready:
        design = sampling.Design(spec)
        chunks = ((a, b, *simulate_chunk(spec, a, b, design, threads=threads)) for a, b in ready.todo)
        return write(ready, chunks, progress=progress, stream=stream)


@dataclass(frozen=True)
class Size:
    """What a sweep will take, from its spec and a short calibration run (`estimate`)."""

    robots: int
    robot_steps: int
    seconds_per_core: float  # the calibration's robot-steps/s on one core, over robot_steps
    disk: float  # bytes of the dataset
    calibration: str  # how it was measured

    def describe(self, cores: int | None) -> str:
        time = (
            f"{_clock(self.seconds_per_core / cores)} on {cores} cores"
            if cores
            else f"{_clock(self.seconds_per_core)} of one core"
        )
        return (
            f"size: {self.robots:,} robots, {self.robot_steps:.3g} robot-steps; estimated"
            f" {size(self.disk)} on disk and {time} ({self.calibration})"
        )


CALIBRATION_STEPS = 2_000_000  # robot-steps of the calibration run: a few tenths of a second


def estimate(spec: Spec, chunk: int = 1024) -> Size:
    """The sweep's size, and its disk and time from running its first robots for a short while
    (up to CALIBRATION_STEPS robot-steps on one thread, written to parquet in memory)."""
    n_steps = math.floor(spec.t_end / spec.dt + 0.5)
    k = min(16, spec.n_robots)
    steps = max(1, min(n_steps, CALIBRATION_STEPS // k))
    short = replace(spec, t_end=steps * spec.dt)
    validate(spec, threads=1, stop=k)  # a refusal of these robots named by its spec key
    simulate_chunk(replace(spec, t_end=spec.dt), 0, 1, threads=1)  # the first call's costs apart
    start = time.perf_counter()
    robots, switches = simulate_chunk(short, 0, k, threads=1)
    seconds = time.perf_counter() - start
    return _size(spec.n_robots, spec.n_robots * n_steps, k * steps, seconds, robots, switches,
                 n_steps / steps, spec.log_switches, k, chunk)  # fmt: skip


def _size(n, robot_steps, ran, seconds, robots, switches, scale, log_switches, k, chunk) -> Size:
    """A Size from a calibration that ran `ran` robot-steps of `k` items in `seconds`; the switch
    log of the whole run is taken as the calibration's, `scale` times longer, capped by log_switches."""

    def parquet_bytes(frame):
        sink = io.BytesIO()
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), sink, compression="zstd")
        return sink.tell()

    def marginal(frame):  # bytes per row past a part's fixed cost (footer, schema, spec)
        if len(frame) < 2:
            return parquet_bytes(frame) / max(len(frame), 1), 0.0
        half = len(frame) // 2
        whole, first = parquet_bytes(frame), parquet_bytes(frame.iloc[:half])
        per_row = max(whole - first, 0) / (len(frame) - half)
        return per_row, max(whole - per_row * len(frame), 0.0)

    per_item, fixed = marginal(robots)
    per_switch, fixed_switch = marginal(switches) if len(switches) else (40.0, 0.0)
    rows = min(log_switches, len(switches) / k * scale)
    parts = -(-n // chunk)
    rate = ran / max(seconds, 1e-9)
    return Size(
        n, int(robot_steps), robot_steps / rate,
        n * (per_item + rows * per_switch) + parts * (fixed + fixed_switch),
        f"calibrated on {k} for {int(ran):,} robot-steps: {rate / 1e6:.3g} M robot-steps/s on one core",
    )  # fmt: skip


def _clock(seconds: float) -> str:
    if seconds >= 86400 * 365:
        return f"{seconds / (86400 * 365):.3g} years"
    if seconds >= 86400:
        return f"{seconds / 86400:.3g} days"
    seconds = round(seconds)
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def simulate_chunk(
    spec: Spec, start: int, stop: int, design: sampling.Design | None = None, *, threads: int | None = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The robots and switches tables of robots start..stop-1 (each arm one call to simulate)."""
    where, cols = sampling.robots(spec, start, stop, design)
    robot_frames, switch_frames = [], []
    for arm, setting in enumerate(spec.arm_settings):
        mask = where.arm == arm
        if not mask.any():
            continue
        result = simulate(
            sampling.simulate_inputs(cols, mask), **spec.settings(arm), log_switches=spec.log_switches,
            threads=threads,
        )  # fmt: skip
        summary = result.summary
        n = len(summary)
        head = {
            "robot": where.robot[mask], "sample": where.sample[mask], "draw": where.draw[mask],
            "grid_point": where.grid_point[mask], "replicate": where.replicate[mask], "arm": where.arm[mask],
            "supervisor": np.full(n, setting.supervisor, dtype=object),
            "decouple": np.full(n, setting.decouple),
            "controller": np.full(n, setting.controller, dtype=object),
        }  # fmt: skip
        polar = {k: cols[k][mask] for k in POSITION if k in cols}
        bounds = bound_columns(
            summary, head["decouple"], spec.factor, spec.theta_tol,
            polar=setting.controller == "polar", world=spec.world is not None,
        )  # fmt: skip
        frame = pd.concat(
            [pd.DataFrame(head), pd.DataFrame(polar, index=summary.index), summary, pd.DataFrame(bounds)],
            axis=1,
        )
        frame["supervisor"] = frame["supervisor"].astype("str")
        frame["controller"] = frame["controller"].astype("str")
        robot_frames.append(frame)
        switches = result.switches.copy()
        switches["robot"] = where.robot[mask][switches["robot"].to_numpy()]
        switch_frames.append(switches)
    robots = pd.concat(robot_frames, ignore_index=True).sort_values("robot", kind="stable", ignore_index=True)
    switches = pd.concat(switch_frames, ignore_index=True).sort_values(
        ["robot", "i"], kind="stable", ignore_index=True
    )
    return robots, switches


def validate(spec: Spec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every robot of the design (or robots 0..stop-1) through the core for one step; name
    the spec key of a refusal."""
    design = sampling.Design(spec)
    stop = spec.n_robots if stop is None else stop
    for start in range(0, stop, _VALIDATE_CHUNK):
        where, cols = sampling.robots(spec, start, min(start + _VALIDATE_CHUNK, stop), design)
        for arm, setting in enumerate(spec.arm_settings):
            mask = where.arm == arm
            if not mask.any():
                continue
            try:
                simulate(
                    sampling.simulate_inputs(cols, mask), **{**spec.settings(arm), "t_end": spec.dt},
                    log_switches=0, threads=threads,
                )  # fmt: skip
            except InvalidInputError as exc:
                raise _named(spec, exc, where, mask, setting.supervisor) from None


def _named(
    spec: Spec, exc: InvalidInputError, where: sampling.Ids, mask, supervisor: str
) -> InvalidInputError:
    message = compact_numbers(str(exc))
    if exc.row is None:  # a setting, not one robot's value
        if message.startswith("world."):  # a setting of the [world] table, named by the core
            return InvalidInputError(message, column=exc.column, value=exc.value, reason=exc.reason)
        return InvalidInputError(f"spec: {message}", column=exc.column, value=exc.value, reason=exc.reason)
    column, index = exc.column, exc.row
    robot = int(where.robot[mask][index])
    # the core's index is the row of this arm's batch: name the robot by its id, as `at` does
    message = f"{column}[{robot}] = {value_text(exc.value)}: {exc.reason}"
    what = {"column": column, "row": robot, "value": exc.value, "reason": exc.reason}
    sample, replicate = int(where.sample[mask][index]), int(where.replicate[mask][index])
    at = f"robot {robot} (sample {sample}, replicate {replicate})"
    if column == "c_m" and column not in spec.params and spec.world is not None:
        return InvalidInputError(
            f'sweep.supervisor = "{supervisor}": {at}: {message}; set params.c_m (the bound (15) does'
            ' not apply in a [world]) or use supervisor "dwell"',
            **what,
        )
    if column == "c_m" and column not in spec.params:
        return InvalidInputError(
            f'sweep.supervisor = "{supervisor}": {at}: {message}; keep cm_bound > 0 over the swept '
            'theta1, theta2, k_v, delta_o, delta_m, set params.c_m, or use supervisor "dwell"',
            **what,
        )
    if column in spec.params:
        key = f"params.{column}"
    elif column in spec.initial:
        key = f"initial.{column}"
    elif column in ("x0", "y0") and "radius" in spec.initial:
        key = "initial.radius"
    else:
        key = f"params.{column}"  # a default the spec did not override
    return InvalidInputError(f"{key}: {at}: {message}", **what)


def _refuse_other(store: Store, spec: Spec, stored: Spec, run: dict) -> None:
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
