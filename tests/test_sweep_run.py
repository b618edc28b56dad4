"""Running a sweep: the same tables for any thread count or chunk size, resume after SIGKILL, a
different spec refused, and the dataset's schema as pandas and pyarrow read it."""

from __future__ import annotations

import json
import shutil
import sys

import numpy as np
import pandas as pd
import pyarrow.dataset as pads
import pyarrow.parquet as pq
import pytest
from interrupt import kill_then_resume

import passwmr
from passwmr import InvalidInputError
from passwmr._result import SUMMARY_OUTPUTS, SWITCH_COLUMNS
from passwmr.sweep import load, parse, runner
from passwmr.sweep.bounds import BOUND_COLUMNS

SPEC = """
[sweep]
name = "small"
samples = 8
replicates = 2
method = "sobol"
seed = 3
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 6.0
log_switches = 5

[params]
b = { dist = "loguniform", low = 1, high = 8 }
theta2 = { dist = "uniform", low = 0.8, high = "pi/2" }
tau_d = { grid = [0.25, 1.0] }

[initial]
radius = { dist = "uniform", low = 0.3, high = 1.5 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = { dist = "uniform", low = "-pi", high = "pi" }
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted run, default chunking, every core."""
    out = tmp_path_factory.mktemp("sweep") / "ref"
    runner.run(parse(SPEC), out, progress=False)
    return load(out)


def test_the_tables_do_not_depend_on_threads_or_chunk_size(reference, tmp_path):
    spec = parse(SPEC)
    for threads, chunk in ((1, 5), (2, 64)):
        out = tmp_path / f"t{threads}-c{chunk}"
        runner.run(spec, out, chunk=chunk, threads=threads, progress=False)
        data = load(out)
        pd.testing.assert_frame_equal(data.robots, reference.robots, check_exact=True)
        pd.testing.assert_frame_equal(data.switches, reference.switches, check_exact=True)
        assert len(list((out / "robots").glob("part-*.parquet"))) == -(-spec.n_robots // chunk)


def test_the_robots_table_is_simulate_run_on_the_spec(reference):
    robots, spec = reference.robots, reference.spec
    assert reference.complete and len(robots) == spec.n_robots == 8 * 2 * 2 * 2
    np.testing.assert_array_equal(robots["robot"], np.arange(spec.n_robots))
    for robot in (0, 13, 31):
        inputs, settings = reference.inputs(robot)
        again = passwmr.simulate(inputs, **settings, log_switches=5).summary.iloc[0]
        row = robots.iloc[robot]
        assert row["supervisor"] == settings["supervisor"]
        for column in ("x", "y", "theta", "phi", "n_switch", "t_enter", "ratio_min", "premise_all"):
            assert row[column] == again[column] or (pd.isna(row[column]) and pd.isna(again[column])), column
    # the switch log: the first log_switches switches of each robot, numbered by global robot id
    counts = reference.switches.groupby("robot").size().reindex(robots["robot"], fill_value=0).to_numpy()
    np.testing.assert_array_equal(counts, np.minimum(robots["n_switch"].to_numpy(), 5))


def test_the_dataset_schema(reference):
    robots, root = reference.robots, reference.root
    ids = list(runner.ID_COLUMNS)
    inputs = [c for c in passwmr.COLUMNS if c != "c_m"]
    assert list(robots.columns) == [*ids, "radius", "bearing", *inputs, *SUMMARY_OUTPUTS, *BOUND_COLUMNS]
    assert list(reference.switches.columns) == list(SWITCH_COLUMNS)
    kinds = robots.dtypes.map(lambda t: t.kind)
    assert kinds[["robot", "sample", "replicate", "arm", "n_switch", "sigma"]].eq("i").all()
    assert kinds[["decouple", "hypothesis_ok", "entered", "settled", "premise_all"]].eq("b").all()
    assert set(robots["supervisor"]) == {"theorem", "dwell"} and set(robots["status"]) == {"ok"}
    # bound columns as defined in bounds.py
    alpha = np.sqrt(2 / robots["k_v"])
    np.testing.assert_allclose(robots["level_radius"], alpha * robots["delta_o"])
    np.testing.assert_allclose(robots["cm_bound"], passwmr.cm_bound(1.0, 0.0, robots["theta2"], 0.1, 0.01))
    np.testing.assert_array_equal(robots["entered"], robots["phi"] <= robots["delta_o"] ** 2)
    np.testing.assert_array_equal(robots["entered"], robots["t_enter"].notna())
    ok = (robots["c_m"] > 0) & (robots["c_m"] * robots["delta_o"] >= 10 * robots["delta_m"])
    np.testing.assert_array_equal(robots["hypothesis_ok"], ok)
    np.testing.assert_allclose(robots["ratio_min_over_c_m"], robots["ratio_min"] / robots["c_m"])
    # readable as a directory dataset by pyarrow (what polars and duckdb read too), metadata in every part
    table = pads.dataset(root / "robots", format="parquet").to_table()
    assert table.num_rows == len(robots)
    for part in sorted((root / "robots").glob("part-*.parquet")):
        meta = pq.read_schema(part).metadata
        assert parse(meta[b"passwmr.spec"].decode()) == reference.spec
        run = json.loads(meta[b"passwmr.run"])
        assert (
            run["passwmr"] == passwmr.__version__
            and run["seed"] == 3
            and run["started"] == reference.run["started"]
        )
    assert parse((root / "sweep.toml").read_text()) == reference.spec
    assert pd.read_parquet(root / "switches").shape == reference.switches.shape


def test_a_directory_holding_a_different_sweep_is_refused(reference):
    changed = parse(SPEC.replace("samples = 8", "samples = 16").replace("high = 8 }", "high = 9 }"))
    with pytest.raises(InvalidInputError) as info:
        runner.run(changed, reference.root, progress=False)
    message = str(info.value)
    assert "holds a different sweep" in message
    assert "sweep.samples = 8 there, 16 here" in message and "params.b.high = 8.0 there, 9.0 here" in message
    runner.run(parse(SPEC), reference.root, progress=False)  # the same spec: nothing to do, accepted


def test_a_directory_of_an_earlier_version_is_refused(reference, tmp_path):
    # 0.2.0 switched on the grid and wrote no sweep.switching, which now parses as "event": only the
    # version tells its directory apart, and resuming it would mix grid and located switches
    out = tmp_path / "old"
    shutil.copytree(reference.root, out)
    toml = out / "sweep.toml"
    ours = f'passwmr = "{passwmr.__version__}"'
    text = toml.read_text()
    assert ours in text and passwmr.__version__ != "0.2.0"
    lines = [line for line in text.replace(ours, 'passwmr = "0.2.0"').splitlines()
             if not line.startswith("switching = ")]  # fmt: skip
    toml.write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidInputError) as info:
        runner.run(parse(SPEC), out, progress=False)
    assert f"run.passwmr = '0.2.0' there, '{passwmr.__version__}' here" in str(info.value)


