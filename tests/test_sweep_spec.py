"""Sweep specs: what parses, what it means, and every bad spec refused with its key named."""

from __future__ import annotations

import math
import re

import pytest

from passwmr import InvalidInputError
from passwmr.sweep import runner
from passwmr.sweep.distributions import Distribution, Fixed, Grid
from passwmr.sweep.spec import differences, parse

GOOD = """
[sweep]
name = "dwell-vs-gains"
samples = 16
replicates = 3
method = "sobol"
seed = 1
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 4.0

[params]
b = { dist = "loguniform", low = 0.5, high = 10 }
theta2 = { dist = "uniform", low = 0.3, high = "pi/2" }
tau_d = { grid = [0.25, 0.5, 1.0] }
k_v = { grid = "log", low = 0.5, high = 2, num = 2 }
d = 0.1

[initial]
radius = { dist = "uniform", low = 0.5, high = 3 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = { dist = "normal", mean = 0, std = 1 }
sigma0 = { dist = "choice", values = [1, 2] }
"""


def test_a_good_spec_parses_into_its_parts():
    spec = parse(GOOD)
    assert spec.name == "dwell-vs-gains" and spec.method == "sobol" and spec.seed == 1
    assert spec.arms == [("theorem", True), ("dwell", True)]
    assert spec.params["theta2"] == Distribution("uniform", 0.3, math.pi / 2)
    assert spec.params["d"] == Fixed(0.1)
    assert spec.params["k_v"].values == pytest.approx((0.5, 2.0))
    assert isinstance(spec.params["tau_d"], Grid)
    # dimensions in the fixed column order, whatever the order in the file
    assert [k for k, _ in spec.sampled] == ["b", "theta2"]
    assert [k for k, _ in spec.grid_axes] == ["k_v", "tau_d"]
    assert spec.n_grid == 6 and spec.n_sets == 96 and spec.n_robots == 96 * 3 * 2
    assert spec.heatmap == ("k_v", "tau_d")
    assert (spec.factor, spec.theta_tol, spec.log_switches) == (10.0, 0.01, 64)


def test_canonical_toml_round_trips_and_key_order_does_not_matter():
    spec = parse(GOOD)
    assert parse(spec.to_toml()) == spec
    assert parse(spec.to_toml({"started": "now"})) == spec  # the [run] table is metadata
    line = 'b = { dist = "loguniform", low = 0.5, high = 10 }\n'
    reordered = GOOD.replace(line, "").replace("d = 0.1\n", "d = 0.1\n" + line)
    assert reordered != GOOD
    assert parse(reordered) == spec


def test_defaults_and_a_plain_cartesian_spec():
    spec = parse('[sweep]\n[initial]\nx0 = 1\ny0 = "-1.5"\ntheta0 = 0\n')
    assert (spec.samples, spec.replicates, spec.method, spec.seed) == (1, 1, "random", 0)
    assert spec.supervisors == ("theorem",) and spec.decouples == (True,)
    assert (spec.dt, spec.t_end) == (1e-3, 30.0)
    assert spec.initial["y0"] == Fixed(-1.5)
    assert spec.n_robots == 1 and spec.heatmap is None


def test_differences_name_every_changed_key_and_ignore_the_plot_table():
    a = parse(GOOD).canonical()
    b = parse(GOOD.replace("samples = 16", "samples = 32").replace("high = 10 }", "high = 5 }")).canonical()
    assert differences(a, b) == [
        "params.b.high = 10.0 there, 5.0 here",
        "sweep.samples = 16 there, 32 here",
    ]
    c = parse(GOOD + '\n[plot]\nheatmap = ["b", "tau_d"]\n').canonical()
    assert differences(a, c) == []


