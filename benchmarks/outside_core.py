"""CPU per robot of a sweep outside the core (issue 16): `runner.run` of sweeps/default.toml (with
`samples` and `t_end` replaced) in this process, less the same chunks' calls of the core timed
alone. CPU time (every thread of the process), so that the figure means something on a loaded
machine; wall times are printed too.

    python benchmarks/outside_core.py --samples 4096 --t-end 0.01 --runs 3   # 131,072 robots, 10 steps
    python benchmarks/outside_core.py --samples 32768 --t-end 1              # 1,048,576 robots, 1 s

The imports are timed apart (a fixed cost of the command line, ~2 s of scipy.stats here).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--samples", type=int, default=4096, help="draws (robots = 32 x samples)")
    parser.add_argument("--t-end", type=float, default=0.01, help="horizon [s]")
    parser.add_argument("--runs", type=int, default=1, help="runs of each; medians")
    args = parser.parse_args(argv)
    cpu, wall = time.process_time(), time.perf_counter()
    from passwmr.sweep import parse, runner

    imports = (time.process_time() - cpu, time.perf_counter() - wall)
    text = (ROOT / "sweeps" / "default.toml").read_text()
    text = text.replace("samples = 1024", f"samples = {args.samples}").replace(
        "t_end = 30.0", f"t_end = {args.t_end!r}"
    )
    spec = parse(text)
    n, chunk = spec.n_robots, runner.default_chunk(spec)

    def sweep():
        out = tempfile.mkdtemp(prefix="passwmr-outside-")
        cpu, wall = time.process_time(), time.perf_counter()
        runner.run(spec, Path(out) / "sweep", progress=False)
        spent = (time.process_time() - cpu, time.perf_counter() - wall)
        shutil.rmtree(out)
        return spent

    def core():
        design, spent = runner.ROBOTS.design(spec), [0.0, 0.0]
        for a in range(0, n, chunk):
            for call in runner.ROBOTS.calls(spec, a, min(a + chunk, n), design, probe=False):
                cpu, wall = time.process_time(), time.perf_counter()
                call.run(None)
                spent[0] += time.process_time() - cpu
                spent[1] += time.perf_counter() - wall
        return spent

    sweeps, cores = [], []
    for _ in range(args.runs):
        sweeps.append(sweep())
        cores.append(core())
    s_cpu, s_wall = (statistics.median(x[i] for x in sweeps) for i in (0, 1))
    c_cpu, c_wall = (statistics.median(x[i] for x in cores) for i in (0, 1))
    print(f"{n} robots, t_end = {args.t_end:g} s, chunks of {chunk}; imports: CPU {imports[0]:.2f} s, wall "
          f"{imports[1]:.2f} s; sweep: CPU {s_cpu:.2f} s, wall {s_wall:.2f} s; its core calls alone: CPU "
          f"{c_cpu:.2f} s, wall {c_wall:.2f} s")  # fmt: skip
    per_cpu, per_wall = (s_cpu - c_cpu) / n * 1e6, (s_wall - c_wall) / n * 1e6
    print(f"outside the core: CPU {per_cpu:.2f} us per robot (wall {per_wall:.2f}); load average "
          f"{os.getloadavg()[0]:.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
