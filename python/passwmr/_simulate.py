"""`simulate`: many closed-loop robots through the Rust core.

The run-wide arguments are checked here, before the core sees them, so that a wrong type is
refused rather than converted (a string "False" is truthy, 1.5 would become 1), a run that could
not end in reasonable time is refused, and an output that cannot fit in memory is refused with
its estimate instead of aborting the interpreter when an allocation fails (docs/semantics.md,
"Limits of a run").
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

from ._core import simulate as _core_simulate
from ._core import validate as _core_validate
from ._result import Result, build
from ._robots import to_columns
from ._types import Robots
from ._world import SphereWorld
from .errors import InvalidInputError, OutputTooLargeError, compact_numbers

# Steps per robot: 10^10 is about 1,000 s of one core at the measured 10 M robot-steps/s
# (docs/dask.md), and k*dt stays exact. Beyond it the core's step count saturates: a run for ever.
MAX_STEPS = 10**10
MAX_THREADS = 1024
_MAX_INT = 2**63 - 1
# bytes per row held at the peak of a run: the core's record and its numpy column, 8 bytes a value
_SUMMARY_BYTES, _SWITCH_BYTES, _STATE_BYTES = 2 * 8 * 60, 2 * 8 * 12, 2 * 8 * 11
_CHECK_ABOVE = 1 << 26  # outputs below 64 MB are not checked against the memory available


def simulate(
    robots: Robots,
    *,
    dt: float = 1e-3,
    t_end: float = 30.0,
    supervisor: str = "theorem",
    decouple: bool = True,
    log_switches: int = 64,
    record_every: int | None = None,
    threads: int | None = None,
    controller: str = "switching",
    world: SphereWorld | None = None,
    switching: str = "grid",
) -> Result:
    """Integrate every robot of `robots` under the control law (6) and the chosen supervisor.

    `robots` is a DataFrame, or a mapping of column to a scalar or a 1-D array (scalars
    broadcast); see `passwmr.COLUMNS` and `passwmr.DEFAULTS`. A DataFrame's index is the index
    of the summary. `supervisor` is "theorem" (conditions 1)-3) of Theorem 1 plus the dwell tau_d),
    "dwell" (condition 3) and the dwell, as in the paper's simulations), "strict" ("theorem" plus
    condition 4): kappa_v + phi_v below phi_v at the last switch) or "rotating" (no switch:
    theta_ref turns at the column omega_r until in L, then halts on theta1 + 2 pi n; the rotating
    submanifold of Sec. IV). `threads=None` uses
    every core; the results do not depend on it. `controller="polar"` runs the baseline (a polar
    posture law with an inner velocity loop) instead of the switching law.
    `world=SphereWorld(...)` adds circular obstacles: the navigation potential is then Rimon and
    Koditschek's, and a robot that leaves the free space ends with status "collided".
    `switching="grid"` (the default) switches and takes t_enter at the step's end (a sampled-data
    supervisor running every dt); `"event"` switches at the instant inside the step where the
    supervisor's conditions come to hold and takes t_enter at the crossing of the level set
    (docs/semantics.md, "Switching instants", says why grid is the default for now).
    docs/semantics.md defines every output column and the robustness options (estimates, torque
    limit, sensor noise, sampled-data control); the run takes n_steps = round(t_end/dt) steps, so
    it ends at n_steps*dt, and its limits are in "Limits of a run" there.
    """
    columns, summary, switches, trajectory = run_columns(
        robots, dt=dt, t_end=t_end, supervisor=supervisor, decouple=decouple, log_switches=log_switches,
        record_every=record_every, threads=threads, controller=controller, world=world, switching=switching,
    )  # fmt: skip
    result = build(columns, summary, switches, trajectory, handed_over=True)
    if hasattr(robots, "index") and hasattr(robots, "columns"):  # a DataFrame: keep its index
        result.summary.index = robots.index.copy()
    return result


def run_columns(
    robots,
    *,
    dt,
    t_end,
    supervisor,
    decouple,
    log_switches,
    record_every,
    threads,
    controller,
    world,
    switching="grid",
) -> tuple[dict, dict, dict, dict | None]:
    """`simulate` without its result frames: the input columns (to_columns, compact) and the core's
    summary, switches and trajectory dictionaries of numpy arrays (the status a list of str). The
    sweep hands these to Arrow itself: a frame per call cost more than the core on short horizons."""
    args = settings(dt, t_end, decouple, log_switches, record_every, threads)
    columns = to_columns(robots, compact=True)
    n = max(len(v) for v in columns.values())
    check_output(
        n, args["n_steps"], args["log_switches"], args["record_every"], columns["tau_d"], args["dt"],
        summary=_SUMMARY_BYTES,
    )  # fmt: skip
    with core_errors():
        summary, switches, trajectory = _core_simulate(
            columns, args["dt"], args["t_end"], str(supervisor), args["decouple"],
            args["log_switches"], args["record_every"], args["threads"], str(controller),
            None if world is None else world.as_dict(), str(switching),
        )  # fmt: skip
    return columns, summary, switches, trajectory


def validate_columns(
    robots, *, dt, t_end, supervisor, log_switches, threads, controller, world, switching="grid"
) -> None:
    """Refuse what `simulate` would refuse of these robots and settings, without running them (the
    core's own checks: the columns, the settings, the step guard, the bound (15))."""
    args = settings(dt, t_end, True, log_switches, None, threads)
    with core_errors():
        _core_validate(
            to_columns(robots, compact=True), args["dt"], args["t_end"], str(supervisor),
            args["log_switches"], None, args["threads"], controller=str(controller),
            world=None if world is None else world.as_dict(), switching=str(switching),
        )  # fmt: skip


class core_errors:
    """Re-raise the core's InvalidInputError with its numbers written compactly (the same object,
    so any attribute it carries stays)."""

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, traceback):
        if isinstance(exc, InvalidInputError) and exc.args:
            exc.args = (compact_numbers(str(exc.args[0])), *exc.args[1:])
        return False


