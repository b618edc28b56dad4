"""Where the time of a sweep goes: `passwmr sweep` of a copy of sweeps/default.toml (more samples, a
shorter horizon) under cProfile, its time split into the core, sampling, bound columns, frame
building, parquet writing and the rest, in seconds and in microseconds per robot (issue 16).

    python benchmarks/profile_sweep.py                        # 131,072 robots, t_end = 1 s, 3 runs
    python benchmarks/profile_sweep.py --samples 1024 --runs 1 --t-end 0.1
    python benchmarks/profile_sweep.py --no-profile           # wall time of the plain command only

Each run is a fresh process (`python -m cProfile -o PROF -m passwmr.cli sweep SPEC --out DIR
--no-progress`) on a fresh directory under a temporary one; the split is read from the profile's
cumulative times (a function's time includes what it calls; where two categories nest, the outer one
is reported net of the inner). cProfile adds its own cost to every Python call, so the Python parts
are overstated against the core; the plain wall time of the same command is measured too, and the
cost outside the core is the plain wall time less the core's time. cProfile sees the main thread
only: parquet writing, on the writer thread (engine.write), overlaps the next chunk and is not in
the split ("pandas -> Arrow", "parquet" and "fsync" are then those of the spec and the probe only).
"""

from __future__ import annotations

import argparse
import json
import os
import pstats
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def spec_copy(directory: Path, samples: int, t_end: float) -> Path:
    """sweeps/default.toml with `samples` and `t_end` replaced (robots = samples x 4 x 4 x 2)."""
    text = (ROOT / "sweeps" / "default.toml").read_text()
    text = re.sub(r"(?m)^samples = \d+", f"samples = {samples}", text)
    text = re.sub(r"(?m)^t_end = [0-9.e+-]+", f"t_end = {t_end!r}", text)
    path = directory / "default-profile.toml"
    path.write_text(text)
    return path


def run_command(spec: Path, out: Path, profile: Path | None) -> float:
    """Wall time of one `passwmr sweep` in a fresh process (PYTHONPATH as this process has it)."""
    prefix = [sys.executable] + (["-m", "cProfile", "-o", str(profile)] if profile else [])
    command = [*prefix, "-m", "passwmr.cli", "sweep", str(spec), "--out", str(out), "--no-progress"]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=os.environ.copy())
    return time.perf_counter() - start


def _keys(stats: dict, file_part: str, name: str) -> list:
    """The profile keys of the functions `name` defined in a file whose path contains `file_part`."""
    return [key for key in stats if key[2] == name and file_part in key[0]]


def _cum(stats: dict, file_part: str, name: str, caller: tuple[str, str] | None = None) -> float:
    """Cumulative seconds of a function (only the calls from `caller`, a (file_part, name), if given)."""
    total = 0.0
    for key in _keys(stats, file_part, name):
        if caller is None:
            total += stats[key][3]
        else:
            total += sum(v[3] for k, v in stats[key][4].items() if k[2] == caller[1] and caller[0] in k[0])
    return total


def _tot(stats: dict, file_part: str, name: str) -> float:
    return sum(stats[key][2] for key in _keys(stats, file_part, name))


