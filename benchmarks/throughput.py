"""Throughput of passwmr against what a user would write instead (issues 6 and 16).

On one problem (16,384 robots with random gains, theta_2 and initial conditions, the "theorem"
supervisor, dt = 1e-3, 10 s, summary outputs only) it times passwmr, a numba kernel
(benchmarks/numba_kernel.py: @njit(parallel=True) with prange over robots, scalar math) and numpy
(passwmr.reference.simulate, the reference integrator, which is vectorized over robots), checks that
the three agree on every robot's switch count and final state, and measures thread scaling, the cost
per robot-step from 10^3 to 10^6 robots, the peak RSS of 10^6 robots and the Python overhead of one
call. That is the "gentle" workload. The workloads users run (benchmarks/workloads.py) follow, each
against a numba kernel of the same algorithm and compared robot for robot: "main" (the default
sweep's own robots, both supervisors, 30 s), "team" (fig6-like teams of 4 and 16, chain and complete
graphs) and "noise" (the robustness-noise sweep's robots, the same SplitMix64 noise streams).

    python benchmarks/throughput.py                  # every workload, about 10 minutes on 2 cores
    python benchmarks/throughput.py --workload main  # one workload (repeat the option for more)
    python benchmarks/throughput.py --size tiny      # tiny sizes, one run each: agreement, no timing claims
    python benchmarks/throughput.py --quick          # the gentle agreement only (CI)
    python benchmarks/throughput.py --json out.json  # also write the results
    python benchmarks/throughput.py --switching event # time passwmr with located switches (default: grid)

passwmr is timed with switching="grid" (simulate's default) unless --switching event; the numba
kernel switches on the grid, so every agreement check runs passwmr on the grid.

Every workload ends with a line `summary: workload=NAME key=value ...` (ns per robot-step: medians).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import passwmr
from passwmr import reference

sys.path.insert(0, str(Path(__file__).resolve().parent))  # numba_kernel.py beside this file
import workloads

DT = 1e-3
STATE = ("x", "y", "theta", "v", "w")
# Summary columns that must be equal (NaN equal to NaN), not merely close.
EXACT = ("n_switch", "n_switch_inside", "sigma", "t_last_switch", "t_enter", "status")
TOLERANCE = 1e-9  # on the final state; passwmr's sin/cos is its own polynomial, a few ulp from libm's
# The control effort, the sum of |u|^2 dt, is compared relative to its size (it reaches a few hundred here).
EFFORT_TOLERANCE = 1e-9


def robots(n: int, seed: int = 2024) -> dict[str, np.ndarray]:
    """n robots with random initial conditions, gains and theta_2, as float64 columns of passwmr.

    The plant has d > 0 so that the Coriolis terms and their decoupling in (6) act; every robot has
    a positive bound (15) on c_m, so the "theorem" supervisor accepts it.
    """
    rng = np.random.default_rng(seed)
    radius, bearing = rng.uniform(0.3, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    random = {
        "x0": radius * np.cos(bearing),
        "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "v0": rng.uniform(-0.5, 0.5, n),
        "w0": rng.uniform(-1.0, 1.0, n),
        "sigma0": rng.choice([1.0, 2.0], n),
        "b": rng.uniform(0.5, 4.0, n),
        "k_v": rng.uniform(0.5, 3.0, n),
        "b_w": rng.uniform(0.5, 3.0, n),
        "k_w": rng.uniform(0.5, 5.0, n),
        "theta2": rng.uniform(0.9, 2.2, n),
    }
    fixed = {"d": 0.2, "delta_o": 0.2, "delta_m": 0.02, "tau_d": 0.05}
    columns = {name: np.full(n, value) for name, value in passwmr.DEFAULTS.items()}
    columns.update({name: np.full(n, value) for name, value in fixed.items()})
    columns.update(random)
    return columns


def subset(columns: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    return {name: np.ascontiguousarray(col[:n]) for name, col in columns.items()}


# -- the three implementations, each returning the summary columns that are compared ----------------


# simulate's `switching` in the timed passwmr runs (--switching). The numba kernel switches on the
# grid (t_k), so the agreement with it and with numpy is always taken on passwmr's grid runs.
SWITCHING = "grid"  # simulate's default; main() sets it from --switching


def run_passwmr(columns, t_end, threads=None, switching=None):
    result = passwmr.simulate(columns, dt=DT, t_end=t_end, supervisor="theorem", log_switches=0,
                              threads=threads, switching=switching or SWITCHING)  # fmt: skip
    return {name: result.summary[name].to_numpy() for name in (*STATE, *EXACT, "effort")}


def run_numpy(columns, t_end):
    result = reference.simulate(columns, dt=DT, t_end=t_end, supervisor="theorem", log_switches=0,
                                switching="grid")  # fmt: skip
    return {name: result.summary[name].to_numpy() for name in (*STATE, *EXACT, "effort")}


def run_numba(columns, t_end):
    import numba_kernel  # here, not at the top: the RSS child must not load numba

    return numba_kernel.simulate(columns, dt=DT, t_end=t_end)


def timed(fn, repeats: int):
    """(best wall time over `repeats` calls, every time, the last result)."""
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), times, out


def ns_per_step(seconds: float, n_robots: int, t_end: float) -> float:
    return seconds / (n_robots * math.floor(t_end / DT + 0.5)) * 1e9


# -- agreement ------------------------------------------------------------------------------------------


def compare(a: dict, b: dict, n: int) -> dict:
    """How the first n robots of two runs differ: mismatches per exact column and the state deviation."""
    mismatches = {}
    for name in EXACT:
        x, y = np.asarray(a[name][:n]), np.asarray(b[name][:n])
        if x.dtype.kind == "f" or y.dtype.kind == "f":
            same = (x == y) | (np.isnan(x.astype(float)) & np.isnan(y.astype(float)))
        else:
            same = x.astype(str) == y.astype(str) if name == "status" else x == y
        bad = np.flatnonzero(~same)
        if bad.size:
            mismatches[name] = {"count": int(bad.size), "robots": bad[:10].tolist()}
    deviation = max(float(np.max(np.abs(np.asarray(a[c][:n], float) - np.asarray(b[c][:n], float))))
                    for c in STATE)  # fmt: skip
    ea, eb = np.asarray(a["effort"][:n], float), np.asarray(b["effort"][:n], float)
    effort = float(np.max(np.abs(ea - eb) / np.maximum(np.abs(eb), 1e-300)))
    return {"robots": n, "mismatches": mismatches, "max_state_deviation": deviation,
            "max_effort_rel_deviation": effort}  # fmt: skip


def agreement(core, numba, numpy, n_numba: int, n_numpy: int) -> tuple[bool, str, dict]:
    """Whether the three agree (exact summary columns equal, states within TOLERANCE), and the line."""
    pairs = {"passwmr-numba": compare(core, numba, n_numba), "passwmr-numpy": compare(core, numpy, n_numpy),
             "numpy-numba": compare(numpy, numba, n_numpy)}  # fmt: skip
    switches = int(np.sum(core["n_switch"][:n_numba]))
    ok = switches > 0 and all(not p["mismatches"] and p["max_state_deviation"] <= TOLERANCE
                              and p["max_effort_rel_deviation"] <= EFFORT_TOLERANCE
                              for p in pairs.values())  # fmt: skip
    devs = ", ".join(f"{k} {p['max_state_deviation']:.1e}" for k, p in pairs.items())
    efforts = ", ".join(f"{k} {p['max_effort_rel_deviation']:.1e}" for k, p in pairs.items())
    if ok:
        line = (f"agreement: OK: every robot's switch count equal ({switches} switches in all), and its "
                f"n_switch_inside, t_last_switch, t_enter, sigma and status (passwmr = numba on {n_numba} "
                f"robots, = numpy on {n_numpy}); final states within {TOLERANCE:g} "
                f"(max |diff| {devs}); effort within {EFFORT_TOLERANCE:g} relative ({efforts})")  # fmt: skip
    else:
        bad = {k: p["mismatches"] for k, p in pairs.items() if p["mismatches"]}
        line = (f"agreement: FAILED ({switches} switches in all): mismatches {bad}; "
                f"max |state diff| {devs} (tolerance {TOLERANCE:g}); max relative effort diff {efforts} "
                f"(tolerance {EFFORT_TOLERANCE:g})")  # fmt: skip
    return ok, line, {"ok": ok, "switches": switches, **pairs}


# -- the machine ----------------------------------------------------------------------------------------


def machine() -> dict:
    """CPU model, core counts, and the kernel passwmr picks (as rust/core/src/batch.rs Kernel::detect
    does: PASSWMR_KERNEL if this CPU has it, else the widest; the module does not report its choice)."""
    model, flags = None, None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model is None:
                model = value.strip()
            elif key.strip() == "flags" and flags is None:
                flags = set(value.split())
    except OSError:
        pass
    model, flags = model or platform.processor() or "unknown", flags or set()
    available = ["baseline"] + [k for k, flag in (("avx2", "avx2"), ("avx512", "avx512f")) if flag in flags]
    wanted = os.environ.get("PASSWMR_KERNEL")
    kernel = wanted if wanted in available else available[-1]
    how = "forced by PASSWMR_KERNEL" if wanted in available else "the widest available"
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": model, "logical_cpus": os.cpu_count(), "usable_cpus": usable, "kernel": kernel,
            "kernel_choice": how, "kernels_available": available, "python": platform.python_version(),
            "numpy": np.__version__, "passwmr": passwmr.__version__}  # fmt: skip


def load_average() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


# -- the measurements beyond the main problem -------------------------------------------------------


# Linux copies a process's peak RSS into the children it forks, and ru_maxrss keeps it across exec: a
# child of this (by then large) process would report at least this process's peak. So a small launcher,
# started afresh, starts the measured child and reports the child's ru_maxrss from wait4.
_LAUNCHER = """import json, os, subprocess, sys
child = subprocess.Popen(sys.argv[1:])
_, status, usage = os.wait4(child.pid, 0)
print(json.dumps({"exit": os.waitstatus_to_exitcode(status), "ru_maxrss_kib": usage.ru_maxrss}))
"""


def peak_rss_child(n: int, t_end: float) -> dict:
    """Peak RSS (ru_maxrss of the child, from wait4) of a fresh process simulating n robots."""
    child = [sys.executable, __file__, "--rss-child", str(n), str(t_end)]
    command = [sys.executable, "-S", "-c", _LAUNCHER, *child]
    lines = subprocess.run(command, capture_output=True, text=True, check=True).stdout.splitlines()
    child, launcher = json.loads(lines[-2]), json.loads(lines[-1])
    if launcher["exit"] != 0:
        raise RuntimeError(f"the RSS child exited with {launcher['exit']}")
    return {"robots": n, "t_end": t_end, "peak_rss_mib": launcher["ru_maxrss_kib"] / 1024, **child}


def rss_child(n: int, t_end: float) -> None:
    """The measured child: build n robots, simulate them, and say what its own counters saw.

    Constant columns are passed as scalars, as a user passes them (the core takes them once).
    """
    columns = {k: v if np.ptp(v) else float(v[0]) for k, v in robots(n).items()}
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    passwmr.simulate(columns, dt=DT, t_end=t_end, supervisor="theorem", log_switches=0)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"rss_before_simulate_mib": before, "self_ru_maxrss_mib": after}))


def median_ms(fn, calls: int) -> tuple[float, float, float]:
    """(median, min, 90th percentile) wall time of fn() in ms over `calls` calls, after a warm-up."""
    for _ in range(50):
        fn()
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3, min(times) * 1e3, float(np.percentile(times, 90)) * 1e3


def call_overhead(calls: int = 2000) -> dict:
    """simulate() for 1 robot and 1 step, in ms: the whole call, and its native part and its pandas part
    (through the private passwmr._core and passwmr._result, to say where the time goes)."""
    from passwmr import _core, _result
    from passwmr._robots import to_columns

    one = {"x0": 1.0, "y0": 0.5, "theta0": 0.3}
    columns = to_columns(one)
    native = _core.simulate(columns, DT, DT, "theorem", True, 64, None, None)
    out = {}
    for threads in (None, 1):
        out[f"simulate threads={threads}"] = median_ms(
            lambda t=threads: passwmr.simulate(one, dt=DT, t_end=DT, threads=t), calls
        )
        out[f"_core.simulate threads={threads}"] = median_ms(
            lambda t=threads: _core.simulate(columns, DT, DT, "theorem", True, 64, None, t), calls
        )
    out["_result.build"] = median_ms(lambda: _result.build(columns, *native), calls)
    return out


def per_kernel(columns, t_end: float, kernels: list[str]) -> dict:
    """ns per robot-step of each available kernel (PASSWMR_KERNEL, which the core reads at each call),
    and whether their summaries are bit-identical, as the core promises."""
    saved, out, first = os.environ.get("PASSWMR_KERNEL"), {}, None
    try:
        for kernel in kernels:
            os.environ["PASSWMR_KERNEL"] = kernel
            best, _, res = timed(lambda: run_passwmr(columns, t_end), 2)
            same = first is None or all(np.array_equal(res[c], first[c]) for c in (*STATE, "n_switch"))
            first = first or res
            out[kernel] = {"ns_per_robot_step": ns_per_step(best, len(columns["x0"]), t_end),
                           "bit_identical": bool(same)}  # fmt: skip
    finally:
        if saved is None:
            os.environ.pop("PASSWMR_KERNEL", None)
        else:
            os.environ["PASSWMR_KERNEL"] = saved
    return out


# -- the two modes ------------------------------------------------------------------------------------


def warm_numba() -> float:
    start = time.perf_counter()
    run_numba(robots(4), 10 * DT)  # compiles the kernel; excluded from its timing
    return time.perf_counter() - start


def warm_workloads() -> float:
    """Compile every numba kernel the workloads use (both supervisors, noisy and not, teams)."""
    start = time.perf_counter()
    warm_numba()
    small = robots(4)
    numba_kernel = __import__("numba_kernel")
    numba_kernel.simulate(small, dt=DT, t_end=10 * DT, supervisor="dwell")
    numba_kernel.simulate({**small, "noise_x": np.full(4, 1e-3)}, dt=DT, t_end=10 * DT)
    workloads.run_team_numba(workloads.teams(2, 4, "chain"), "chain", 10 * DT, DT)
    return time.perf_counter() - start


def quick(results: dict) -> bool:
    n, t_end = 256, 5.0
    columns = robots(n)
    results["numba_compile_s"] = warm_numba()
    core, numba = run_passwmr(columns, t_end, switching="grid"), run_numba(columns, t_end)
    numpy = run_numpy(columns, t_end)
    ok, line, detail = agreement(core, numba, numpy, n, n)
    results["problem"] = {"robots": n, "t_end": t_end, "dt": DT, "supervisor": "theorem"}
    results["agreement"] = detail
    print(f"quick: {n} robots, theorem supervisor, dt = {DT:g}, t_end = {t_end:g} s (no timing)")
    print(line)
    return ok


def full(results: dict, n: int, t_end: float, n_numpy: int) -> bool:
    columns = robots(n)
    steps = math.floor(t_end / DT + 0.5)
    results["problem"] = {"robots": n, "t_end": t_end, "dt": DT, "steps": steps, "supervisor": "theorem",
                          "log_switches": 0, "numpy_robots": n_numpy}  # fmt: skip
    print(f"problem: {n} robots, theorem supervisor, dt = {DT:g}, t_end = {t_end:g} s ({steps} steps), "
          f"log_switches = 0, switching = {SWITCHING!r}; times are the best of the runs shown")  # fmt: skip

    import numba

    # First, while this process is small (see _LAUNCHER).
    rss = peak_rss_child(10**6, 0.1)
    results["rss"] = rss
    print(
        f"peak RSS of a child simulating {rss['robots']} robots (log_switches=0, t_end = {rss['t_end']:g} "
        f"s): {rss['peak_rss_mib']:.0f} MiB ({rss['rss_before_simulate_mib']:.0f} MiB before simulate())"
    )

    compile_s = warm_numba()
    rows = {}
    t_none, times, core = timed(lambda: run_passwmr(columns, t_end), 3)
    rows["passwmr threads=None"] = (n, t_none, times)
    t_one, times, core_1 = timed(lambda: run_passwmr(columns, t_end, threads=1), 3)
    rows["passwmr threads=1"] = (n, t_one, times)
    if passwmr_pool_size() != 2:
        t_two, times, _ = timed(lambda: run_passwmr(columns, t_end, threads=2), 3)
        rows["passwmr threads=2"] = (n, t_two, times)
    else:
        t_two = t_none
    t_numba, times, numba_out = timed(lambda: run_numba(columns, t_end), 3)
    rows[f"numba prange ({numba.get_num_threads()} threads)"] = (n, t_numba, times)
    small = subset(columns, n_numpy)
    t_numpy, times, numpy_out = timed(lambda: run_numpy(small, t_end), 1)
    rows["numpy (passwmr.reference)"] = (n_numpy, t_numpy, times)

    print(f"{'':30s} {'robots':>7s} {'best [s]':>9s} {'ns/robot-step':>14s}  runs [s]")
    table = {}
    for name, (robots_n, best, times) in rows.items():
        ns = ns_per_step(best, robots_n, t_end)
        table[name] = {"robots": robots_n, "best_s": best, "times_s": times, "ns_per_robot_step": ns}
        print(f"{name:30s} {robots_n:7d} {best:9.3f} {ns:14.2f}  {' '.join(f'{t:.2f}' for t in times)}")
    print(f"numba JIT compile {compile_s:.1f} s, excluded (warm-up on 4 robots); numba threading layer "
          f"{numba.threading_layer()}")  # fmt: skip
    ns_core = table["passwmr threads=None"]["ns_per_robot_step"]
    vs_numba = table[next(k for k in table if k.startswith("numba"))]["ns_per_robot_step"] / ns_core
    vs_numpy = table["numpy (passwmr.reference)"]["ns_per_robot_step"] / ns_core
    scaling = t_one / t_two
    print(f"ratios (ns per robot-step): numba/passwmr = {vs_numba:.2f}, numpy/passwmr = {vs_numpy:.1f} "
          f"(passwmr {vs_numba:.2f}x and {vs_numpy:.1f}x faster)")  # fmt: skip
    print(f"threads 1 -> 2: {scaling:.2f}x")
    results.update(numba_compile_s=compile_s, timings=table, numba_over_passwmr=vs_numba,
                   numpy_over_passwmr=vs_numpy, speedup_1_to_2_threads=scaling)  # fmt: skip
    medians = {k: ns_per_step(statistics.median(v["times_s"]), v["robots"], t_end) for k, v in table.items()}
    numba_key = next(k for k in table if k.startswith("numba"))
    gentle = {"robots": n, "steps": steps, "passwmr_2t_ns": medians["passwmr threads=None"],
              "passwmr_1t_ns": medians["passwmr threads=1"], "numba_ns": medians[numba_key]}  # fmt: skip
    gentle["numba_over_passwmr"] = gentle["numba_ns"] / gentle["passwmr_2t_ns"]
    results.setdefault("workloads", {})["gentle"] = gentle
    print_summary("gentle", gentle)

    grid = core if SWITCHING == "grid" else run_passwmr(columns, t_end, switching="grid")
    ok, line, detail = agreement(grid, numba_out, numpy_out, n, n_numpy)
    same_threads = all(np.array_equal(core[c], core_1[c]) for c in (*STATE, "n_switch"))
    results["agreement"] = {**detail, "passwmr_threads_bit_identical": same_threads}
    print(line)
    print(f"passwmr threads=1 and threads=None bit-identical: {'yes' if same_threads else 'NO'}")

    kernels = per_kernel(columns, 1.0, machine()["kernels_available"])
    results["kernels"] = kernels
    identical = "yes" if all(v["bit_identical"] for v in kernels.values()) else "NO"
    each = ", ".join(f"{k} {v['ns_per_robot_step']:.2f} ns" for k, v in kernels.items())
    print(f"passwmr kernels (PASSWMR_KERNEL, t_end = 1 s): {each}; bit-identical: {identical}")

    # A call also costs a fixed time per robot (validation, building the robots and the result table):
    # measured apart with one step, and amortized over 2,000 steps in the per-step figures.
    sweep_t = 2.0
    sweep, fixed = {}, {}
    for size in (10**3, 10**4, 10**5, 10**6):
        cols = robots(size)
        repeats = min(100, max(3, math.ceil(2e8 / (size * sweep_t / DT))))
        best, _, _ = timed(lambda cols=cols: run_passwmr(cols, sweep_t), repeats)
        sweep[size] = ns_per_step(best, size, sweep_t)
        one_step, _, _ = timed(lambda cols=cols: run_passwmr(cols, DT), repeats)
        fixed[size] = one_step / size * 1e6
    spread = max(sweep.values()) / min(sweep.values()) - 1
    results["sizes"] = {"t_end": sweep_t, "ns_per_robot_step": sweep, "spread": spread,
                        "fixed_us_per_robot": fixed}  # fmt: skip
    print(
        f"ns per robot-step by robots (t_end = {sweep_t:g} s, threads=None): "
        + ", ".join(f"{s:.0e} {v:.2f}" for s, v in sweep.items())
        + f"; spread (max/min - 1) {spread:.1%}"
    )
    print("fixed cost of a call per robot (t_end = dt, one step) [us]: "
          + ", ".join(f"{s:.0e} {v:.2f}" for s, v in fixed.items()))  # fmt: skip

    overhead = call_overhead()
    results["overhead_ms"] = {
        k: dict(zip(("median", "min", "p90"), v, strict=True)) for k, v in overhead.items()
    }
    print("simulate() for 1 robot, 1 step, over 2000 calls [ms]:  median      min      p90")
    for name, (median, best, p90) in overhead.items():
        print(f"    {name:42s} {median:8.3f} {best:8.3f} {p90:8.3f}")
    return ok


def passwmr_pool_size() -> int:
    """Threads of rayon's global pool: RAYON_NUM_THREADS, else the CPUs this process may use."""
    env = os.environ.get("RAYON_NUM_THREADS", "")
    return int(env) if env.isdigit() and int(env) > 0 else machine()["usable_cpus"]