def test_a_directory_that_is_not_a_sweep_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(InvalidInputError, match=r"not empty and holds no sweep\.toml"):
        runner.run(parse(SPEC), tmp_path, progress=False)


RESUME = SPEC.replace("samples = 8", "samples = 64").replace("t_end = 6.0", "t_end = 10.0")


def test_resume_after_sigkill_gives_the_uninterrupted_dataset(tmp_path):
    spec_file = tmp_path / "resume.toml"
    spec_file.write_text(RESUME)
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "passwmr.cli",
        "sweep",
        str(spec_file),
        "--out",
        str(out),
        "--chunk",
        "16",
    ]
    kill_then_resume(command, out / "robots", kills=2, n_chunks=parse(RESUME).n_robots // 16)
    resumed = load(out)

    whole = tmp_path / "whole"
    runner.run(parse(RESUME), whole, chunk=100, progress=False)
    expected = load(whole)
    pd.testing.assert_frame_equal(resumed.robots, expected.robots, check_exact=True)
    pd.testing.assert_frame_equal(resumed.switches, expected.switches, check_exact=True)


@pytest.mark.parametrize("reader", ["duckdb", "polars"])
def test_duckdb_and_polars_read_the_dataset(reference, reader):
    module = pytest.importorskip(reader)
    glob = str(reference.root / "robots" / "*.parquet")
    if reader == "duckdb":
        rows = module.sql(f"select count(*), sum(n_switch) from read_parquet('{glob}')").fetchall()[0]
    else:
        frame = module.read_parquet(glob)
        rows = (frame.height, int(frame["n_switch"].sum()))
    assert rows == (len(reference.robots), int(reference.robots["n_switch"].sum()))
