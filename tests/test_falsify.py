"""passwmr falsify: the search finds Theorem 1's known failures, reproduces them, and refuses bad input."""

from __future__ import annotations

import numpy as np
import pytest

import passwmr
from passwmr.cli import main
from passwmr.errors import InvalidInputError
from passwmr.falsify import falsify
from passwmr.falsify.margins import CLAIMS, margins, violated

pytest.importorskip("cmaes")

# A shrunk counterexample of box B (sweeps/falsification): phi_v rises between its first two switches.
ROBOT = {"m": 1.0, "inertia": 1.0, "d": 0.05, "k_v": 2.0e4, "delta_o": 10.0, "delta_m": 0.005,
         "theta1": 0.0, "b": 27.0, "b_w": 100.0, "k_w": 1000.0, "theta2": 0.86, "tau_d": 0.06}  # fmt: skip
START = {"x0": 0.54, "y0": 0.23, "theta0": 0.22}


def spec(**params) -> dict:
    return {
        "sweep": {"supervisor": "theorem", "dt": 1e-3, "t_end": 3.0},
        "params": {**ROBOT, **params},
        "initial": dict(START),
    }


NEAR = spec(b={"dist": "uniform", "low": 26.0, "high": 28.0},
            k_w={"dist": "loguniform", "low": 900.0, "high": 1100.0})  # fmt: skip
SAFE = spec(b={"dist": "loguniform", "low": 200.0, "high": 300.0})  # high damping: no failure seen


def test_theorem1_phi_decreasing_counterexample_is_real():
    r = passwmr.simulate({**ROBOT, **START}, dt=1e-3, t_end=3.0, log_switches=64, switching="grid")
    assert not r.summary["phi_decreasing"].iloc[0]
    assert r.summary["c_m"].iloc[0] * 10.0 >= 10 * 0.005  # the hypothesis c_m delta_o >= 10 delta_m
    phi = r.switches["phi"].to_numpy()
    assert phi[1] > phi[0] > 100.0  # both switches outside L, and phi_v went up between them


def test_falsify_finds_the_failure_in_a_box_around_it(tmp_path):
    result = falsify(NEAR, claim="phi_decreasing", budget=200, seed=1, out=tmp_path)
    assert result.found and 1 <= result.first <= 200
    ce = result.counterexamples
    assert (ce["margin"] <= 0).all() and (ce["claim"] == "phi_decreasing").all()
    assert (tmp_path / "counterexamples.parquet").exists() and (tmp_path / "search.parquet").exists()
    assert len(result.search) == result.simulations


def test_counterexample_row_reproduces_through_simulate(tmp_path):
    import pandas as pd

    falsify(NEAR, claim="phi_decreasing", budget=200, seed=2, out=tmp_path)
    row = pd.read_parquet(tmp_path / "counterexamples.parquet").iloc[0]
    again = passwmr.simulate(
        {k: row[k] for k in passwmr.COLUMNS}, dt=row["dt"], t_end=row["t_end"],
        supervisor=row["supervisor"], decouple=bool(row["decouple"]), log_switches=4096,
    )  # fmt: skip
    assert not again.summary["phi_decreasing"].iloc[0]
    m = margins(again.summary.reset_index(drop=True), again.switches)
    assert m["margin_phi_decreasing"].iloc[0] == row["margin"]


def test_shrunk_counterexample_still_breaks_the_claim():
    result = falsify(NEAR, claim="phi_decreasing", budget=200, seed=1)
    sh = result.shrunk.iloc[0]
    assert bool(sh["violated"]) and sh["margin"] <= 0 and 1 <= sh["digits"] <= 8
    for name in ("b", "k_w"):
        assert float(f"{sh[name]:.{int(sh['digits']) - 1}e}") == sh[name]  # rounded to those digits


