"""Reading a sweep: the summary's numbers, the claim counts with example robots, the plots, the CLI."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from passwmr import cli
from passwmr.sweep import load
from passwmr.sweep.summarize import claims, summarize

SPEC = """
[sweep]
name = "report"
samples = 16
replicates = 2
method = "random"
seed = 11
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 12.0

[params]
b = { dist = "loguniform", low = 1, high = 6 }
tau_d = { grid = [0.1, 0.5, 1.0] }
theta2 = { grid = [0.6, 1.5707963] }

[initial]
radius = { dist = "uniform", low = 0.2, high = 1.2 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = { dist = "uniform", low = -1, high = 1 }

[plot]
heatmap = ["tau_d", "b"]
"""


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    (root / "spec.toml").write_text(SPEC)
    assert (
        cli.main(
            ["sweep", str(root / "spec.toml"), "--out", str(root / "data"), "--chunk", "100", "--no-progress"]
        )
        == 0
    )
    return root / "data"


def test_claims_count_violations_and_name_a_violating_robot(sweep_dir):
    robots = load(sweep_dir).robots
    table = claims(robots).set_index("group")
    ok = robots["hypothesis_ok"]
    assert table.loc["hypotheses hold", "robots"] == ok.sum()
    assert table.loc["and premise_all", "robots"] == (ok & robots["premise_all"]).sum()
    for claim in ("entered", "at_most_one_inside", "phi_decreasing", "premise_all"):
        bad = robots.loc[ok & ~robots[claim], "robot"]
        assert table.loc["hypotheses hold", claim] == len(bad)
        assert table.loc["hypotheses hold", f"{claim}_example"] == (bad.iloc[0] if len(bad) else -1)
    # this small sweep has both kinds: the dwell practice with tau_d = 0.1 switches without 1)-2)
    assert 0 < table.loc["hypotheses hold", "premise_all"] < ok.sum()


def test_summarize_prints_the_measured_numbers(sweep_dir, capsys):
    assert cli.main(["summarize", str(sweep_dir)]) == 0
    text = capsys.readouterr().out
    data = load(sweep_dir)
    assert text == summarize(data) + "\n"
    assert f"sweep report: {data.spec.n_robots} of {data.spec.n_robots} robots" in text
    for arm, name in enumerate(("theorem", "dwell")):
        sub = data.robots[data.robots["arm"] == arm]
        block = text.split(f"arm {arm}: {name}")[1]
        assert re.search(rf"entered L\s+{sub['entered'].sum()} ", block)
        median = f"{np.quantile(sub['n_switch'], 0.5):.0f}"
        assert re.search(rf"n_switch(\s+\d+){{2}}\s+{median}\s", block)
        bad = sub[~sub["premise_all"]]  # the first group printed: all robots
        line = re.search(r"a switch without 1\)-2\) \(premise_all\)\s+(\d+)[^\n]*", block)
        assert int(line[1]) == len(bad)
        if len(bad):
            assert f"e.g. robot {bad['robot'].iloc[0]}" in line[0]
    # the example robot reruns to the same outcome
    example = int(re.search(r"premise_all\)\s+\d+ \([^)]*\)\s+e\.g\. robot (\d+)", text)[1])
    again = data.rerun(example).summary.iloc[0]
    assert not again["premise_all"] and again["n_switch"] == data.robots.loc[example, "n_switch"]


def test_plot_writes_every_png(sweep_dir, tmp_path, capsys):
    assert cli.main(["plot", str(sweep_dir), "--out", str(tmp_path / "figs")]) == 0
    names = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert names == ["heatmap.png", "n_switch.png", "phi_vs_ratio.png", "profile.png", "t_enter.png"]
    for name in names:
        data = (tmp_path / "figs" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert (
        cli.main(["plot", str(sweep_dir), "--out", str(tmp_path / "f2"), "--heatmap", "theta2", "radius"])
        == 0
    )


def test_bad_plot_axis_and_missing_directory_are_errors(sweep_dir, tmp_path, capsys):
    assert cli.main(["plot", str(sweep_dir), "--out", str(tmp_path), "--heatmap", "b", "nope"]) == 2
    assert "--heatmap nope: not a column" in capsys.readouterr().err
    assert cli.main(["summarize", str(tmp_path / "none")]) == 2
    assert "no sweep.toml" in capsys.readouterr().err


def test_load_reads_a_sweep_still_running(sweep_dir, tmp_path):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "sweep.toml").write_text((sweep_dir / "sweep.toml").read_text())
    for folder in ("robots", "switches"):
        (partial / folder).mkdir()
        first = sorted((sweep_dir / folder).glob("part-*.parquet"))[0]
        (partial / folder / first.name).write_bytes(first.read_bytes())
        (partial / folder / ".part-x.parquet.tmp").write_bytes(b"half a file")
    data = load(partial)
    assert not data.complete and 0 < len(data.robots) < data.spec.n_robots
    assert "INCOMPLETE" in summarize(data)
    pd.testing.assert_frame_equal(data.robots, load(sweep_dir).robots.iloc[: len(data.robots)])
