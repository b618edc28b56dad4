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
import pandas as pd

from .._simulate import simulate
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

    noun, id_column, chunk, block = "robots", "robot", 1024, 1 << 16
    claims = tuple(CLAIMS)
    dataset = Dataset

    @staticmethod
    def parse(text, *, default_name: str = "sweep") -> Spec:
        return parse_spec(text, default_name=default_name)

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
            mask = where.arm == arm
            if mask.any():
                yield _arm_call(spec, where, cols, mask, arm, setting, probe)


ROBOTS = Robots()


def _arm_call(spec: Spec, where: sampling.Ids, cols: dict, mask, arm: int, setting, probe: bool) -> Call:
    settings = spec.settings(arm)
    if probe:
        settings = {**settings, "t_end": spec.dt}

    def run(threads):
        return simulate(
            sampling.simulate_inputs(cols, mask), **settings, log_switches=0 if probe else spec.log_switches,
            threads=threads,
        )  # fmt: skip

    return Call(
        run,
        lambda result: _rows(spec, where, cols, mask, setting, result),
        lambda exc: _named(spec, exc, where, mask, setting.supervisor),
    )


def _rows(
    spec: Spec, where: sampling.Ids, cols: dict, mask, setting, result
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The robots rows of one arm's result (ids, polar start, summary, bound columns) and its switches."""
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
    switches = result.switches.copy()
    switches["robot"] = where.robot[mask][switches["robot"].to_numpy()]
    return frame, switches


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


def simulate_chunk(
    spec: Spec, start: int, stop: int, design: sampling.Design | None = None, *, threads: int | None = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The robots and switches tables of robots start..stop-1 (each arm one call to simulate)."""
    return engine.simulate_chunk(ROBOTS, spec, start, stop, design, threads=threads)


def validate(spec: Spec, *, threads: int | None = None, stop: int | None = None) -> None:
    """Run every robot of the design (or robots 0..stop-1) through the core for one step; name
    the spec key of a refusal."""
    engine.validate(ROBOTS, spec, threads=threads, stop=stop)


def plan(spec: Spec, out, *, chunk: int = 1024, threads: int | None = None) -> Plan:
    """engine.plan for robots: the directory checked and locked, the chunks left."""
    return engine.plan(ROBOTS, spec, out, chunk=chunk, threads=threads)


def write(plan: Plan, chunks, *, progress=True, stream=None) -> Store:
    """engine.write: write each (start, stop, robots, switches) as it comes, with the progress line."""
    return engine.write(plan, chunks, progress=progress, stream=stream)


def run(
    spec: Spec, out, *, chunk: int = 1024, threads: int | None = None, progress=True, stream=None
) -> Store:
    """Run (or finish) `spec` into directory `out`; returns the Store of the finished sweep."""
    return engine.run(ROBOTS, spec, out, chunk=chunk, threads=threads, progress=progress, stream=stream)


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
    return size_of(spec.n_robots, spec.n_robots * n_steps, k * steps, seconds, robots, switches,
                   n_steps / steps, spec.log_switches, k, chunk)  # fmt: skip
