"""Teams of robots (Sec. V): the Fig. 6 preset's outcome, the core against the numpy reference to
1e-9 on random teams, the input rules (n >= 2, one value per team for team-level columns, errors
naming column, row, value, team and robot), and the API's shape."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from ctrl_c import assert_ctrl_c_interrupts

from passwmr.errors import InvalidInputError
from passwmr.figures import team as figures
from passwmr.team import COLUMNS, TEAM_LEVEL, presets, reference, simulate_team
from passwmr.team._result import (
    SUMMARY_OUTPUTS,
    SWITCH_COLUMNS,
    TEAM_TRAJECTORY_COLUMNS,
    TRAJECTORY_COLUMNS,
)

TOLERANCE = 1e-9
STATE = ["x", "y", "theta", "v", "w"]


def random_teams(n_teams: int, seed: int) -> dict[str, np.ndarray]:
    """Teams of 2..5 robots with random plants, gains and switching constants, ids shuffled."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(2, 6, n_teams)
    total = int(sizes.sum())

    def per_team(low, high):
        return np.repeat(rng.uniform(low, high, n_teams), sizes)

    return {
        "team": np.repeat(rng.permutation(1000)[:n_teams], sizes),
        "x0": rng.uniform(-2, 2, total),
        "y0": rng.uniform(-2, 2, total),
        "theta0": rng.uniform(-np.pi, np.pi, total),
        "v0": rng.uniform(-0.3, 0.3, total),
        "w0": rng.uniform(-0.5, 0.5, total),
        "m": rng.uniform(0.5, 2, total),
        "inertia": rng.uniform(0.5, 2, total),
        "d": rng.uniform(0.05, 0.4, total),
        "sigma0": np.repeat(rng.choice([1.0, 2.0], n_teams), sizes),
        "b": per_team(1.5, 4),
        "k_v": per_team(1, 3),
        "b_w": per_team(2, 4),
        "k_w": per_team(3, 8),
        "k_theta": per_team(0.2, 2),
        "theta1": per_team(-0.3, 0.3),
        "theta2": per_team(1.2, 1.9),
        "delta_o": per_team(0.1, 0.3),
        "delta_m": per_team(0.003, 0.008),
        "tau_d": per_team(0, 1),
    }


def max_deviation(a: pd.DataFrame, b: pd.DataFrame, columns: list[str], relative: bool = False) -> float:
    """The largest |a - b|, relative to max(1, |b|) if asked; equal values (NaN with NaN, inf with
    inf) count 0, NaN against a number counts inf."""
    x, y = a[columns].to_numpy(float), b[columns].to_numpy(float)
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    with np.errstate(invalid="ignore"):
        diff = np.abs(x - y) / (np.maximum(1.0, np.abs(y)) if relative else 1.0)
    diff = np.where(same, 0.0, np.where(np.isnan(diff), np.inf, diff))
    return float(diff.max()) if x.size else 0.0


# --- Fig. 6 -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fig6_result():
    p = presets.fig6()
    return p, simulate_team(p.robots, **p.settings)


def test_fig6_preset_converges_to_a_common_point_and_heading(fig6_result):
    p, result = fig6_result
    s = result.summary.iloc[0]
    bound = math.sqrt(2 / s["k_v"]) * s["delta_o"]  # ||p_e|| on the level set (chain)
    assert len(p.robots) == 4 and s["n"] == 4 and s["status"] == "ok"
    assert s["n_switch"] == 6 and s["n_switch_inside"] == 1 and s["sigma"] == 1
    assert s["premise_all"] and s["phi_decreasing"] and s["ratio_min"] >= s["c_m"]
    # n_switch == 6 and t_enter == 23.025 are regression snapshots of the core, checked beside by
    # the independent team reference (test_fig6_snapshots_are_the_team_references_too) and by the
    # team trajectory and log here
    assert s["t_enter"] == pytest.approx(23.025, abs=1e-9)
    assert_fig6_log_and_trajectory_agree(p, result)
    assert s["p_e_norm"] < 0.1 * bound and s["phi_v"] <= s["delta_o"] ** 2
    assert s["theta_e_norm"] < 1e-9
    final = result.robots
    np.testing.assert_allclose(final["theta"], s["theta1"], atol=1e-9)
    # On T_1 the x coordinates agree; the y offsets left after the last switch stay.
    assert np.ptp(final["x"]) < 1e-6 and 0 < s["dist"] < 1e-4
    spread = max(np.ptp(final["x"]), np.ptp(final["y"]))
    assert spread < 0.02, "the four robots end at one point"
    start = max(np.ptp(p.robots["x0"]), np.ptp(p.robots["y0"]))
    assert spread < 0.01 * start
    # The switches alternate, each with the team slow and near T_sigma.
    log = result.switches
    assert list(log["sigma"]) == [2, 1, 2, 1, 2, 1]
    assert (log["dist"] <= s["delta_m"]).all() and (log["kappa_v"] <= s["kappa_max"]).all()
    assert result.trajectory is not None and result.team_trajectory is not None