# -- the workloads users run (issue 16) --------------------------------------------------------------

# Sizes of each workload: robots (teams: robots per graph and team size), horizon (None: the spec's), and
# the gentle robots timed for the main job's ratio when the gentle workload itself does not run.
SIZES = {
    "full": {"main": 8192, "noise": 2048, "team": 1024, "team_t_end": 20.0, "gentle": (16384, 10.0)},
    "small": {"main": 2048, "noise": 512, "team": 256, "team_t_end": 20.0, "gentle": (4096, 10.0)},
    "tiny": {"main": 128, "noise": 128, "team": 64, "team_t_end": 10.0, "gentle": (256, 1.0)},
}


EARLY = 5.0  # s: the main job's split is also timed over this first part of the horizon


def timed_median(fn, repeats: int):
    """(median wall time over `repeats` calls, every time, the last result)."""
    _, times, out = timed(fn, repeats)
    return statistics.median(times), times, out


def print_summary(name: str, values: dict) -> None:
    """The machine-readable line of a workload: `summary: workload=NAME key=value ...` (load: the
    1-minute load average at its end)."""
    values = {**values, "switching": SWITCHING, "load": os.getloadavg()[0]}
    parts = [f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in values.items()]
    print(f"summary: workload={name} " + " ".join(parts))