def test_random_method_samples_the_specs_distributions():
    result = falsify(SAFE, claim="phi_decreasing", budget=300, seed=0, method="random")
    b = result.search["b"].to_numpy()
    assert 200.0 <= b.min() and b.max() <= 300.0
    # loguniform: log b uniform on [log 200, log 300], so its median is the geometric mean
    assert abs(np.median(np.log(b)) - np.log(np.sqrt(200 * 300))) < 0.03


def test_cli_exit_codes(tmp_path):
    from passwmr.sweep.spec import parse

    path = tmp_path / "safe.toml"
    path.write_text(parse(SAFE).to_toml())
    assert main(["falsify", str(path), "--budget", "40", "--seed", "0", "--out", str(tmp_path / "o")]) == 1
    near = tmp_path / "near.toml"
    near.write_text(parse(NEAR).to_toml())
    assert main(["falsify", str(near), "--budget", "200", "--seed", "1"]) == 0
    assert main(["falsify", str(tmp_path / "missing.toml")]) == 2


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"claim": "bogus"}, "claim = 'bogus'"),
        ({"budget": 0}, "budget = 0"),
        ({"method": "nelder"}, "method = 'nelder'"),
    ],
)
def test_bad_input_is_one_line(kwargs, fragment):
    with pytest.raises(InvalidInputError) as info:
        falsify(NEAR, **{"claim": "phi_decreasing", "budget": 10, **kwargs})
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_a_spec_without_sampled_columns_or_with_two_arms_is_refused():
    with pytest.raises(InvalidInputError, match="nothing to search"):
        falsify(spec(), budget=10)
    two = {**NEAR, "sweep": {**NEAR["sweep"], "supervisor": ["theorem", "dwell"]}}
    with pytest.raises(InvalidInputError, match="--supervisor"):
        falsify(two, budget=10)
    assert falsify(two, budget=12, supervisor="dwell", shrink_first=False).simulations <= 12


def test_margins_sign_agrees_with_each_claim():
    # the dwell practice with a short dwell breaks the claims often (sweeps/theorem-vs-dwell)
    rng = np.random.default_rng(0)
    n = 400
    robots = {**ROBOT, "tau_d": 0.05, "b": np.exp(rng.uniform(np.log(15), np.log(300), n)),
              "x0": rng.uniform(-1, 1, n), "y0": rng.uniform(-1, 1, n), "theta0": rng.uniform(-3, 3, n),
              "c_m": 0.006}  # fmt: skip
    r = passwmr.simulate(robots, dt=1e-3, t_end=8.0, supervisor="dwell", log_switches=4096)
    s = r.summary.reset_index(drop=True)
    m = margins(s, r.switches)
    for claim, column in CLAIMS.items():
        fails = violated(claim, s)
        value = m[column].to_numpy()
        strict = claim in ("phi_decreasing", "at_most_one_inside")
        assert np.array_equal(fails, value <= 0 if strict else value < 0), claim
    assert violated("phi_decreasing", s).sum() > 0 and violated("at_most_one_inside", s).sum() > 0


def test_margins_agree_with_the_reference_integrators():
    from robots import random_robots

    from passwmr import reference

    robots = random_robots(60, seed=3)
    kw = dict(dt=2e-3, t_end=8.0, supervisor="dwell", decouple=True, log_switches=4096)
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    m = margins(core.summary.reset_index(drop=True), core.switches)
    assert (m["margin_phi_decreasing"] < 1).sum() > 10  # robots with pairs of outside switches
    for column in m.columns:
        a, b = m[column].to_numpy(), ref.summary[column].to_numpy()
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b), err_msg=column)
        finite = np.isfinite(a)
        np.testing.assert_allclose(a[finite], b[finite], rtol=0, atol=1e-7, err_msg=column)


