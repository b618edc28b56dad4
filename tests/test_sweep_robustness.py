"""Sweeps over the robustness options: the controller as an arm, the [world] table, and noise seeds
that are a function of the robot id (independent across robots, the same in any chunking)."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

import passwmr
from passwmr import InvalidInputError, SphereWorld
from passwmr.sweep import load, parse, runner, sampling
from passwmr.sweep.bounds import bound_columns
from passwmr.sweep.spec import Arm, Derived, differences

HEAD = """
[sweep]
samples = 6
replicates = 2
seed = 5
dt = 2e-3
t_end = 4.0
{sweep}
[params]
b = 2.0
k_w = 4.0
b_w = 4.0
tau_d = 0.5
{params}
[initial]
radius = {{ dist = "uniform", low = 1.0, high = 2.5 }}
bearing = {{ dist = "uniform", low = "-pi", high = "pi" }}
theta0 = {{ dist = "uniform", low = -1, high = 1 }}
{rest}
"""


def spec_text(sweep: str = "", params: str = "", rest: str = "") -> str:
    return HEAD.format(sweep=sweep, params=params, rest=rest)


WORLD = """
[world]
obstacles = [[0.6, 0.0, 0.25], [-0.4, "0.45", 0.2]]
radius = 4
center = [0.1, 0]
"""


def test_the_controller_is_an_arm_and_the_baseline_ignores_the_supervisor_list():
    spec = parse(spec_text('supervisor = ["theorem", "dwell"]\ndecouple = [true, false]\n'
                           'controller = ["polar", "switching"]'))  # fmt: skip
    assert spec.controllers == ("polar", "switching")
    assert spec.arm_settings == [
        Arm("none", True, "polar"),
        Arm("theorem", True, "switching"), Arm("theorem", False, "switching"),
        Arm("dwell", True, "switching"), Arm("dwell", False, "switching"),
    ]  # fmt: skip
    assert spec.arms == [(a.supervisor, a.decouple) for a in spec.arm_settings]
    assert spec.n_robots == 6 * 2 * 5
    assert spec.settings(0) == {
        "dt": 2e-3, "t_end": 4.0, "supervisor": "dwell", "decouple": True, "controller": "polar",
        "world": None, "switching": "grid",
    }  # fmt: skip
    assert [spec.arm_name(i) for i in (0, 2)] == ["polar baseline", "switching, theorem, decouple false"]
    assert parse(spec_text('controller = "polar"')).arm_settings == [Arm("none", True, "polar")]
    # the default is the switching law alone, and the arms of a spec without the key are unchanged
    plain = parse(spec_text('supervisor = ["theorem", "dwell"]'))
    assert plain.controllers == ("switching",) and plain.arms == [("theorem", True), ("dwell", True)]


def test_the_world_table_parses_round_trips_and_is_part_of_the_spec():
    spec = parse(spec_text(rest=WORLD))
    assert spec.world == SphereWorld(
        obstacles=((0.6, 0.0, 0.25), (-0.4, 0.45, 0.2)), radius=4.0, center=(0.1, 0.0), kappa=4.0
    )
    assert spec.settings(0)["world"] is spec.world
    assert parse(spec.to_toml()) == spec
    assert parse(spec_text(rest="[world]\n")).world == SphereWorld()  # every key has a default
    moved = parse(spec_text(rest=WORLD.replace("[-0.4,", "[-0.3,")))
    assert differences(spec.canonical(), moved.canonical()) == [
        "world.obstacles = [[0.6, 0.0, 0.25], [-0.4, 0.45, 0.2]] there,"
        " [[0.6, 0.0, 0.25], [-0.3, 0.45, 0.2]] here"
    ]
    assert differences(parse(spec_text()).canonical(), spec.canonical())[0] == (
        "world.center = (absent) there, [0.1, 0.0] here"
    )


def test_a_column_may_be_an_expression_of_others():
    spec = parse(spec_text(params='noise_x = { grid = [0.0, 0.01] }\nnoise_y = "noise_x"\nd = 0.2\n'
                                  'd_hat = "(d + noise_x * radius) / 2"'))  # fmt: skip
    assert spec.params["noise_y"] == Derived("noise_x", ("noise_x",))
    assert [k for k, _ in spec.grid_axes] == ["noise_x"] and "noise_y" not in spec.varied
    assert parse(spec.to_toml()) == spec
    _, cols = sampling.robots(spec, 0, spec.n_robots)
    np.testing.assert_array_equal(cols["noise_y"], cols["noise_x"])
    np.testing.assert_allclose(cols["d_hat"], (0.2 + cols["noise_x"] * cols["radius"]) / 2, rtol=1e-15)
    assert set(cols["noise_x"]) == {0.0, 0.01}


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ('d_hat = "d * zeta"', "params.d_hat = \"d * zeta\": 'zeta' is not a column"),
        ('d_hat = "sqrt(d)"', "params.d_hat = \"sqrt(d)\": 'sqrt(d)' is not allowed; an expression"),
        ('d_hat = "d ** 2"', "params.d_hat = \"d ** 2\": 'd ** 2' is not allowed"),
        ('d_hat = "2 * d"', 'params.d_hat = "2 * d": d is not given in [params] or [initial]'),
        ('d = "b"\nd_hat = "d"', 'params.d_hat = "d": d is itself an expression; name drawn or fixed'),
    ],
)  # fmt: skip
def test_a_bad_expression_of_columns_is_refused_naming_its_key(params, message):
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)):
        parse(spec_text(params=params))
    with pytest.raises(InvalidInputError, match=r'^initial\.theta0 = "b": an expression of columns belongs'):
        parse(spec_text().replace('theta0 = { dist = "uniform", low = -1, high = 1 }', 'theta0 = "b"'))


BAD = [
    ('controller = "pid"', "", 'sweep.controller = "pid": expected one of switching, polar'),
    ("controller = []", "", "sweep.controller = []: give at least one"),
    ('controller = ["polar", "polar"]', "", 'sweep.controller = ["polar", "polar"]: listed twice'),
    (
        "",
        "[world]\nobstacle = []",
        "world.obstacle: unknown key; [world] takes obstacles, radius, center, kappa",
    ),
    ("", "[world]\nobstacles = [1, 2, 3]", "world.obstacles[0] = 1: expected [x, y, r]"),
    ("", "[world]\nobstacles = [[1, 2, 0.1], [1, 2]]", "world.obstacles[1] = [1, 2]: expected [x, y, r]"),
    ("", '[world]\nobstacles = [[1, 2, "r"]]', 'world.obstacles[0][2] = "r": not a number'),
    ("", "[world]\nobstacles = {x = 1}", "world.obstacles = {'x': 1}: expected a list of [x, y, r]"),
    ("", '[world]\nradius = "inf"', "world.radius = inf: must be finite"),
    ("", "[world]\ncenter = [1, 2, 3]", "world.center = [1, 2, 3]: expected [x, y]"),
    ("", "[world]\nkappa = true", "world.kappa = True: expected a number, got a boolean"),
    ("", "world = 3", "world: expected a table [world]"),
]


@pytest.mark.parametrize(("sweep", "rest", "message"), BAD, ids=[m.split(":")[0] for *_, m in BAD])
def test_a_bad_controller_or_world_is_refused_naming_its_key(sweep, rest, message):
    text = spec_text(sweep, rest=rest) if not rest.startswith("world =") else rest + "\n" + spec_text(sweep)
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)):
        parse(text)


@pytest.mark.parametrize(
    ("sweep", "params", "rest", "message"),
    [
        ("", "", "[world]\nkappa = 0.5", r"^world\.kappa = 0\.5: must be finite and >= 1"),
        ("", "", "[world]\nobstacles = [[1, 0, 0.3], [1.4, 0, 0.2]]", r"^world\.obstacles = 1: .*overlap"),
        ("", "", "[world]\nradius = 2\nobstacles = [[1.5, 0, 0.6]]",
         r"^world\.obstacles = 0: .*inside the world"),
        ('supervisor = "dwell"', "", "[world]\nradius = 1.5",
         r"^initial\.radius: robot \d+ \(sample \d+, replicate \d\): x0\[\d+\] = .*not in the free space"),
        ('supervisor = "theorem"', "", WORLD,
         r'^sweep\.supervisor = "theorem": robot 0 .*c_m\[0\] = NaN.*set params\.c_m \(the bound \(15\) does'
         r' not apply in a \[world\]\) or use supervisor "dwell"'),
        ('controller = "polar"', "k_inner = -1", "",
         r"^params\.k_inner: robot 0 \(sample 0, replicate 0\): k_inner\[0\] = -1: must be > 0"),
    ],
)  # fmt: skip
def test_a_world_or_baseline_gain_the_core_refuses_stops_the_sweep_before_it_runs(
    tmp_path, sweep, params, rest, message
):
    spec = parse(spec_text(sweep, params, rest))
    out = tmp_path / "out"
    with pytest.raises(InvalidInputError, match=message):
        runner.run(spec, out, progress=False)
    assert not out.exists()


def _rerun_matches(data, robots):
    """Every listed robot's row is `simulate` on its inputs and its arm's settings, exactly."""
    for robot in robots:
        inputs, _ = data.inputs(robot)
        arm = int(data.robots.loc[robot, "arm"])
        again = passwmr.simulate(inputs, **data.spec.settings(arm), log_switches=0).summary.iloc[0]
        row = data.robots.iloc[robot]
        for column in (
            "x",
            "y",
            "theta",
            "v",
            "phi",
            "n_switch",
            "t_enter",
            "effort",
            "status",
            "noise_seed",
        ):
            assert row[column] == again[column] or (pd.isna(row[column]) and pd.isna(again[column])), column


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    text = spec_text('supervisor = ["theorem", "dwell"]\ncontroller = ["switching", "polar"]\nt_end = 8.0')
    out = tmp_path_factory.mktemp("baseline") / "out"
    runner.run(parse(text.replace("t_end = 4.0\n", "")), out, chunk=7, progress=False)
    return load(out)


def test_a_controller_sweep_runs_each_arm_on_the_same_robots(baseline):
    robots, spec = baseline.robots, baseline.spec
    assert baseline.complete and len(robots) == 6 * 2 * 3 and spec.t_end == 8.0
    assert list(robots["controller"].unique()) == ["switching", "polar"]
    assert robots.columns.get_loc("controller") == robots.columns.get_loc("decouple") + 1
    polar = robots["controller"].to_numpy() == "polar"
    np.testing.assert_array_equal(robots["arm"].to_numpy() == 2, polar)
    assert set(robots.loc[polar, "supervisor"]) == {"none"} and robots.loc[polar, "decouple"].all()
    assert (robots.loc[polar, "n_switch"] == 0).all() and not robots.loc[polar, "hypothesis_ok"].any()
    # common random numbers: the three arms of a draw and replicate start from the same state
    starts = robots.groupby(["sample", "replicate"])[["x0", "y0", "theta0"]].nunique()
    assert (starts == 1).all().all()
    # final errors: rho and the wrapped heading error; the baseline settles on them
    np.testing.assert_allclose(robots["rho"], np.hypot(robots["x"], robots["y"]))
    error, theta = robots["heading_error"].to_numpy(), robots["theta"].to_numpy()
    assert ((-np.pi < error) & (error <= np.pi)).all()
    np.testing.assert_allclose(np.exp(1j * error), np.exp(1j * theta), atol=1e-12)
    sub = robots[polar]
    np.testing.assert_array_equal(sub["settled"], sub["entered"] & (sub["heading_error"].abs() <= 0.01))
    assert sub["settled"].sum() >= 1 and (robots.loc[polar, "effort"] > 0).all()
    _rerun_matches(baseline, [0, 1, 2, 17, 35])


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    # obstacles between the starts (radius 1 to 2.5) and the goal: the baseline drives straight at them
    text = spec_text(
        'supervisor = "dwell"\ncontroller = ["switching", "polar"]', "",
        WORLD + "\n[plot]\nheatmap = [\"radius\", \"bearing\"]",
    )  # fmt: skip
    out = tmp_path_factory.mktemp("world") / "out"
    runner.run(parse(text.replace("t_end = 4.0", "t_end = 6.0")), out, progress=False)
    return load(out)


def test_a_world_sweep_reports_collisions_and_no_bound_15(world):
    robots = world.robots
    assert world.spec.world is not None and len(robots) == 6 * 2 * 2
    assert robots["cm_bound"].isna().all() and robots["c_m"].isna().all()
    assert not robots["hypothesis_ok"].any()  # dwell, c_m = NaN: Theorem 1's c_m is not known
    collided = robots["status"] == "collided"
    assert collided.any() and set(robots["status"]) <= {"ok", "collided"}
    assert robots.loc[collided, "t_enter"].isna().all() and not robots.loc[collided, "entered"].any()
    _rerun_matches(world, [*robots.loc[collided, "robot"].iloc[:3], 0, 5])
    # the same spec without the world is another sweep: refused on the same directory
    plain = parse(world.spec.to_toml().replace("[world]", "[old]").split("[old]")[0])
    with pytest.raises(
        InvalidInputError, match=r"holds a different sweep.*world\.kappa = 4\.0 there, \(absent\)"
    ):
        runner.run(plain, world.root, progress=False)


NOISY = spec_text(
    'supervisor = "dwell"',
    "noise_x = 0.02\nnoise_y = 0.02\nnoise_theta = 0.05\nnoise_v = 0.05\nnoise_w = 0.05\nt_c = 0.01",
)


def test_noise_seeds_are_the_robot_ids_distinct_and_the_same_in_any_chunking(tmp_path):
    spec = parse(NOISY)
    frames = []
    for chunk in (1, 5, 64):
        out = tmp_path / f"c{chunk}"
        runner.run(spec, out, chunk=chunk, threads=1 if chunk == 5 else None, progress=False)
        frames.append(load(out))
    for data in frames[1:]:
        pd.testing.assert_frame_equal(data.robots, frames[0].robots, check_exact=True)
        pd.testing.assert_frame_equal(data.switches, frames[0].switches, check_exact=True)
    robots = frames[0].robots
    np.testing.assert_array_equal(robots["noise_seed"], robots["robot"].astype(float))
    _rerun_matches(frames[0], [0, 7, 11])


def test_replicates_differ_only_by_their_noise(tmp_path):
    # fixed initial conditions: the replicates of a sample are one robot, but for the noise stream
    fixed = NOISY.split("[initial]")[0] + "[initial]\nx0 = 1.5\ny0 = -0.5\ntheta0 = 0.3\n"
    fixed = fixed.replace("samples = 6", "samples = 1").replace("replicates = 2", "replicates = 4")
    for params, distinct in (("", 4), ("noise_seed = 9\n", 1)):
        out = tmp_path / f"n{distinct}"
        runner.run(parse(fixed.replace("[initial]", params + "[initial]")), out, progress=False)
        robots = load(out).robots
        assert robots["noise_seed"].nunique() == distinct
        assert robots[["x", "y", "theta", "v", "w"]].drop_duplicates().shape[0] == distinct
    quiet = re.sub(r"noise_\w+ = [0-9.]+\n", "", fixed)
    out = tmp_path / "quiet"
    runner.run(parse(quiet), out, progress=False)
    robots = load(out).robots
    assert robots["noise_seed"].nunique() == 4  # set, but without noise it changes nothing
    assert robots[["x", "y", "theta", "v", "w", "effort"]].drop_duplicates().shape[0] == 1
    assert not math.isnan(robots["x"].iloc[0])


def test_a_sweep_whose_robots_diverge_reports_them(tmp_path):
    # stiff gains under a 20 ms zero-order hold: b t_c / m = 3, k_inner t_c = 4: |v| grows
    # 2- or 3-fold every period until it is not finite
    text = spec_text(
        'supervisor = "dwell"\ncontroller = ["switching", "polar"]', "t_c = 0.02\nk_inner = 200.0"
    )
    text = text.replace("b = 2.0", "b = 150.0\nk_v = 2e4\ndelta_o = 10.0").replace("k_w = 4.0", "k_w = 400.0")
    runner.run(parse(text.replace("t_end = 4.0", "t_end = 12.0")), tmp_path / "out", progress=False)
    robots = load(tmp_path / "out").robots
    assert (robots["status"] == "diverged").all() and not robots["settled"].any()
    assert robots["t_enter"].isna().all() and not robots["entered"].any()
    # a diverged state may hold inf or NaN in any component, theta included: no warning, NaN out
    summary = robots.iloc[:3].copy()
    summary["theta"] = [np.inf, np.nan, 3 * np.pi]
    columns = bound_columns(summary, np.ones(3, dtype=bool), 10.0, 0.01, polar=True)
    np.testing.assert_allclose(columns["heading_error"], [np.nan, np.nan, np.pi])
    assert not columns["settled"].any()
