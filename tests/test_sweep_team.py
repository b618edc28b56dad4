"""Team sweeps: the spec (every bad key named), sampling as a function of (seed, team id), the same
tables for any chunk size or thread count, resume after SIGKILL, refusals, summarize and plots."""

from __future__ import annotations

import math
import re
import sys

import numpy as np
import pandas as pd
import pytest
from interrupt import kill_then_resume

from passwmr import InvalidInputError, cli
from passwmr.sweep import load, parse, runner, team
from passwmr.sweep.distributions import Distribution, Fixed, Grid
from passwmr.sweep.spec import differences
from passwmr.sweep.summarize import TEAM_CLAIMS, claims, summarize
from passwmr.team import simulate_team
from passwmr.team._columns import TEAM_LEVEL
from passwmr.team._result import SUMMARY_OUTPUTS, SWITCH_COLUMNS

SPEC = """
[sweep]
name = "teams"
samples = 4
replicates = 2
method = "sobol"
seed = 5
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 6.0
log_switches = 3

[team]
size = { grid = [2, 3, 5] }
spread = { dist = "uniform", low = 0.3, high = 1.5 }
graph = ["chain", "complete"]
t_end_power = 1

[params]
b = { dist = "loguniform", low = 1, high = 6 }
k_v = 2.0
b_w = 3.0
k_w = 4.0
delta_m = 0.002
tau_d = 0.1

[robots]
theta0 = { dist = "uniform", low = "-pi", high = "pi" }
m = { dist = "uniform", low = 0.8, high = 1.2 }
d = 0.1

[initial]
sigma0 = { dist = "choice", values = [1, 2] }
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted run, default chunking, every core."""
    out = tmp_path_factory.mktemp("teams") / "ref"
    team.run(team.parse(SPEC), out, progress=False)
    return load(out)


# --- the spec -----------------------------------------------------------------------------------


def test_a_team_spec_parses_into_its_parts():
    spec = team.parse(SPEC)
    assert spec.name == "teams" and spec.method == "sobol" and spec.seed == 5
    assert spec.size == Grid((2.0, 3.0, 5.0)) and spec.sizes == (2, 3, 5)
    assert spec.spread == Distribution("uniform", 0.3, 1.5) and spec.t_end_power == 1.0
    assert spec.arms == [(g, s, True) for g in ("chain", "complete") for s in ("theorem", "dwell")]
    assert spec.params["b"] == Distribution("loguniform", 1.0, 6.0) and spec.params["k_v"] == Fixed(2.0)
    assert spec.robots["theta0"] == Distribution("uniform", -math.pi, math.pi)
    assert list(spec.initial) == ["sigma0"]
    # the team-level design: size and spread are dimensions beside [params], in a fixed order
    assert [k for k, _ in spec.design.sampled] == ["spread", "b"]
    assert [k for k, _ in spec.design.grid_axes] == ["size"]
    assert spec.n_sets == 4 * 3 and spec.n_teams == 4 * 3 * 2 * 4
    np.testing.assert_array_equal(spec.t_end_of([2, 3, 5]), [6.0, 9.0, 15.0])
    assert team.is_team_spec(SPEC) and not team.is_team_spec("[sweep]\n")


def test_canonical_toml_round_trips_and_differences_name_the_team_keys():
    spec = team.parse(SPEC)
    assert team.parse(spec.to_toml()) == spec
    assert team.parse(spec.to_toml({"started": "now"})) == spec
    assert "size = { grid = [2, 3, 5] }" in spec.to_toml()
    line = 'm = { dist = "uniform", low = 0.8, high = 1.2 }\n'
    reordered = SPEC.replace(line, "").replace("[initial]", line + "[initial]")
    assert reordered != SPEC and team.parse(reordered) == spec
    other = team.parse(SPEC.replace("[2, 3, 5]", "[2, 4]"))
    assert differences(spec.canonical(), other.canonical()) == [
        "team.size.grid = [2, 3, 5] there, [2, 4] here"
    ]