FIG6_PHI = [
    6.955267498666274,
    0.74525282730855,
    0.1753456558947613,
    0.0441264988479675,
    0.012239320685395965,
    0.0012843752251641713,
]  # phi_bar_v at the 6 switches, as t_enter


def assert_fig6_log_and_trajectory_agree(p, result):
    """The summary recomputed from the log and the team trajectory (recorded every 20 steps)."""
    s, log, tr = result.summary.iloc[0], result.switches, result.team_trajectory
    level = s["delta_o"] ** 2
    outside = log["phi_v"].to_numpy() > level
    assert (np.diff(log["phi_v"].to_numpy()[outside]) < 0).all() and (~outside).sum() == 1
    assert list(outside) == [True] * 5 + [False]  # the 6th switch corrects sigma inside L
    # t_enter lies in the last recorded gap from outside to inside, and the team stays in
    inside = tr["phi_v"].to_numpy() <= level
    first = np.flatnonzero(~inside)[-1] + 1
    assert inside[first:].all() and tr["t"].iloc[first - 1] < s["t_enter"] <= tr["t"].iloc[first]
    assert (log["dist"] <= s["delta_m"]).all() and (log["kappa_v"] <= s["kappa_max"]).all()
    np.testing.assert_allclose(log["phi_v"], FIG6_PHI, rtol=1e-6)


def test_fig6_snapshots_are_the_team_references_too():
    """Provenance of the Fig. 6 snapshots: the numpy team reference, an independent implementation
    of docs/team.md, gives the same 6 switches, t_enter = 23.025 and phi_bar_v at the switches."""
    p = presets.fig6()
    result = reference.simulate_team(p.robots, **p.settings)
    s = result.summary.iloc[0]
    assert s["n_switch"] == 6 and s["t_enter"] == pytest.approx(23.025, abs=1e-9)
    assert_fig6_log_and_trajectory_agree(p, result)


def test_fig6_figures_are_written(fig6_result, tmp_path):
    paths = figures.fig6(tmp_path)
    assert [path.name for path in paths] == ["fig6_paths.png", "fig6_series.png"]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000


# --- the core against the reference -------------------------------------------------------------


@pytest.mark.crosscheck
@pytest.mark.parametrize(
    ("graph", "supervisor", "decouple"),
    [("chain", "theorem", True), ("complete", "theorem", True), ("chain", "dwell", False),
     ("complete", "dwell", True)],
)  # fmt: skip
def test_core_matches_reference(graph, supervisor, decouple):
    teams = random_teams(40, seed=7 + 3 * (graph == "complete") + (supervisor == "dwell"))
    kw = dict(graph=graph, dt=2e-3, t_end=20.0, supervisor=supervisor, decouple=decouple, log_switches=1000)
    core, ref = simulate_team(teams, **kw), reference.simulate_team(teams, **kw)
    cs, rs = core.summary, ref.summary

    assert cs["n_switch"].sum() > 40, "the check needs switching teams"
    for col in ["team", "i", "k", "sigma", "premise"]:
        np.testing.assert_array_equal(core.switches[col], ref.switches[col], err_msg=col)
    exact = ["team", "n", "sigma", "n_switch", "n_switch_inside", "phi_decreasing", "premise_all", "status"]
    for col in exact:
        np.testing.assert_array_equal(cs[col], rs[col], err_msg=col)
    np.testing.assert_array_equal(core.robots[["team", "robot", "row"]], ref.robots[["team", "robot", "row"]])

    floats = ["p_e_norm", "theta_e_norm", "phi_v", "phi_w", "kappa_v", "dist", "t_last_switch", "t_enter",
              "c_m", "kappa_max", "ratio_min"]  # fmt: skip
    np.testing.assert_array_equal(cs[floats].isna(), rs[floats].isna())
    assert max_deviation(cs, rs, floats) <= TOLERANCE
    assert max_deviation(core.robots, ref.robots, STATE) <= TOLERANCE
    logged = ["t", "p_e_norm", "theta_e_norm", "phi_v", "kappa_v", "dist", "ratio"]
    assert max_deviation(core.switches, ref.switches, logged) <= TOLERANCE