BAD = [
    ("[sweep]\nsamples = 0", "sweep.samples = 0: must be >= 1"),
    ("[sweep]\nsamples = 2.5", "sweep.samples = 2.5: expected an integer"),
    ("[sweep]\nreplicates = -1", "sweep.replicates = -1: must be >= 1"),
    ('[sweep]\nmethod = "halton"', 'sweep.method = "halton": expected one of random, sobol, lhs, grid'),
    ('[sweep]\nsupervisor = "theorme"', 'sweep.supervisor = "theorme": expected one of theorem, dwell'),
    ('[sweep]\nsupervisor = ["dwell", "dwell"]', 'sweep.supervisor = ["dwell", "dwell"]: listed twice'),
    ("[sweep]\ndecouple = 1", "sweep.decouple = 1: expected true or false"),
    ("[sweep]\ndt = 0", "sweep.dt = 0: must be finite and > 0"),
    ("[sweep]\nt_end = -3", "sweep.t_end = -3: must be finite and > 0"),
    ("[sweep]\nt_end = 1e-4", "sweep.t_end = 0.0001: less than one step"),
    ("[sweep]\nseed = -1", "sweep.seed = -1: must be >= 0"),
    ("[sweep]\nlog_switches = -2", "sweep.log_switches = -2: must be >= 0"),
    ("[sweep]\nsampels = 3", "sweep.sampels: unknown key; [sweep] takes name, description, samples"),
    ("[sweeps]\nsamples = 3", "sweeps: unknown table; the tables are sweep, params, initial, bounds, plot"),
    ("[params]\nb = 1", "sweep: missing table [sweep]"),
    ("[sweep]\nsamples = [", "spec: not valid TOML"),
    ("[params]\nbb = 1", "params.bb: unknown column; the columns are x0, y0, theta0"),
    ("[initial]\nb = 1", "initial.b: unknown column; put it in [params]"),
    ('[params]\nb = { dist = "uniform", low = 5, high = 1 }', "params.b.low = 5 > high = 1"),
    (
        '[params]\nb = { dist = "loguniform", low = 0, high = 1 }',
        "params.b.low = 0: loguniform needs low > 0",
    ),
    ('[params]\nb = { dist = "normal", mean = 1, std = -0.5 }', "params.b.std = -0.5: a scale must be >= 0"),
    ('[params]\nb = { dist = "gamma", low = 1, high = 2 }', 'params.b.dist = "gamma": unknown distribution'),
    (
        '[params]\nb = { dist = "uniform", low = 1 }',
        'params.b.high: missing; dist = "uniform" takes low, high',
    ),
    ('[params]\nb = { dist = "uniform", low = 1, hi = 2 }', 'params.b.hi: unknown key; dist = "uniform"'),
    ('[params]\nb = { dist = "uniform", low = "inf", high = 2 }', "params.b.low = inf: must be finite"),
    ('[params]\nb = { dist = "choice", values = [] }', "params.b.values = []: expected a non-empty list"),
    ("[params]\nb = { low = 1, high = 2 }", "params.b: a table needs dist = one of"),
    ('[params]\nb = { dist = "uniform", grid = [1] }', "params.b: give dist or grid, not both"),
    ("[params]\nb = { grid = [] }", "params.b.grid = []: expected a non-empty list"),
    ('[params]\nb = { grid = "cubic" }', 'params.b.grid = "cubic": expected a list of values'),
    (
        '[params]\nb = { grid = "log", low = 0, high = 1, num = 3 }',
        'params.b.low = 0: grid = "log" needs low > 0',
    ),
    (
        '[params]\nb = { grid = "linear", low = 0, high = 1, num = 0 }',
        "params.b.num = 0: must be an integer >= 1",
    ),
    ('[params]\nb = { grid = "linear", low = 2, high = 1, num = 3 }', "params.b.low = 2 > high = 1"),
    ('[params]\nb = "2 ** 3"', 'params.b = "2 ** 3": not a number or an expression of pi'),
    ("[params]\nb = true", "params.b = True: expected a number, got a boolean"),
    ("[params]\nb = \"__import__('os')\"", "params.b = \"__import__('os')\": not a number"),
    ("[initial]\ntheta0 = { grid = [0, 1] }", "initial.theta0: a grid axis belongs in [params]"),
    ("[params]\ntheta0 = 1\n[initial]\ntheta0 = 2", "initial.theta0: also given in [params]"),
    ("[initial]\nradius = 1\nbearing = 0\nx0 = 1", "initial.radius: give the initial position by x0 and y0"),
    ("[initial]\nradius = 1", "initial.bearing: missing; radius needs bearing"),
    ("[initial]\nx0 = 1\ny0 = 1", "initial.theta0: missing; give theta0"),
    ("[initial]\ntheta0 = 1", "initial.x0: missing; give x0 and y0, or radius and bearing"),
    (
        '[sweep]\nmethod = "grid"\n[params]\nb = { dist = "uniform", low = 1, high = 2 }',
        'params.b: method = "grid" takes numbers and grid axes only, not dist = "uniform"',
    ),
    (
        '[sweep]\nmethod = "grid"\nsamples = 4\n[params]\nb = { grid = [1, 2] }',
        'sweep.samples = 4: method = "grid" has no sampled part',
    ),
    ("[bounds]\nfactor = -1", "bounds.factor = -1: must be finite and >= 0"),
    ("[bounds]\nfudge = 1", "bounds.fudge: unknown key; [bounds] takes factor, theta_tol"),
    ('[plot]\nheatmap = ["b", "zz"]', 'plot.heatmap: "zz" is not a swept column'),
    ('[plot]\nheatmap = "b"', 'plot.heatmap = "b": expected two column names'),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_a_bad_spec_is_refused_naming_its_key(text, message):
    complete = text
    if "[sweep]" not in text and "missing table [sweep]" not in message:
        complete = "[sweep]\n" + complete
    if "[initial]" not in text and "[params]\ntheta0" not in text:
        complete += "\n[initial]\nx0 = 1.0\ny0 = 0.5\ntheta0 = 0.0\n"
    if "[plot]" in text:
        complete = complete.replace(
            "[plot]", "[params]\nb = { grid = [1.0, 2.0] }\ntau_d = { grid = [0.5, 1] }\n[plot]"
        )
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)) as info:
        parse(complete)
    assert isinstance(info.value, ValueError)