def print_row(label: str, median: float, times, robot_steps: int) -> float:
    ns = median / robot_steps * 1e9
    print(f"    {label:34s} median {median:8.3f} s {ns:9.2f} ns/robot-step   runs "
          + " ".join(f"{t:.2f}" for t in times))  # fmt: skip
    return ns


def three_ways(run_core, run_numba, robot_steps: int, repeats: int) -> tuple[dict, dict, dict]:
    """passwmr on 2 threads and on 1, and numba: the medians (ns per robot-step) and the last outputs."""
    import numba

    out, ns = {}, {}
    numba_label = f"numba prange ({numba.get_num_threads()} threads)"
    for label, key, fn in (("passwmr threads=2", "passwmr_2t_ns", lambda: run_core(2)),
                           ("passwmr threads=1", "passwmr_1t_ns", lambda: run_core(1)),
                           (numba_label, "numba_ns", run_numba)):  # fmt: skip
        median, times, out[key] = timed_median(fn, repeats)
        ns[key] = print_row(label, median, times, robot_steps)
    ns["numba_over_passwmr"] = ns["numba_ns"] / ns["passwmr_2t_ns"]
    ns["speedup_1_to_2_threads"] = ns["passwmr_1t_ns"] / ns["passwmr_2t_ns"]
    same = all(np.array_equal(out["passwmr_2t_ns"][c], out["passwmr_1t_ns"][c]) for c in workloads.STATE)
    return ns, out, {"threads_bit_identical": bool(same)}