@pytest.mark.crosscheck
def test_trajectories_and_divergence_agree():
    teams = random_teams(6, seed=5)
    # One more team whose stiff spring RK4 cannot follow at this dt: it diverges, alone.
    blow = {k: np.r_[v, v[:2]] for k, v in teams.items()}
    blow["team"][-2:] = 5000
    blow["k_v"][-2:] = 1e6
    kw = dict(dt=0.02, t_end=8.0, supervisor="dwell", record_every=10, graph="complete")
    core, ref = simulate_team(blow, **kw), reference.simulate_team(blow, **kw)
    status = dict(zip(core.summary["team"], core.summary["status"], strict=True))
    assert status.pop(5000) == "diverged" and set(status.values()) == {"ok"}
    np.testing.assert_array_equal(core.summary["status"], ref.summary["status"])
    assert np.isnan(core.summary["t_enter"].iloc[-1])
    for name in ("trajectory", "team_trajectory"):
        c, r = getattr(core, name), getattr(ref, name)
        keys = [k for k in ("team", "robot", "k", "sigma") if k in c.columns]
        np.testing.assert_array_equal(c[keys], r[keys], err_msg=name)
        values = [k for k in c.columns if k not in keys]
        # The diverging team's states grow to ~1e280 before they overflow: compare relatively.
        assert max_deviation(c, r, values, relative=True) <= TOLERANCE, name
    assert core.trajectory["team"].eq(5000).sum() < core.trajectory["team"].eq(teams["team"][0]).sum()


def test_reference_constants_agree_with_the_closed_forms():
    # lambda = 2 + 2 cos(pi/n); a_hi = 1 (chain), n / (2 - 2 cos(pi/n)) (complete).
    for n in range(2, 9):
        lam, chain = reference.constants("chain", n)
        _, complete = reference.constants("complete", n)
        assert lam == pytest.approx(2 + 2 * math.cos(math.pi / n), rel=1e-12)
        assert chain == pytest.approx(1.0, rel=1e-12)
        assert complete == pytest.approx(n / (2 - 2 * math.cos(math.pi / n)), rel=1e-12)


# --- input rules --------------------------------------------------------------------------------

PAIR = {"team": [0, 0, 1, 1], "x0": [0.0, 1.0, 2.0, 3.0], "y0": 0.0, "theta0": 0.0}


def run(robots=None, **settings):
    return simulate_team(PAIR if robots is None else robots, t_end=0.01, **settings)


def test_a_team_of_one_robot_is_refused():
    with pytest.raises(InvalidInputError) as info:
        run({"team": [4, 4, 5], "x0": [0.0, 1.0, 2.0], "y0": 0.0, "theta0": 0.0})
    assert str(info.value) == "team[2] = 5: team 5 has 1 robot; a team needs n >= 2 robots"
    assert isinstance(info.value, ValueError)
    with pytest.raises(InvalidInputError, match="team 3 has 1 robot"):
        run({"team": 3, "x0": 1.0, "y0": 0.0, "theta0": 0.0})


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("m", 0.0, "m[3] = 0: must be > 0 (team 1, robot 1)"),
        ("inertia", -1.0, "inertia[3] = -1: must be > 0 (team 1, robot 1)"),
        ("d", -0.5, "d[3] = -0.5: must be >= 0 (team 1, robot 1)"),
        ("y0", math.nan, "y0[3] = NaN: must be finite (team 1, robot 1)"),
        ("team", 1.5, "team[3] = 1.5: a team id must be an integer"),
        ("robot", -1.0, "robot[3] = -1: a robot index must be an integer >= 0"),
        ("robot", 0.0, "robot[3] = 0: team 1 has robot 0 twice (rows 2 and 3)"),
        ("robot", 5.0, "robot[3] = 5: team 1 has 2 robots, so its robot indices must be 0..1"),
        ("k_theta", 2.0, "k_theta[3] = 2: team 1 has k_theta = 1 at row 2; a team-level column must be"),
        ("sigma0", 2.0, "sigma0[3] = 2: team 1 has sigma0 = 1 at row 2"),
    ],
)
def test_bad_value_names_column_row_value_team_and_robot(column, value, message):
    values = {"robot": [0.0, 1.0, 0.0, value]}.get(column, [1.0, 1.0, 1.0, value])
    if column == "team":
        values = [0.0, 0.0, 1.0, value]
    with pytest.raises(InvalidInputError) as info:
        run({**PAIR, column: values})
    assert str(info.value).startswith(message)