def settings(dt, t_end, decouple, log_switches, record_every, threads) -> dict:
    """The run-wide arguments checked and converted, and n_steps; shared with simulate_team."""
    dt, t_end = real("dt", dt), real("t_end", t_end)
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidInputError(f"dt = {_shown(dt)}: the step must be finite and > 0")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InvalidInputError(f"t_end = {_shown(t_end)}: the horizon must be finite and > 0")
    steps = t_end / dt
    if not steps < MAX_STEPS + 0.5:
        raise InvalidInputError(
            f"t_end = {t_end!r}, dt = {dt!r}: {steps:.3g} steps per robot, more than the limit of"
            f" {MAX_STEPS:.0e} (docs/semantics.md, Limits of a run)"
        )
    if not isinstance(decouple, (bool, np.bool_)):
        raise InvalidInputError(f"decouple = {decouple!r}: expected True or False")
    return {
        "dt": dt,
        "t_end": t_end,
        "n_steps": math.floor(steps + 0.5),
        "decouple": bool(decouple),
        "log_switches": integer("log_switches", log_switches, 0, _MAX_INT),
        "record_every": None if record_every is None else integer("record_every", record_every, 1, _MAX_INT),
        "threads": None if threads is None else integer("threads", threads, 1, MAX_THREADS),
    }


def real(name: str, value) -> float:
    """A real number given as one: a string, a boolean or a complex number is refused."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidInputError(f"{name} = {value!r}: expected a number, got {type(value).__name__}")
    return float(value)


def integer(name: str, value, low: int, high: int) -> int:
    """A whole number in [low, high]; a float is accepted only if it is integral (64.0)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidInputError(f"{name} = {value!r}: expected an integer, got {type(value).__name__}")
    if not isinstance(value, numbers.Integral):
        if not (math.isfinite(value) and value == int(value)):
            raise InvalidInputError(f"{name} = {value!r}: expected an integer")
    value = int(value)
    if value < low:
        raise InvalidInputError(f"{name} = {value}: must be >= {low}")
    if value > high:
        shown = value if value < 10**15 else f"{value:.4g}"  # a huge one in four digits
        raise InvalidInputError(f"{name} = {shown}: must be <= {high}")
    return value


def _shown(x: float) -> str:
    return "NaN" if math.isnan(x) else repr(x)


def check_output(n, n_steps, log_switches, record_every, tau_d, dt, *, summary, states=0) -> None:
    """Refuse a run whose output cannot fit in the memory available, giving the estimate.

    Upper bounds, per robot: the summary; `min(log_switches, n_steps / max(n_d, 1))` switches
    (the dwell n_d spaces them); `n_steps // record_every + 1` states of the trajectory. `states`
    adds rows of the same size per recorded step (a team's centroid rows)."""
    with np.errstate(invalid="ignore", over="ignore"):
        n_d = np.floor(np.asarray(tau_d, dtype=np.float64) / dt + 0.5)
    n_d = np.where(n_d >= 1.0, n_d, 1.0)  # NaN too: the core refuses it later, by name
    per_robot = np.minimum(float(log_switches), float(n_steps) // n_d)
    switch_rows = float(per_robot.sum()) * (n if per_robot.size == 1 else 1)
    state_rows = 0.0 if record_every is None else (n + states) * (n_steps // record_every + 1.0)
    parts = {
        "summary": n * summary,
        f"switch log (log_switches = {log_switches})": switch_rows * _SWITCH_BYTES,
        f"trajectory (record_every = {record_every})": state_rows * _STATE_BYTES,
    }
    total = sum(parts.values())
    if total < _CHECK_ABOVE:
        return
    free = available_memory()
    if free is None or total <= free:
        return
    detail = ", ".join(f"{k} {size(v)}" for k, v in parts.items() if v)
    raise OutputTooLargeError(
        f"the output of {n} robots over {n_steps} steps could take {size(total)} ({detail}), more than"
        f" the {size(free)} of memory available; run fewer robots per call, a smaller log_switches or"
        " a larger record_every"
    )


def available_memory() -> int | None:
    """Bytes this process can still allocate, as far as Linux tells: the least of MemAvailable,
    the cgroup's limit less its use, and the address-space limit (ulimit -v) less what is mapped."""
    out = []
    meminfo = _read_fields("/proc/meminfo")
    if "MemAvailable" in meminfo:
        out.append(meminfo["MemAvailable"])
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            limit = f.read().strip()
        if limit != "max":
            with open("/sys/fs/cgroup/memory.current") as f:
                out.append(int(limit) - int(f.read()))
    except (OSError, ValueError):
        pass
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            out.append(soft - _read_fields(f"/proc/{os.getpid()}/status").get("VmSize", 0))
    except (ImportError, OSError, ValueError):
        pass
    return max(min(out), 0) if out else None


def _read_fields(path: str) -> dict[str, int]:
    """`Name: value kB` lines as bytes."""
    out = {}
    try:
        with open(path) as f:
            for line in f:
                name, _, rest = line.partition(":")
                words = rest.split()
                if len(words) == 2 and words[1] == "kB" and words[0].isdigit():
                    out[name] = int(words[0]) * 1024
    except OSError:
        pass
    return out


def size(n: float) -> str:
    """Bytes, short: 1.5 GB."""
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"