def gentle_reference(size: str, repeats: int) -> float:
    """ns per robot-step of the gentle robots on passwmr, 2 threads (median), for the main job's ratio."""
    n, t_end = SIZES[size]["gentle"]
    columns = robots(n)
    median, _, _ = timed_median(lambda: run_passwmr(columns, t_end, threads=2), repeats)
    return ns_per_step(median, n, t_end)


def grid_run(arms, timed_out: dict) -> dict:
    """passwmr's outputs on the grid, for the agreement with numba: the timed run's if it was on it."""
    return timed_out if SWITCHING == "grid" else workloads.run_arms(arms, threads=2, switching="grid")


def workload_main(results: dict, size: str, repeats: int, gentle_ns: float | None) -> bool:
    spec, arms = workloads.sweep_arms("default.toml", SIZES[size]["main"])
    n = sum(len(a[0]["x0"]) for a in arms)
    steps = math.floor(spec.t_end / spec.dt + 0.5)
    per_arm = ", ".join(f"{len(a[0]['x0'])} {a[1]['supervisor']}" for a in arms)
    print(f"workload main: the default sweep's robots 0..{n - 1} (sweeps/default.toml through "
          f"passwmr.sweep.sampling: {per_arm}), dt = {spec.dt:g}, {spec.t_end:g} s ({steps} steps), "
          f"log_switches = {spec.log_switches}; {repeats} runs each, medians")  # fmt: skip
    ns, out, extra = three_ways(lambda t: workloads.run_arms(arms, threads=t, switching=SWITCHING),
                                lambda: workloads.run_arms_numba(arms), n * steps, repeats)  # fmt: skip
    detail = workloads.compare(grid_run(arms, out["passwmr_2t_ns"]), out["numba_ns"])
    print("    " + workloads.describe(detail))

    # The split: robots with a state component decayed below 1e-154 (subnormal squares) by the
    # end, and the rest; each over the spec's horizon and over its first EARLY s, when no robot is there
    # yet, so that what differs between the horizons is the late steps.
    decayed = workloads.decayed(out["passwmr_2t_ns"], arms)
    split = {"decayed_fraction": float(decayed.mean())}
    early_steps = math.floor(EARLY / spec.dt + 0.5)
    for name, keep in (("decayed", decayed), ("rest", ~decayed)):
        part = workloads.subset_arms(arms, keep)
        if not part:
            continue
        early = [(inputs, {**settings, "t_end": EARLY}) for inputs, settings in part]
        m = int(keep.sum())
        for tag, runs, work in (("", part, m * steps), (f"first {EARLY:g} s ", early, m * early_steps)):
            core_t, core_times, _ = timed_median(
                lambda p=runs: workloads.run_arms(p, threads=2, switching=SWITCHING), repeats
            )
            numba_t, numba_times, _ = timed_median(lambda p=runs: workloads.run_arms_numba(p), repeats)
            label, key = f"{name} ({m} robots) {tag}", f"{name}_{'early_' if tag else ''}"
            split[f"{key}passwmr_2t_ns"] = print_row(f"{label}passwmr threads=2", core_t, core_times, work)
            split[f"{key}numba_ns"] = print_row(f"{label}numba", numba_t, numba_times, work)
    print(f"    {split['decayed_fraction']:.1%} of the robots end with a state component below "
          f"{workloads.SUBNORMAL_SQUARE:g} (x - x_d, y - y_d, theta - theta_sigma, v, w)")  # fmt: skip

    summary = {"robots": n, "steps": steps, **ns}
    if gentle_ns is not None:
        summary["gentle_passwmr_2t_ns"] = gentle_ns
        summary["over_gentle"] = ns["passwmr_2t_ns"] / gentle_ns
    summary.update(split)
    summary["agreement"] = "OK" if detail["ok"] else "FAILED"
    results.setdefault("workloads", {})["main"] = {**summary, **extra, "split": split, "agreement": detail}
    print_summary("main", summary)
    return detail["ok"]


