"""The design: robot i's values are a function of (spec, i) alone, and follow the distributions."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats
from scipy.stats import qmc

from passwmr.sweep import sampling
from passwmr.sweep.spec import parse

SPEC = """
[sweep]
samples = 64
replicates = 3
method = "{method}"
seed = {seed}
supervisor = ["theorem", "dwell"]
t_end = 1.0
[params]
b = {{ dist = "loguniform", low = 0.5, high = 10 }}
theta2 = {{ dist = "uniform", low = 0.3, high = "pi/2" }}
k_w = {{ dist = "normal", mean = 2, std = 0.25 }}
m = {{ dist = "choice", values = [1, 2, 4] }}
tau_d = {{ grid = [0.25, 0.5] }}
d = {{ grid = [0, 0.1, 0.2] }}
[initial]
radius = {{ dist = "uniform", low = 0.5, high = 3 }}
bearing = {{ dist = "uniform", low = "-pi", high = "pi" }}
theta0 = 0.3
"""


def spec(method="random", seed=1):
    return parse(SPEC.format(method=method, seed=seed))


@pytest.mark.parametrize("method", ["random", "sobol", "lhs"])
def test_any_chunking_gives_the_same_robots(method):
    s = spec(method)
    _, whole = sampling.robots(s, 0, s.n_robots)
    for size in (1, 7, 100):
        starts = range(0, s.n_robots, size)
        parts = [sampling.robots(s, a, min(a + size, s.n_robots))[1] for a in starts]
        for key, values in whole.items():
            np.testing.assert_array_equal(np.concatenate([p[key] for p in parts]), values, err_msg=key)
    _, other_seed = sampling.robots(spec(method, seed=2), 0, s.n_robots)
    assert not np.array_equal(other_seed["b"], whole["b"])


def test_ids_follow_the_documented_numbering():
    s = spec()
    where = sampling.ids(s, 0, s.n_robots)
    expected = [(sm, r, a) for sm in range(s.n_sets) for r in range(3) for a in range(2)]
    assert list(zip(where.sample, where.replicate, where.arm, strict=True)) == expected
    np.testing.assert_array_equal(where.draw, where.sample // 6)
    np.testing.assert_array_equal(where.grid_point, where.sample % 6)


def test_grid_is_a_product_with_the_draws_and_initial_conditions_are_paired():
    s = spec()
    where, cols = sampling.robots(s, 0, s.n_robots)
    for draw in range(s.samples):
        mine = where.draw == draw
        pairs = set(zip(cols["d"][mine], cols["tau_d"][mine], strict=True))
        assert pairs == set(itertools.product([0.0, 0.1, 0.2], [0.25, 0.5]))
        assert len(np.unique(cols["b"][mine])) == 1  # one draw: one b at every grid point
        for r in range(3):
            same = mine & (where.replicate == r)  # every grid point and arm starts alike
            assert len(np.unique(cols["radius"][same])) == 1 and len(np.unique(cols["x0"][same])) == 1
    assert len(np.unique(cols["radius"])) == s.samples * 3
    np.testing.assert_allclose(np.hypot(cols["x0"], cols["y0"]), cols["radius"], rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(cols["y0"], cols["x0"]), cols["bearing"], atol=1e-12)
    assert np.all(cols["theta0"] == 0.3)


def test_the_distributions_are_what_the_spec_says():
    s = parse(SPEC.format(method="random", seed=3).replace("samples = 64", "samples = 4000"))
    where, cols = sampling.robots(s, 0, s.n_robots)
    first = (where.grid_point == 0) & (where.replicate == 0) & (where.arm == 0)  # one robot per draw
    b, theta2, k_w, m = (cols[k][first] for k in ("b", "theta2", "k_w", "m"))
    assert len(b) == 4000
    assert stats.kstest(np.log(b), stats.uniform(math.log(0.5), math.log(20)).cdf).pvalue > 1e-3
    assert stats.kstest(theta2, stats.uniform(0.3, math.pi / 2 - 0.3).cdf).pvalue > 1e-3
    assert stats.kstest(k_w, stats.norm(2, 0.25).cdf).pvalue > 1e-3
    counts = np.array([np.sum(m == v) for v in (1.0, 2.0, 4.0)])
    assert set(np.unique(m)) == {1.0, 2.0, 4.0} and stats.chisquare(counts).pvalue > 1e-3
    assert np.corrcoef(b, theta2)[0, 1] ** 2 < 0.01


def test_sobol_is_scipys_scrambled_sequence_and_lhs_is_stratified():
    s = spec("sobol")
    where, cols = sampling.robots(s, 0, s.n_robots)
    first = (where.grid_point == 0) & (where.replicate == 0) & (where.arm == 0)
    engine = qmc.Sobol(4, scramble=True, rng=np.random.default_rng([1, 3]))
    u = engine.random_base2(6)  # 64 points, the design's four dimensions in column order
    np.testing.assert_array_equal(cols["theta2"][first], 0.3 + u[:, 3] * (math.pi / 2 - 0.3))
    lhs = spec("lhs")
    where, cols = sampling.robots(lhs, 0, lhs.n_robots)
    theta2 = cols["theta2"][(where.grid_point == 0) & (where.replicate == 0) & (where.arm == 0)]
    strata = np.floor((theta2 - 0.3) / (math.pi / 2 - 0.3) * 64).astype(int)
    assert sorted(strata) == list(range(64))  # one point in each of the 64 strata


def test_counter_uniforms_are_in_the_open_interval_and_depend_on_the_counter_only():
    counters = np.arange(10_000, dtype=np.uint64)
    u = sampling.counter_uniforms(5, 1, counters)
    assert u.min() > 0 and u.max() < 1
    np.testing.assert_array_equal(sampling.counter_uniforms(5, 1, counters[::-1]), u[::-1])
    assert not np.array_equal(sampling.counter_uniforms(5, 2, counters), u)
    assert stats.kstest(u, "uniform").pvalue > 1e-3