def test_core_margins_equal_the_reference_and_the_switch_log():
    from robots import random_robots

    from passwmr import reference

    robots = random_robots(60, seed=4)
    kw = dict(dt=2e-3, t_end=8.0, supervisor="theorem", decouple=True, log_switches=4096)
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    from_log = margins(core.summary.reset_index(drop=True), core.switches)
    for column in from_log.columns:
        a, b, c = core.summary[column].to_numpy(), ref.summary[column].to_numpy(), from_log[column].to_numpy()
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b), err_msg=column)
        finite = np.isfinite(a)
        np.testing.assert_allclose(a[finite], b[finite], rtol=0, atol=1e-7, err_msg=column)
        np.testing.assert_array_equal(a, c, err_msg=column)  # the same floats, computed twice


def test_the_package_face_calls_the_search_and_documents_it():
    import passwmr

    # passwmr.falsify(spec, ...) is the search (issue 13's API), its submodules stay importable
    with pytest.raises(InvalidInputError, match="claim = 'bogus'"):
        passwmr.falsify(NEAR, claim="bogus", budget=10)
    assert passwmr.falsify.margins is margins
    for argument in ("claim", "budget", "seed", "spec"):
        assert argument in passwmr.falsify.__doc__


def _drive(search, objective, budget):
    """Run a search generator on a plain function of the unit point; the evaluations to the first
    point with objective <= 0 (None if none within the budget), and every point evaluated."""
    used, seen = 0, []
    for points, _, tell in search:
        values = [objective(p) for p in points]
        seen.extend(points)
        for v in values:
            used += 1
            if v <= 0:
                return used, np.array(seen)
            if used >= budget:
                return None, np.array(seen)
        tell(values)
    return None, np.array(seen)  # the search ended before the budget


def _linear_limit_state(u, beta=3.719):
    # reliability's textbook rare event: sum of 8 standard normals / sqrt(8) > beta, P = 1.0e-4
    from scipy.special import ndtri

    return beta - ndtri(np.clip(u, 1e-12, 1 - 1e-12)).sum() / np.sqrt(len(u))


def test_subset_simulation_finds_a_1e4_rare_event_within_1000_evaluations_on_every_seed():
    from passwmr.falsify.search import random_search
    from passwmr.falsify.subset import subset_simulation

    subset = [_drive(subset_simulation(8, np.random.default_rng(s), 200), _linear_limit_state, 1000)[0]
              for s in range(10)]  # fmt: skip
    rand = [
        _drive(random_search(8, np.random.default_rng(s)), _linear_limit_state, 1000)[0] for s in range(10)
    ]
    assert all(f is not None for f in subset), subset
    assert sum(f is not None for f in rand) <= 3  # random sampling expects 0.1 of them per seed


def test_subset_simulation_starts_from_random_samplings_points_and_finds_the_failure_near_it():
    first = falsify(NEAR, budget=200, seed=3, method="subset", screen=50, shrink_first=False)
    rand = falsify(NEAR, budget=50, seed=3, method="random", all=True, shrink_first=False)
    assert first.found and first.first <= 200
    levels = first.search["restart"].to_numpy()
    n = min(50, len(levels))
    assert (levels[:n] == 0).all() and (np.diff(levels) >= 0).all()  # the levels come in order
    np.testing.assert_array_equal(first.search["b"].to_numpy()[:n], rand.search["b"].to_numpy()[:n])


def _staircase(u):
    # the low set is reached by walking one axis and then another: no single coordinate line from
    # the start gets below 0.05; the foot of the first line, walked on along the second axis, does
    return abs(u[0] - 0.7) + abs(u[1] - 0.3) - 0.01


def test_lines_walk_on_from_the_foot_of_a_line_along_the_other_axes(monkeypatch):
    from passwmr.falsify import lines

    def first(respawn):
        monkeypatch.setattr(lines, "RESPAWN", respawn)
        start = np.array([[0.2, 0.8], [0.9, 0.9]])
        values = np.array([_staircase(p) for p in start])
        return _drive(lines.lines_from(start, values, lambda: iter(())), _staircase, 2000)[0]

    assert first(True) is not None
    assert first(False) is None