SPEC_FOR_CORE = """
[sweep]
samples = 64
supervisor = "{supervisor}"
t_end = 0.01
[params]
{param}
[initial]
x0 = {{ dist = "uniform", low = -1, high = 1 }}
y0 = 0.5
theta0 = 0.0
{initial}
"""


@pytest.mark.parametrize(
    ("supervisor", "param", "initial", "message"),
    [
        ("dwell", 'b = { dist = "normal", mean = 0.5, std = 1 }', "",
         r"^params\.b: robot \d+ \(sample \d+, replicate 0\): b\[\d+\] = -[0-9.e-]+: must be > 0"),
        ("dwell", "m = 0", "", r"^params\.m: robot 0 \(sample 0, replicate 0\): m\[0\] = 0: must be > 0"),
        ("dwell", "b = 1", "sigma0 = { dist = \"choice\", values = [1, 2, 3] }",
         r"^initial\.sigma0: robot \d+ .*: sigma0\[\d+\] = 3: the switching signal must be 1 or 2"),
        ("theorem", 'theta2 = { dist = "uniform", low = 0.0, high = 1.5 }', "",
         r'^sweep\.supervisor = "theorem": robot \d+ .*the bound \(15\) is not positive'
         r'.*use supervisor "dwell"'),
    ],
)  # fmt: skip
def test_a_value_the_core_refuses_stops_the_sweep_before_anything_runs(
    tmp_path, supervisor, param, initial, message
):
    spec = parse(SPEC_FOR_CORE.format(supervisor=supervisor, param=param, initial=initial))
    out = tmp_path / "out"
    with pytest.raises(InvalidInputError, match=message):
        runner.run(spec, out, progress=False)
    assert not out.exists()
