"""Sweeps of single robots: the robot kind of the sweep engine (`ROBOTS`, engine.py's protocol).

A chunk of robots is one call of `simulate` per arm (supervisor x decouple x controller); its rows
are the robots' ids, their polar start, the summary and the bound columns (bounds.py). `plan`,
`write` and `run` are the engine's, for robots: the dataset does not depend on the chunk size,
the thread count or interruptions.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import replace

import numpy as np
import pyarrow as pa

from .._result import SUMMARY_OUTPUTS, SWITCH_COLUMNS
from .._simulate import run_columns, validate_columns
from ..errors import InvalidInputError, compact_numbers, value_text
from . import engine, sampling
from .bounds import CLAIMS, bound_columns
from .dataset import Dataset, Store
from .engine import Call, Plan, report_moved, versions
from .estimate import CALIBRATION_STEPS, Size, size_of
from .spec import POSITION, Spec
from .spec import parse as parse_spec

__all__ = [
    "CALIBRATION_STEPS", "ID_COLUMNS", "ROBOTS", "Plan", "Size", "estimate", "plan", "report_moved", "run",
    "simulate_chunk", "validate", "versions", "write",
]  # fmt: skip

ID_COLUMNS = (
    "robot", "sample", "draw", "grid_point", "replicate", "arm", "supervisor", "decouple", "controller",
)  # fmt: skip


class Robots:
    """The robot kind: one row per robot, parts in DIR/robots/."""

    noun, id_column, block = "robots", "robot", 1 << 16
    claims = tuple(CLAIMS)
    dataset = Dataset

    @staticmethod
    def parse(text, *, default_name: str = "sweep") -> Spec:
        return parse_spec(text, default_name=default_name)

    def chunk(self, spec: Spec) -> int:
        return default_chunk(spec)

    def count(self, spec: Spec) -> int:
        return spec.n_robots

    def ids(self, spec: Spec, start: int, stop: int) -> sampling.Ids:
        return sampling.ids(spec, start, stop)

    def design(self, spec: Spec) -> sampling.Design:
        return sampling.Design(spec)

    def one_step(self, spec: Spec) -> Spec:
        return replace(spec, t_end=spec.dt)

    def parts(self, root) -> Store:
        return Store(root)

    def robots(self, spec: Spec) -> None:
        return None

    def calls(
        self, spec: Spec, start: int, stop: int, design: sampling.Design, *, probe: bool
    ) -> Iterable[Call]:
        """One call of `simulate` per arm present among robots start..stop-1."""
        where, cols = sampling.robots(spec, start, stop, design)
        for arm, setting in enumerate(spec.arm_settings):
            rows = _evenly(np.flatnonzero(where.arm == arm))
            if len(where.arm[rows]):
                yield _arm_call(spec, where, cols, rows, arm, setting, probe)


ROBOTS = Robots()


def _evenly(rows: np.ndarray) -> slice | np.ndarray:
    """An arm's rows of a chunk (robot % n_arms): as a slice, since numpy copies the columns
    through a slice several times faster than through a mask or an index array."""
    if len(rows) > 1 and np.array_equal(rows, rows[0] + (rows[1] - rows[0]) * np.arange(len(rows))):
        return slice(int(rows[0]), int(rows[-1]) + 1, int(rows[1] - rows[0]))
    return rows


# A chunk's fixed costs (a call of the core per arm, the column look-ups, two parquet files) are
# ~10 ms: chunks of 1024 robots of 1 s each spent more there than in the core. The default chunk is
# about CHUNK_STEPS robot-steps (a second or so of the core on two cores), its switch log within
# CHUNK_BYTES, a power of two from 1024 to 65536 robots.
CHUNK_STEPS = 1 << 26
CHUNK_BYTES = 1 << 28
_ROW_BYTES, _SWITCH_BYTES = 1024, 100  # of a robots row and a switches row, as the chunk builds them


def default_chunk(spec: Spec) -> int:
    """Robots per chunk by default for `spec` (docs: "Sweeps"); the dataset does not depend on it."""
    steps = max(1, math.floor(spec.t_end / spec.dt + 0.5))
    switches = min(spec.log_switches, steps)
    fits = min(CHUNK_STEPS // steps, CHUNK_BYTES // (_ROW_BYTES + _SWITCH_BYTES * switches))
    return 1 << min(max(fits.bit_length() - 1, 10), 16)


def _arm_call(spec: Spec, where: sampling.Ids, cols: dict, at, arm: int, setting, probe: bool) -> Call:
    settings = spec.settings(arm)

    def run(threads):
        inputs = sampling.simulate_inputs(cols, at)
        if probe:  # the core's checks of every robot, without a step or a result
            checked = {k: v for k, v in settings.items() if k not in ("decouple", "t_end")}
            return validate_columns(inputs, **checked, t_end=spec.dt, log_switches=0, threads=threads)
        return run_columns(inputs, **settings, log_switches=spec.log_switches, record_every=None,
                           threads=threads)  # fmt: skip

    return Call(
        run,
        lambda outputs: _rows(spec, where, cols, at, setting, outputs),
        lambda exc: _named(spec, exc, where, at, setting.supervisor),
    )


def _rows(spec: Spec, where: sampling.Ids, cols: dict, at, setting, outputs) -> tuple[pa.Table, pa.Table]:
    """The robots rows of one arm's run (ids, polar start, inputs, summary, bound columns) and its
    switches, as Arrow tables straight from the core's arrays (no pandas frame on the way: the
    columns and dtypes are those simulate's summary has, and a part's schema is the same)."""
    inputs, summary, log, _ = outputs
    n = len(summary["status"])
    head = {
        "robot": where.robot[at], "sample": where.sample[at], "draw": where.draw[at],
        "grid_point": where.grid_point[at], "replicate": where.replicate[at], "arm": where.arm[at],
        "supervisor": _repeat(setting.supervisor, n),
        "decouple": np.full(n, setting.decouple),
        "controller": _repeat(setting.controller, n),
    }  # fmt: skip
    polar = {k: cols[k][at] for k in POSITION if k in cols}
    row = {k: _spread(v, n) for k, v in inputs.items() if k != "c_m"}  # c_m as used is an output
    row.update({k: summary[k] for k in SUMMARY_OUTPUTS if k != "status"})
    row["status"] = pa.array(summary["status"], type=STRING)
    bounds = bound_columns(
        row, head["decouple"], spec.factor, spec.theta_tol,
        polar=setting.controller == "polar", world=spec.world is not None,
    )  # fmt: skip
    columns = {**head, **polar, **row, **bounds}
    assert len(columns) == len(head) + len(polar) + len(row) + len(bounds), "a column name twice"
    switches = {k: log[k] for k in SWITCH_COLUMNS}
    switches["robot"] = where.robot[at][switches["robot"]]
    return pa.table(columns), pa.table(switches)


# The Arrow type of a string column of a part: what pandas' str columns became through
# pa.Table.from_pandas, so parts written before and after the Arrow path have one schema.
STRING = pa.large_string()


def _repeat(text: str, n: int) -> pa.Array:
    """A string column of n copies of `text` (a take of one value: no Python string per row)."""
    return pa.array([text], type=STRING).take(np.zeros(n, dtype=np.int64))


def _spread(value: np.ndarray, n: int) -> np.ndarray:
    """An input column over the n robots: a compact one-value column spread, as simulate's frame does."""
    return value if value.shape == (n,) else np.full(n, value[0])