def workload_team(results: dict, size: str, repeats: int) -> bool:
    rows, t_end = SIZES[size]["team"], SIZES[size]["team_t_end"]
    steps = math.floor(t_end / DT + 0.5)
    print(f"workload team: fig6-like teams (benchmarks/workloads.py teams), {rows} robots per configuration, "
          f"theorem supervisor, dt = {DT:g}, {t_end:g} s ({steps} steps), log_switches = 0; {repeats} runs "
          f"each, medians")  # fmt: skip
    ok, table = True, {}
    for team_size in (4, 16):
        for graph in ("chain", "complete"):
            columns = workloads.teams(rows // team_size, team_size, graph)
            print(f"  {rows // team_size} teams of {team_size}, {graph} graph (k_v = {columns['k_v'][0]:g}, "
                  f"delta_m = {columns['delta_m'][0]:.3g})")  # fmt: skip
            ns, out, extra = three_ways(
                lambda t, c=columns, g=graph: workloads.run_team(c, g, t_end, DT, threads=t),
                lambda c=columns, g=graph: workloads.run_team_numba(c, g, t_end, DT), rows * steps, repeats,
            )  # fmt: skip
            detail = workloads.compare(out["passwmr_2t_ns"], out["numba_ns"], workloads.TEAM_EXACT,
                                       effort=False)  # fmt: skip
            print("    " + workloads.describe(detail, "team"))
            ok &= detail["ok"]
            name = f"team{team_size}_{graph}"
            summary = {"robots": rows, "steps": steps, **ns, "agreement": "OK" if detail["ok"] else "FAILED"}
            table[name] = {**summary, **extra, "agreement": detail}
            print_summary(name, summary)
    results.setdefault("workloads", {})["team"] = table
    return ok


def workload_noise(results: dict, size: str, repeats: int, gentle_ns: float | None) -> bool:
    import numba_kernel

    from passwmr import reference

    spec, arms = workloads.sweep_arms("robustness-noise.toml", SIZES[size]["noise"])
    n = sum(len(a[0]["x0"]) for a in arms)
    steps = math.floor(spec.t_end / spec.dt + 0.5)
    noisy = sum(int(np.count_nonzero(np.any([inputs[c] > 0 for c in numba_kernel.NOISE], axis=0)))
                for inputs, _ in arms)  # fmt: skip
    print(f"workload noise: the robustness-noise sweep's robots 0..{n - 1} (sweeps/robustness-noise.toml; "
          f"{noisy} with some noise), both supervisors, dt = {spec.dt:g}, {spec.t_end:g} s ({steps} steps); "
          f"{repeats} runs each, medians")  # fmt: skip
    # The streams: the numba kernel's U(i) against the reference's, on the counters of this workload.
    keys = reference.splitmix64(np.concatenate([a[0]["noise_seed"] for a in arms]).astype(np.uint64))
    counters = (keys[:, None] + np.arange(0, 10 * 50, dtype=np.uint64)[None, :]).ravel()
    streams_same = bool(np.array_equal(numba_kernel.uniforms(counters), reference.uniform(counters)))
    print(f"    noise streams: numba's U(i) {'=' if streams_same else '!='} passwmr.reference.uniform(i) bit "
          f"for bit on {counters.size} counters (measurements 0..49 of every robot)")  # fmt: skip
    # The draws n_j themselves (Box-Muller: libm's log and cos here, numpy's in the reference).
    p = {c: np.concatenate([inputs[c] for inputs, _ in arms]) for c in numba_kernel.NOISE}
    sd = np.ascontiguousarray(np.stack([p[c] for c in numba_kernel.NOISE], axis=1))
    draws = [np.abs(numba_kernel.errors(keys, j, sd) - np.stack(reference.measurement_error(keys, j, p), 1))
             for j in range(50)]  # fmt: skip
    draws_same = sum(int(np.count_nonzero(d == 0)) for d in draws)
    draw_dev = max(float(d.max()) for d in draws)
    print(f"    noise draws n_j (j = 0..49): {draws_same} of {50 * sd.size} components equal to the "
          f"reference's bit for bit; the largest difference {draw_dev:.1e}")  # fmt: skip
    ns, out, extra = three_ways(lambda t: workloads.run_arms(arms, threads=t, switching=SWITCHING),
                                lambda: workloads.run_arms_numba(arms), n * steps, repeats)  # fmt: skip
    detail = workloads.compare(grid_run(arms, out["passwmr_2t_ns"]), out["numba_ns"])
    print("    " + workloads.describe(detail))
    quiet = [({**inputs, **{c: np.zeros_like(inputs[c]) for c in numba_kernel.NOISE}}, settings)
             for inputs, settings in arms]  # fmt: skip
    quiet_t, quiet_times, _ = timed_median(lambda: workloads.run_arms(quiet, threads=2, switching=SWITCHING),
                                           repeats)  # fmt: skip
    quiet_ns = print_row("the same robots noiseless, passwmr threads=2", quiet_t, quiet_times, n * steps)
    summary = {"robots": n, "steps": steps, **ns, "noiseless_twin_2t_ns": quiet_ns,
               "over_noiseless_twin": ns["passwmr_2t_ns"] / quiet_ns}  # fmt: skip
    if gentle_ns is not None:
        summary["over_gentle"] = ns["passwmr_2t_ns"] / gentle_ns
    ok = detail["ok"] and streams_same
    summary["agreement"] = "OK" if ok else "FAILED"
    results.setdefault("workloads", {})["noise"] = {**summary, **extra, "streams_bit_identical": streams_same,
                                                    "draws_equal": draws_same, "draws": 50 * sd.size,
                                                    "draws_max_deviation": draw_dev,
                                                    "agreement": detail}  # fmt: skip
    print_summary("noise", summary)
    return ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="few robots, short run: agreement only, no timing"
    )
    parser.add_argument("--json", metavar="PATH", help="write the results to PATH")
    parser.add_argument("--robots", type=int, default=16384, help="robots of the gentle problem")
    parser.add_argument("--t-end", type=float, default=10.0, help="horizon of the gentle problem [s]")
    parser.add_argument(
        "--numpy-robots",
        type=int,
        default=2048,
        help="numpy runs the first this many robots (its cost per robot-step is flat above ~1000)",
    )
    parser.add_argument("--workload", action="append", choices=("gentle", "main", "team", "noise"),
                        help="run this workload only (repeatable); default: all four")  # fmt: skip
    parser.add_argument("--size", choices=tuple(SIZES), default="full",
                        help="main, team, noise sizes (tiny: one run each; gentle as --quick)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=3, help="runs per measurement (medians reported)")
    parser.add_argument("--switching", choices=("event", "grid"), default="grid",
                        help="simulate's switching in the timed runs (default: simulate's own, grid; "
                        "agreement: on the grid)")  # fmt: skip
    parser.add_argument("--rss-child", nargs=2, metavar=("N", "T_END"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    global SWITCHING
    SWITCHING = args.switching
    if args.rss_child:
        rss_child(int(args.rss_child[0]), float(args.rss_child[1]))
        return 0

    try:
        import numba
    except ImportError:
        print("numba is not installed for this Python (pip install numba); the benchmark needs it")
        return 2
    info = machine()
    results = {"mode": "quick" if args.quick else "full", "machine": {**info, "numba": numba.__version__},
               "load_average_start": load_average()}  # fmt: skip
    print(f"machine: {info['cpu']}, {info['logical_cpus']} logical CPUs ({info['usable_cpus']} usable); "
          f"passwmr kernel {info['kernel']} ({info['kernel_choice']}; available: "
          f"{', '.join(info['kernels_available'])})")  # fmt: skip
    print(f"versions: passwmr {info['passwmr']}, numba {numba.__version__}, numpy {info['numpy']}, "
          f"Python {info['python']}; load average {results['load_average_start']}")  # fmt: skip
    n_numpy = min(args.numpy_robots, args.robots)
    if args.quick:
        ok = quick(results)
    else:
        chosen = args.workload or ["gentle", "main", "team", "noise"]
        repeats = 1 if args.size == "tiny" else args.repeats
        ok = True
        if "gentle" in chosen and args.size == "tiny":
            ok &= quick(results)  # the gentle workload's agreement at its quick size
        elif "gentle" in chosen:
            ok &= full(results, args.robots, args.t_end, n_numpy)
        gentle_ns = results.get("workloads", {}).get("gentle", {}).get("passwmr_2t_ns")
        if gentle_ns is None and ("main" in chosen or "noise" in chosen):
            gentle_ns = gentle_reference(args.size, repeats)
            print(
                f"gentle robots for the ratios ({SIZES[args.size]['gentle'][0]} robots, "
                f"{SIZES[args.size]['gentle'][1]:g} s, passwmr threads=2): {gentle_ns:.2f} ns/robot-step"
            )
        if chosen != ["gentle"]:
            print(f"numba JIT compile {warm_workloads():.1f} s, excluded (warm-up runs first)")
        if "main" in chosen:
            ok &= workload_main(results, args.size, repeats, gentle_ns)
        if "team" in chosen:
            ok &= workload_team(results, args.size, repeats)
        if "noise" in chosen:
            ok &= workload_noise(results, args.size, repeats, gentle_ns)
        print(f"all agreements: {'OK' if ok else 'FAILED'}")
    results["load_average_end"] = load_average()
    if not args.quick:
        print(f"load average at the end: {results['load_average_end']}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=str) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