def test_team_level_values_are_checked_on_every_row():
    with pytest.raises(InvalidInputError, match=r"^k_w\[0\] = -2: must be > 0 \(team 0, robot 0\)"):
        run({**PAIR, "k_w": -2.0})
    with pytest.raises(InvalidInputError, match=r"^c_m\[0\] = NaN: the team bound on c_m is not positive"):
        run({**PAIR, "theta1": -math.pi / 2})
    dwell = run({**PAIR, "theta1": -math.pi / 2}, supervisor="dwell").summary
    assert dwell["c_m"].isna().all() and dwell["kappa_max"].isna().all()


@pytest.mark.parametrize(
    ("setting", "value", "message"),
    [
        ("graph", "star", 'graph = "star": expected "chain" or "complete"'),
        ("supervisor", "theorme", 'supervisor = "theorme": expected "theorem" or "dwell"'),
        ("dt", 0.0, "dt = 0"),
        ("record_every", 0, "record_every = 0: must be >= 1"),
        ("threads", 0, "threads = 0: must be >= 1"),
        ("log_switches", -1, "log_switches = -1: must be >= 0"),
    ],
)
def test_bad_setting_is_named(setting, value, message):
    with pytest.raises(InvalidInputError, match="^" + message):
        run(**{setting: value})
    with pytest.raises(InvalidInputError, match="^" + message):
        reference.simulate_team(PAIR, t_end=0.01, **{setting: value})


def test_structural_problems_are_named():
    with pytest.raises(InvalidInputError, match="unknown column 'x_d'"):
        run({**PAIR, "x_d": 1.0})
    with pytest.raises(InvalidInputError, match="required column 'team' is missing"):
        run({"x0": [0.0, 1.0], "y0": 0.0, "theta0": 0.0})
    with pytest.raises(InvalidInputError, match="y0: has 2 values but team has 4"):
        run({**PAIR, "y0": [0.0, 1.0]})


# --- the API ------------------------------------------------------------------------------------


def test_tables_have_their_documented_columns():
    result = run(record_every=5, log_switches=0)
    team_inputs = [c for c in TEAM_LEVEL if c != "c_m"]
    assert list(result.summary.columns) == ["team", "n", *team_inputs, *SUMMARY_OUTPUTS]
    assert list(result.robots.columns)[:3] == ["team", "robot", "row"]
    assert set(COLUMNS) - {"team", "robot"} - set(TEAM_LEVEL) < set(result.robots.columns)
    assert list(result.switches.columns) == list(SWITCH_COLUMNS)
    assert list(result.trajectory.columns) == list(TRAJECTORY_COLUMNS)
    assert list(result.team_trajectory.columns) == list(TEAM_TRAJECTORY_COLUMNS)
    assert result.summary["n_switch"].dtype == np.int64 and result.summary["premise_all"].dtype == bool
    assert run().trajectory is None and run().team_trajectory is None


def test_row_order_does_not_matter_and_robot_defaults_to_input_order():
    teams = random_teams(5, seed=2)
    kw = dict(t_end=3.0, dt=2e-3)
    base = simulate_team(teams, **kw)
    frame = pd.DataFrame(teams)
    frame["robot"] = frame.groupby("team").cumcount()
    shuffled = frame.sample(frac=1.0, random_state=0)
    moved = simulate_team(shuffled, **kw)
    pd.testing.assert_frame_equal(base.summary, moved.summary)
    cols = ["team", "robot", *STATE]
    pd.testing.assert_frame_equal(base.robots[cols], moved.robots[cols])
    # Without `robot`, a team's rows are its chain in input order.
    robots = base.robots
    for _, group in robots.groupby("team"):
        assert list(group["robot"]) == list(range(len(group)))
        assert (np.diff(group["row"]) > 0).all()


def test_results_do_not_depend_on_the_thread_count():
    teams = random_teams(12, seed=4)
    one = simulate_team(teams, t_end=4.0, dt=2e-3, threads=1)
    two = simulate_team(teams, t_end=4.0, dt=2e-3, threads=2)
    pd.testing.assert_frame_equal(one.summary, two.summary)
    pd.testing.assert_frame_equal(one.robots, two.robots)


def test_ctrl_c_raises_keyboard_interrupt_promptly():
    assert_ctrl_c_interrupts(
        "from passwmr.team import simulate_team",
        'simulate_team({"team": [0] * 3 + [1] * 3, "x0": [0.0, 1.0, 2.0] * 2, "y0": 1.0, "theta0": 0.0}, '
        "t_end=1e5)",
    )