def _named(
    spec: Spec, exc: InvalidInputError, where: sampling.Ids, rows, supervisor: str
) -> InvalidInputError:
    message = compact_numbers(str(exc))
    if exc.row is None:  # a setting, not one robot's value
        if message.startswith("world."):  # a setting of the [world] table, named by the core
            return InvalidInputError(message, column=exc.column, value=exc.value, reason=exc.reason)
        return InvalidInputError(f"spec: {message}", column=exc.column, value=exc.value, reason=exc.reason)
    column, index = exc.column, exc.row
    robot = int(where.robot[rows][index])
    # the core's index is the row of this arm's batch: name the robot by its id, as `at` does
    message = f"{column}[{robot}] = {value_text(exc.value)}: {exc.reason}"
    what = {"column": column, "row": robot, "value": exc.value, "reason": exc.reason}
    sample, replicate = int(where.sample[rows][index]), int(where.replicate[rows][index])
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


def simulate_chunk(
    spec: Spec, start: int, stop: int, design: sampling.Design | None = None, *, threads: int | None = None
) -> tuple[pa.Table, pa.Table]:
    """The robots and switches tables of robots start..stop-1 (each arm one call of the core), as
    Arrow tables: `.to_pandas()` gives the frames `load` reads back."""
    return engine.simulate_chunk(ROBOTS, spec, start, stop, design, threads=threads)


def validate(spec: Spec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every robot of the design (or robots 0..stop-1) through the core for one step; name
    the spec key of a refusal."""
    engine.validate(ROBOTS, spec, threads=threads, stop=stop)


def plan(spec: Spec, out, *, chunk: int | None = None, threads: int | None = None) -> Plan:
    """engine.plan for robots: the directory checked and locked, the chunks left."""
    return engine.plan(ROBOTS, spec, out, chunk=chunk, threads=threads)


def write(plan: Plan, chunks, *, progress=True, stream=None) -> Store:
    """engine.write: write each (start, stop, robots, switches) as it comes, with the progress line."""
    return engine.write(plan, chunks, progress=progress, stream=stream)


def run(
    spec: Spec, out, *, chunk: int | None = None, threads: int | None = None, progress=True, stream=None
) -> Store:
    """Run (or finish) `spec` into directory `out`; returns the Store of the finished sweep."""
    return engine.run(ROBOTS, spec, out, chunk=chunk, threads=threads, progress=progress, stream=stream)


def estimate(spec: Spec, chunk: int | None = None) -> Size:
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
    chunk = default_chunk(spec) if chunk is None else chunk
    return size_of(spec.n_robots, spec.n_robots * n_steps, k * steps, seconds, robots, switches,
                   n_steps / steps, spec.log_switches, k, chunk)  # fmt: skip