TEAM = "[team]\nsize = 3\nspread = 1.0\n"
ROBOTS = "[robots]\ntheta0 = 0.0\n"
BAD = [
    ("[world]\nradius = 2", "world: unknown table; a team spec's tables are sweep, team, params, robots"),
    ('[sweep]\ncontroller = "polar"', "sweep.controller: unknown key; [sweep] takes name, description"),
    ("[sweep]\ndt = 0", "sweep.dt = 0: must be finite and > 0"),
    ('[sweep]\nsupervisor = "theorme"', 'sweep.supervisor = "theorme": expected one of theorem, dwell'),
    ("[bounds]\nfudge = 1", "bounds.fudge: unknown key; [bounds] takes factor, theta_tol"),
    ("[team]\nsizes = 3", "team.sizes: unknown key; [team] takes size, spread, graph, t_end_power"),
    ("[team]\nspread = 1", "team.size: missing; give a number, a grid or a distribution"),
    ("[team]\nsize = 3", "team.spread: missing"),
    ("[team]\nsize = 1\nspread = 1", "team.size = 1: a team size must be an integer from 2 to 65536"),
    ("[team]\nsize = 2.5\nspread = 1", "team.size = 2.5: a team size must be an integer"),
    ("[team]\nsize = { grid = [2, 3.5] }\nspread = 1", "team.size = 3.5: a team size must be an integer"),
    (
        '[team]\nsize = { dist = "uniform", low = 2, high = 8 }\nspread = 1',
        'team.size: dist = "uniform" draws non-integer sizes; use dist = "choice" or a grid',
    ),
    (
        "[team]\nsize = 3\nspread = 0",
        "team.spread = 0: the radius of the initial disc must be finite and > 0",
    ),
    ('[team]\nsize = 3\nspread = { dist = "normal", mean = 1, std = 1 }', 'team.spread: dist = "normal"'),
    ('[team]\nsize = 3\nspread = { dist = "uniform", low = -1, high = 1 }', "team.spread = -1: the radius"),
    ('[team]\nsize = 3\nspread = 1\ngraph = "star"', "team.graph = 'star': expected one of chain, complete"),
    ('[team]\nsize = 3\nspread = 1\ngraph = ["chain", "chain"]', "team.graph = ['chain', 'chain']: listed"),
    ("[team]\nsize = 3\nspread = 1\nt_end_power = -1", "team.t_end_power = -1: expected a number >= 0"),
    ("[params]\nm = 1", "params.m: unknown column; put it in [robots]"),
    ("[params]\nsigma0 = 2", "params.sigma0: unknown column; put it in [initial]"),
    ("[params]\nsize = 4", "params.size: unknown column; put it in [team]"),
    ("[params]\nbb = 1", "params.bb: unknown column; [params] takes b, b_w, k_w, k_v, k_theta, theta1"),
    ("[robots]\ntheta0 = 0\nb = 1", "robots.b: unknown column; put it in [params]"),
    (
        "[robots]\ntheta0 = 0\nx0 = 1",
        "robots.x0: unknown column; the positions are drawn about the team centre",
    ),
    ("[robots]\ntheta0 = 0\nm = { grid = [1, 2] }", "robots.m: a grid axis belongs in [params] or [team]"),
    ("[robots]\nm = 1", "robots.theta0: missing; give the robots' initial heading"),
    ("[initial]\ntheta0 = 0", "initial.theta0: unknown column; put it in [robots]"),
    ('[params]\nb = { dist = "uniform", low = 5, high = 1 }', "params.b.low = 5 > high = 1"),
    (
        '[sweep]\nmethod = "grid"\n[team]\nsize = 3\nspread = { dist = "uniform", low = 1, high = 2 }',
        'team.spread: method = "grid" takes numbers and grid axes only, not dist = "uniform"',
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_a_bad_team_spec_is_refused_naming_its_key(text, message):
    complete = text if "[sweep]" in text else "[sweep]\n" + text
    if "[team]" not in text:
        complete += "\n" + TEAM
    if "[robots]" not in text:
        complete += "\n" + ROBOTS
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)) as info:
        team.parse(complete)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ("b = 1.0", r"^params\.b: team \d+ \(n = \d, graph chain, sample \d+, replicate \d\): b\[\d+\] = -"),
        ("m = 0.0", r"^robots\.m: team 0 \(n = 2, graph chain, sample 0, replicate 0\): m\[0\] = 0: must be"),
        ("size = { grid = [2, 3, 5] }", r'^sweep\.supervisor = "theorem": team \d+ \(n = 5, graph complete,'
         r'.*not positive.*a smaller params\.delta_m\), set params\.c_m, or use supervisor "dwell"'),
    ],
)  # fmt: skip
def test_a_value_the_core_refuses_stops_the_sweep_before_anything_runs(tmp_path, edit, message):
    text = SPEC.replace("delta_m = 0.002", "delta_m = 0.02")  # the complete graph's bound fails at n = 5
    if edit.startswith("b "):
        text = text.replace(
            'b = { dist = "loguniform", low = 1, high = 6 }', 'b = { dist = "normal", mean = 0, std = 1 }'
        )
        text = text.replace('supervisor = ["theorem", "dwell"]', 'supervisor = "dwell"')
    elif edit.startswith("m "):
        text = text.replace('m = { dist = "uniform", low = 0.8, high = 1.2 }', edit)
    out = tmp_path / "out"
    with pytest.raises(InvalidInputError, match=message):
        team.run(team.parse(text), out, progress=False)
    assert not out.exists()


