"""A dataset read back: `rerun(N)` numbers its result as robot (or team) N and logs every switch the
sweep counted, and the repr shows counts, arms, completeness and claims at a glance."""

from __future__ import annotations

import numpy as np
from test_store_resume import spec_text, team_text

from passwmr.sweep import load, parse, runner, team

SPEC = spec_text(
    "glance", 8, seed=0, t_end=6.0, log_switches=2,
    more='supervisor = ["theorem", "dwell"]\n[params]\ntau_d = 0.05\n',
)  # fmt: skip
TEAM = team_text(3, 20.0, 1)


def test_rerun_is_numbered_as_in_the_sweep_and_logs_every_switch(tmp_path):
    runner.run(parse(SPEC), tmp_path / "out", progress=False)
    data = load(tmp_path / "out")
    robots = data.robots
    robot = int(robots.loc[robots["n_switch"] > 2, "robot"].iloc[-1])  # beyond the sweep's log of 2
    assert robot > 0
    result = data.rerun(robot)
    row = robots.loc[robots["robot"] == robot].iloc[0]
    assert list(result.summary.index) == [robot] and result.summary.index.name == "robot"
    assert len(result.switches) == row["n_switch"] > 2
    assert set(result.switches["robot"]) == {robot}
    np.testing.assert_array_equal(result.switches["i"], np.arange(1, row["n_switch"] + 1))
    assert result.summary["x"].iloc[0] == row["x"] and result.summary["n_switch"].iloc[0] == row["n_switch"]
    traced = data.rerun(robot, log_switches=1, record_every=100)
    assert len(traced.switches) == 1 and set(traced.trajectory["robot"]) == {robot}

    text = repr(data)
    assert text.startswith(f"<Dataset {data.root}: 'glance', 32 of 32 robots (complete); arm 0 theorem: ok ")
    assert "arm 1 dwell: ok " in text and "claims violated " in text and "\n" not in text
    html = data._repr_html_()
    assert html.count("<tr>") == 3 and "32 of 32 robots, complete" in html and "<td>1: dwell</td>" in html


def test_a_team_rerun_logs_every_switch(tmp_path):
    team.run(team.parse(TEAM), tmp_path / "teams", progress=False)
    data = load(tmp_path / "teams")
    pick = data.teams.loc[data.teams["n_switch"] > 1].iloc[-1]
    again = data.rerun(int(pick["team"]))
    assert len(again.switches) == pick["n_switch"] and set(again.switches["team"]) == {pick["team"]}
    assert repr(data).startswith(f"<TeamDataset {data.root}: 'teams', 3 of 3 teams (complete); arm 0 chain")
