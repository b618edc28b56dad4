"""The sweep pipeline (issue 16): its dataset is what the plain pandas pipeline made (simulate per
arm, the frames concatenated, sorted and handed to pyarrow), whatever the chunking; the default
chunk follows the horizon; and Ctrl-C while a chunk is being written loses no chunk."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import passwmr
from passwmr.sweep import dataset, load, parse, runner, sampling
from passwmr.sweep.bounds import bound_columns
from passwmr.sweep.spec import POSITION

SPEC = """
[sweep]
name = "pipeline"
samples = 16
replicates = 2
method = "sobol"
seed = 9
supervisor = ["theorem", "dwell"]
controller = ["switching", "polar"]
dt = 2e-3
t_end = 3.0
log_switches = 4

[params]
b = { dist = "loguniform", low = 1, high = 8 }
theta2 = { dist = "uniform", low = 0.8, high = "pi/2" }
tau_d = { grid = [0.25, 1.0] }

[initial]
radius = { dist = "uniform", low = 0.3, high = 1.5 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = { dist = "uniform", low = "-pi", high = "pi" }
"""


def plain_pipeline(spec):
    """The robots and switches tables as the first sweep pipeline built them, in one chunk, read
    back through parquet's pandas metadata as `load` reads a part."""
    where, cols = sampling.robots(spec, 0, spec.n_robots)
    frames, logs = [], []
    for arm, setting in enumerate(spec.arm_settings):
        mask = where.arm == arm
        result = passwmr.simulate(
            sampling.simulate_inputs(cols, mask), **spec.settings(arm), log_switches=spec.log_switches
        )
        summary, n = result.summary, int(mask.sum())
        head = pd.DataFrame({
            "robot": where.robot[mask], "sample": where.sample[mask], "draw": where.draw[mask],
            "grid_point": where.grid_point[mask], "replicate": where.replicate[mask], "arm": where.arm[mask],
            "supervisor": np.full(n, setting.supervisor, dtype=object),
            "decouple": np.full(n, setting.decouple),
            "controller": np.full(n, setting.controller, dtype=object),
        })  # fmt: skip
        polar = pd.DataFrame({k: cols[k][mask] for k in POSITION if k in cols}, index=summary.index)
        bounds = bound_columns(summary, head["decouple"].to_numpy(), spec.factor, spec.theta_tol,
                               polar=setting.controller == "polar", world=False)  # fmt: skip
        frame = pd.concat([head, polar, summary, pd.DataFrame(bounds)], axis=1)
        frame["supervisor"] = frame["supervisor"].astype("str")
        frame["controller"] = frame["controller"].astype("str")
        frames.append(frame)
        log = result.switches.copy()
        log["robot"] = where.robot[mask][log["robot"].to_numpy()]
        logs.append(log)
    robots = pd.concat(frames, ignore_index=True).sort_values("robot", kind="stable", ignore_index=True)
    switches = pd.concat(logs, ignore_index=True).sort_values(
        ["robot", "i"], kind="stable", ignore_index=True
    )
    tables = [pa.Table.from_pandas(f, preserve_index=False) for f in (robots, switches)]
    return tables, [t.to_pandas() for t in tables]


@pytest.mark.parametrize("chunk", [None, 7])
def test_the_dataset_is_the_plain_pipelines_rows_columns_values_and_dtypes(tmp_path, chunk):
    spec = parse(SPEC)
    runner.run(spec, tmp_path / "out", chunk=chunk, progress=False)
    data = load(tmp_path / "out")
    (robots_table, switches_table), (robots, switches) = plain_pipeline(spec)
    pd.testing.assert_frame_equal(data.robots, robots, check_exact=True)
    pd.testing.assert_frame_equal(data.switches, switches, check_exact=True)
    for folder, table in (("robots", robots_table), ("switches", switches_table)):
        for part in sorted((tmp_path / "out" / folder).glob("part-*.parquet")):
            assert pq.read_schema(part).remove_metadata() == table.schema.remove_metadata(), part


def test_the_default_chunk_is_about_a_second_of_the_core_and_a_power_of_two():
    main = parse(SPEC.replace("t_end = 3.0", "t_end = 30.0").replace("dt = 2e-3", "dt = 1e-3"))
    short = parse(SPEC.replace("t_end = 3.0", "t_end = 1.0").replace("dt = 2e-3", "dt = 1e-3"))
    assert runner.default_chunk(main) == 2048  # the README's main job: 2^26 / 30,000 steps
    assert runner.default_chunk(short) == 65536  # capped: the most a chunk holds
    logs = parse(SPEC.replace("t_end = 3.0", "t_end = 1.0").replace("log_switches = 4", "log_switches = 64")
                 .replace("dt = 2e-3", "dt = 1e-3"))  # fmt: skip
    assert runner.default_chunk(logs) == 32768  # 2^28 bytes over 64 logged switches a robot
    long = parse(SPEC.replace("t_end = 3.0", "t_end = 3000.0"))
    assert runner.default_chunk(long) == 1024  # never fewer: the chunks of before


LONG = SPEC.replace("samples = 16", "samples = 256").replace("t_end = 3.0", "t_end = 20.0")


def test_ctrl_c_while_chunks_are_written_loses_none_and_a_rerun_finishes(tmp_path):
    out = tmp_path / "out"
    script = textwrap.dedent(
        f"""
        import signal, sys
        signal.signal(signal.SIGINT, signal.default_int_handler)
        from passwmr.sweep import parse, runner
        try:
            runner.run(parse({LONG!r}), {str(out)!r}, chunk=16, threads=1, progress=False)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        sys.exit(1)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "robots").glob("part-*.parquet"))) < 2:
            assert proc.poll() is None, "the sweep ended before it wrote two parts"
            assert time.monotonic() < deadline, "no part written in 120 s"
            time.sleep(0.005)
        seen = len(list((out / "robots").glob("part-*.parquet")))
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0 and "interrupted" in stdout, stdout
    parts = sorted((out / "robots").glob("part-*.parquet"))
    assert seen <= len(parts) < parse(LONG).n_robots // 16, "the sweep finished before it was interrupted"
    for part in parts:  # every part whole, with its switches partner
        pq.read_table(part, page_checksum_verification=True)
        pq.read_table(out / "switches" / part.name, page_checksum_verification=True)
    assert not list(out.rglob(".*.tmp")) and not (out / dataset.LOCK_FILE).exists()
    runner.run(parse(LONG), out, chunk=16, progress=False)
    runner.run(parse(LONG), tmp_path / "whole", progress=False)
    pd.testing.assert_frame_equal(load(out).robots, load(tmp_path / "whole").robots, check_exact=True)
    pd.testing.assert_frame_equal(load(out).switches, load(tmp_path / "whole").switches, check_exact=True)