def split(profile: Path) -> dict[str, float]:
    """The categories of one profile, in seconds."""
    stats = pstats.Stats(str(profile)).stats  # {(file, line, name): (cc, nc, tt, ct, callers)}
    core = _tot(stats, "~", "<built-in method passwmr._core.simulate>")
    # a chunk and the validation call simulate through the robot kind's Call (runner.py's `run`)
    simulate_chunk = _cum(stats, "sweep/engine.py", "simulate_chunk")
    chunk_simulate = _cum(stats, "sweep/runner.py", "run", ("sweep/engine.py", "simulate_chunk"))
    validate = _cum(stats, "sweep/engine.py", "validate")
    validate_simulate = _cum(stats, "sweep/runner.py", "run", ("sweep/engine.py", "validate"))
    # the core's share of each simulate() caller, in proportion to that caller's simulate() time
    all_simulate = chunk_simulate + validate_simulate or 1.0
    core_chunks = core * chunk_simulate / all_simulate
    core_validate = core * validate_simulate / all_simulate
    sampling_chunks = _cum(stats, "sweep/runner.py", "calls", ("sweep/engine.py", "simulate_chunk"))
    bounds = _cum(stats, "sweep/bounds.py", "bound_columns")
    write = _cum(stats, "sweep/dataset.py", "write", ("sweep/engine.py", "put"))
    to_arrow = _cum(stats, "pyarrow/pandas_compat.py", "dataframe_to_arrays")
    parquet = _cum(stats, "pyarrow/parquet/core.py", "write_table", ("sweep/dataset.py", "_write_parquet"))
    fsync = _tot(stats, "~", "<built-in method posix.fsync>")
    imports = _cum(stats, "<frozen importlib._bootstrap>", "_find_and_load")
    total = max(v[3] for v in stats.values())
    out = {
        "core (chunks)": core_chunks,
        "around the core's call: inputs, checks (chunks)": chunk_simulate - core_chunks,
        "sampling (chunks)": sampling_chunks,
        "bound columns": bounds,
        "rows: Arrow tables, arms interleaved (rest of simulate_chunk)": simulate_chunk
        - chunk_simulate
        - sampling_chunks
        - bounds,
        "pandas -> Arrow (Table.from_pandas)": to_arrow,
        "parquet encode + write (pq.write_table)": parquet,
        "fsync": fsync,
        "rest of Store.write": write - to_arrow - parquet - fsync,  # 0 when the writer thread writes
        "validation: core (1 step of every robot)": core_validate,
        "validation: sampling and result frames": validate - core_validate,
        "imports (whole run; the lazy ones overlap the first chunk)": imports,
    }
    out["everything else"] = total - sum(out.values())
    out["total (profiled)"] = total
    out["core (chunks and validation)"] = core
    return out


def top_functions(profile: Path, n: int = 15) -> list[tuple[float, float, int, str]]:
    """The n functions of largest own time: (own s, cumulative s, calls, name)."""
    stats = pstats.Stats(str(profile)).stats
    rows = sorted(stats.items(), key=lambda kv: -kv[1][2])[:n]
    return [(v[2], v[3], v[1], f"{Path(k[0]).name}:{k[1]}({k[2]})") for k, v in rows]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--samples", type=int, default=4096, help="draws (robots = 32 x samples)")
    parser.add_argument("--t-end", type=float, default=1.0, help="horizon [s]")
    parser.add_argument("--runs", type=int, default=3, help="profiled runs (and plain runs); medians")
    parser.add_argument("--no-profile", action="store_true", help="plain wall times only")
    parser.add_argument("--json", metavar="PATH", help="write the results to PATH")
    args = parser.parse_args(argv)
    robots = 32 * args.samples
    results: dict = {"robots": robots, "t_end": args.t_end, "load_average_start": os.getloadavg()}
    print(f"passwmr sweep of sweeps/default.toml with samples = {args.samples} ({robots} robots), "
          f"t_end = {args.t_end:g} s; load average {[round(x, 2) for x in os.getloadavg()]}")  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="passwmr-profile-") as tmp:
        tmp = Path(tmp)
        spec = spec_copy(tmp, args.samples, args.t_end)
        plain = [run_command(spec, tmp / f"plain{i}", None) for i in range(args.runs)]
        results["plain_wall_s"] = plain
        print(f"plain wall time [s]: median {statistics.median(plain):.2f} (runs "
              + " ".join(f"{t:.2f}" for t in plain) + ")")  # fmt: skip
        if not args.no_profile:
            splits, tops = [], None
            for i in range(args.runs):
                profile = tmp / f"run{i}.prof"
                run_command(spec, tmp / f"profiled{i}", profile)
                splits.append(split(profile))
                tops = tops or top_functions(profile)
            medians = {k: statistics.median(s[k] for s in splits) for k in splits[0]}
            outside = statistics.median(plain) - medians["core (chunks and validation)"]
            results["outside_core_us_per_robot"] = outside / robots * 1e6
            per_robot = outside / robots * 1e6
            print(f"outside the core: plain wall - core = {outside:.2f} s, {per_robot:.2f} us/robot")
            results["split_s"] = splits
            print(f"{'median of ' + str(args.runs) + ' profiled runs':58s} {'s':>7s} {'us/robot':>9s}")
            for name, seconds in medians.items():
                print(f"  {name:56s} {seconds:7.2f} {seconds / robots * 1e6:9.2f}")
            print("top functions by own time (the first profiled run): own s, cumulative s, calls")
            for own, cum, calls, name in tops:
                print(f"  {own:7.2f} {cum:7.2f} {calls:7d}  {name}")
            results["top_functions"] = tops
    results["load_average_end"] = os.getloadavg()
    print(f"load average at the end: {[round(x, 2) for x in os.getloadavg()]}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