# --- the dataset --------------------------------------------------------------------------------


def test_the_tables_do_not_depend_on_threads_or_chunk_size(reference, tmp_path):
    spec = team.parse(SPEC)
    for threads, chunk in ((1, 5), (2, 37)):
        out = tmp_path / f"t{threads}-c{chunk}"
        team.run(spec, out, chunk=chunk, threads=threads, progress=False)
        data = load(out)
        pd.testing.assert_frame_equal(data.teams, reference.teams, check_exact=True)
        pd.testing.assert_frame_equal(data.switches, reference.switches, check_exact=True)
        assert len(list((out / "teams").glob("part-*.parquet"))) == -(-spec.n_teams // chunk)


def test_the_teams_table_is_simulate_team_run_on_the_spec(reference):
    teams, spec = reference.teams, reference.spec
    assert reference.complete and len(teams) == spec.n_teams == 96
    np.testing.assert_array_equal(teams["team"], np.arange(spec.n_teams))
    assert list(teams.columns) == [
        *team.ID_COLUMNS, *team.INPUT_COLUMNS, *(c for c in TEAM_LEVEL if c != "c_m"), *SUMMARY_OUTPUTS,
        *team.CLAIM_COLUMNS,
    ]  # fmt: skip
    assert list(reference.switches.columns) == list(SWITCH_COLUMNS)
    assert set(teams["status"]) == {"ok"} and set(teams["n"]) == {2, 3, 5}
    for t in (0, 41, 95):
        robots, settings = reference.inputs(t)
        assert settings["t_end"] == 6.0 * teams.loc[t, "n"] / 2 == teams.loc[t, "t_end"]
        result = simulate_team(robots, **settings, log_switches=3, record_every=10**6)
        again, row = result.summary.iloc[0], teams.iloc[t]
        for column in (
            "p_e_norm",
            "theta_e_norm",
            "phi_v",
            "n_switch",
            "t_enter",
            "c_m",
            "ratio_min",
            "sigma",
        ):
            assert row[column] == again[column] or (pd.isna(row[column]) and pd.isna(again[column])), column
        start = result.team_trajectory.iloc[0]  # the state at t_0, as the core computes it
        assert row["p_e_norm0"] == pytest.approx(start["p_e_norm"], rel=1e-12)
        assert row["phi_v0"] == pytest.approx(start["phi_v"], rel=1e-12)
        theta_err = np.abs(result.robots["theta"] - row["theta1"]).max()
        assert row["theta_err_max"] == theta_err
        assert row["settled"] == (row["entered"] and row["sigma"] == 1 and theta_err <= spec.theta_tol)
    counts = reference.switches.groupby("team").size().reindex(teams["team"], fill_value=0).to_numpy()
    np.testing.assert_array_equal(counts, np.minimum(teams["n_switch"].to_numpy(), 3))
    # claims as defined in docs/team.md: entered is the final state in L, so t_enter is its time
    np.testing.assert_array_equal(teams["entered"], teams["phi_v"] <= teams["delta_o"] ** 2)
    np.testing.assert_array_equal(teams["entered"], teams["t_enter"].notna())
    np.testing.assert_array_equal(teams["at_most_one_inside"], teams["n_switch_inside"] <= 1)
    # the team bound on c_m (docs/team.md), positive here, is what both supervisors used
    np.testing.assert_array_equal(teams["cm_bound"], teams["c_m"])
    theorem = teams["supervisor"] == "theorem"
    assert teams.loc[theorem, "premise_all"].all() and teams.loc[theorem, "phi_decreasing"].all()


def test_robots_are_common_random_numbers_across_sizes_graphs_and_arms(reference):
    spec = reference.spec
    by_id = {}
    for t in range(spec.n_teams):
        robots, _ = reference.inputs(t)
        row = reference.teams.iloc[t]
        by_id[t] = robots
        radius = np.hypot(robots["x0"], robots["y0"])
        assert (radius <= row["spread"]).all() and len(radius) == row["n"]
        assert (robots["m"] >= 0.8).all() and (robots["m"] <= 1.2).all() and (robots["d"] == 0.1).all()
        assert len(set(robots["b"])) == 1 and len(set(robots["sigma0"])) == 1
    teams = reference.teams
    for (_, _), group in teams.groupby(["draw", "replicate"]):
        ids = group["team"].to_numpy()
        largest = by_id[ids[np.argmax(group["n"].to_numpy())]]
        for t in ids:  # every team of one draw and replicate: the first n robots of the largest
            n = int(teams.loc[t, "n"])
            for column in ("x0", "y0", "theta0", "m"):
                np.testing.assert_array_equal(by_id[t][column], largest[column][:n])
    # the gains follow the draw, the starts the (draw, replicate)
    assert teams.groupby("draw")["b"].nunique().eq(1).all()
    assert teams.groupby(["draw", "replicate"])["sigma0"].nunique().eq(1).all()
    assert teams["sigma0"].nunique() == 2 and teams.groupby("draw")["spread"].nunique().eq(1).all()


def test_directories_holding_another_sweep_are_refused(reference, tmp_path):
    changed = team.parse(SPEC.replace("[2, 3, 5]", "[2, 4]").replace("seed = 5", "seed = 6"))
    with pytest.raises(InvalidInputError) as info:
        team.run(changed, reference.root, progress=False)
    message = str(info.value)
    assert "holds a different sweep" in message
    assert (
        "sweep.seed = 5 there, 6 here" in message
        and "team.size.grid = [2, 3, 5] there, [2, 4] here" in message
    )
    team.run(team.parse(SPEC), reference.root, progress=False)  # the same spec: nothing to do, accepted
    robots_spec = parse("[sweep]\nt_end = 0.01\n[initial]\nx0 = 1\ny0 = 0\ntheta0 = 0\n")
    with pytest.raises(InvalidInputError, match="holds a team sweep; use another --out"):
        runner.run(robots_spec, reference.root, progress=False)
    runner.run(robots_spec, tmp_path / "robots", progress=False)
    with pytest.raises(InvalidInputError, match="holds a sweep of single robots; use another --out"):
        team.run(team.parse(SPEC), tmp_path / "robots", progress=False)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    with pytest.raises(InvalidInputError, match=r"not empty and holds no sweep\.toml"):
        team.run(team.parse(SPEC), tmp_path / "mine", progress=False)


RESUME = (
    SPEC.replace("samples = 4", "samples = 8")
    .replace("t_end = 6.0", "t_end = 8.0")
    .replace('supervisor = ["theorem", "dwell"]', 'supervisor = "theorem"')
)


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
        "4",
    ]
    kill_then_resume(command, out / "teams", kills=2, n_chunks=-(-team.parse(RESUME).n_teams // 4))
    resumed = load(out)

    whole = tmp_path / "whole"
    team.run(team.parse(RESUME), whole, chunk=100, progress=False)
    expected = load(whole)
    pd.testing.assert_frame_equal(resumed.teams, expected.teams, check_exact=True)
    pd.testing.assert_frame_equal(resumed.switches, expected.switches, check_exact=True)


# --- reading it ---------------------------------------------------------------------------------


def test_summarize_prints_the_measured_numbers(reference, capsys):
    assert cli.main(["summarize", str(reference.root)]) == 0
    text = capsys.readouterr().out
    assert text == summarize(reference) + "\n"
    teams = reference.teams
    assert text.startswith(f"team sweep teams: {len(teams)} of {len(teams)} teams\n")
    assert "t_end = 6 s x (n/2)^1" in text
    examples = 0
    for arm, (graph, supervisor, _) in enumerate(reference.spec.arms):
        sub = teams[teams["arm"] == arm]
        block = text.split(f"arm {arm}: graph {graph}, supervisor {supervisor}, decouple true\n")[1].split(
            "\narm"
        )[0]
        assert f"teams {len(sub)} ({sub['n'].sum()} robots)" in block
        assert re.search(rf"settled\s+{sub['settled'].sum()} ", block)
        assert re.search(rf"n_switch(\s+\d+){{2}}\s+{np.quantile(sub['n_switch'], 0.5):.0f}\s", block)
        for n, by_n in sub.groupby("n"):
            line = re.search(rf"\n    n = {n} +(\d+) +([\d.]+)% +([\d.]+)% +(\d+) ", block)
            assert int(line[1]) == len(by_n) and float(line[3]) == pytest.approx(
                100 * by_n["settled"].mean(), abs=0.05
            )
            assert int(line[4]) == round(by_n["n_switch"].median())
        table = claims(sub, "team", TEAM_CLAIMS).set_index("group")
        for claim in ("premise_all", "phi_decreasing", "entered"):
            bad = sub.loc[~sub[claim], "team"]
            assert table.loc["all robots", claim] == len(bad)
            line = re.search(rf"\n      {re.escape(_PHRASES[claim])}\s+(\d+)[^\n]*", block)
            assert int(line[1]) == len(bad)
            if len(bad):
                assert f"e.g. team {bad.iloc[0]}" in line[0]
                examples += 1
    assert examples  # this small sweep has violations to name
    # an example team reruns to the same outcome
    example = int(re.search(r"not in L at t_end\s+\d+ \([^)]*\)\s+e\.g\. team (\d+)", text)[1])
    again = reference.rerun(example).summary.iloc[0]
    assert again["phi_v"] > again["delta_o"] ** 2 and again["n_switch"] == teams.loc[example, "n_switch"]


_PHRASES = {
    "premise_all": "a switch without 1)-2) (premise_all)",
    "phi_decreasing": "phi_bar_v not decreasing at switches outside L",
    "entered": "not in L at t_end",
}


def test_the_command_line_runs_a_team_spec_and_draws_its_figures(tmp_path, capsys):
    spec_file = tmp_path / "small.toml"
    spec_file.write_text(SPEC.replace("samples = 4", "samples = 2").replace("[2, 3, 5]", "[2, 3]"))
    out = tmp_path / "out"
    assert cli.main(["sweep", str(spec_file), "--out", str(out), "--no-progress", "--summary"]) == 0
    captured = capsys.readouterr()
    assert "32 teams (80 robots) = 2 draws (sobol) x 2 size x 2 replicates x 4 arms" in captured.err
    assert captured.out.startswith("team sweep teams: 32 of 32 teams")
    # finished: the same command with --dask (team sweeps run on Dask too) has nothing left to run
    assert cli.main(["sweep", str(spec_file), "--out", str(out), "--dask", "local:1"]) == 0
    assert "teams 0 robots in " in capsys.readouterr().err
    paths = team.plot_all(load(out), tmp_path / "figs")
    assert [p.name for p in paths] == ["settled.png", "t_enter.png"]
    for path in paths:
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_load_reads_a_team_sweep_still_running(reference, tmp_path):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "sweep.toml").write_text((reference.root / "sweep.toml").read_text())
    for folder in ("teams", "switches"):
        (partial / folder).mkdir()
        first = sorted((reference.root / folder).glob("part-*.parquet"))[0]
        (partial / folder / first.name).write_bytes(first.read_bytes())
    data = load(partial)
    assert not data.complete and 0 < len(data.teams) < data.spec.n_teams
    assert "INCOMPLETE" in summarize(data)
    pd.testing.assert_frame_equal(data.teams, reference.teams.iloc[: len(data.teams)])
