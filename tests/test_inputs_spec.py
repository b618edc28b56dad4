"""Sweep specs: every value of a wrong type or size at every key is refused in one line naming its
key (never a TypeError, MemoryError or traceback), and every spec that parses writes a canonical
TOML that parses back to the same spec, control characters included."""

from __future__ import annotations

import copy
import datetime
import math

import pytest

from passwmr import InvalidInputError
from passwmr.sweep import parse, team
from passwmr.sweep.spec import differences

SPEC = {
    "sweep": {
        "name": "f", "description": "d", "samples": 4, "replicates": 2, "method": "random", "seed": 1,
        "supervisor": ["theorem", "dwell"], "decouple": [True], "controller": "switching", "dt": 1e-3,
        "t_end": 1.0, "log_switches": 5,
    },
    "params": {
        "b": {"dist": "uniform", "low": 1, "high": 2}, "tau_d": {"grid": [0.1, 0.2]},
        "k_v": {"grid": "log", "low": 1, "high": 2, "num": 2}, "d_hat": "0.5 * b",
    },
    "initial": {"radius": {"dist": "uniform", "low": 0.1, "high": 1}, "bearing": 0.3, "theta0": "pi/2"},
    "world": {"obstacles": [[1.0, 1.0, 0.1]], "radius": 5.0, "center": [0.0, 0.0], "kappa": 3.0},
    "bounds": {"factor": 10.0, "theta_tol": 0.01},
    "plot": {"heatmap": ["b", "tau_d"]},
}  # fmt: skip
TEAM = {
    "sweep": {"name": "t", "samples": 2, "dt": 1e-3, "t_end": 1.0},
    "team": {"size": {"grid": [2, 3]}, "spread": 0.5, "graph": ["chain", "complete"], "t_end_power": 0.5},
    "params": {"b": {"dist": "uniform", "low": 1, "high": 2}},
    "robots": {"theta0": {"dist": "uniform", "low": -1, "high": 1}, "m": 1.0},
    "initial": {"sigma0": 1},
}
VALUES = [
    datetime.date(2020, 1, 1), datetime.datetime(2020, 1, 1, 1, 1), datetime.time(1, 2), [], [[]], {},
    {"dist": []}, {"dist": {}}, {"grid": {}}, {"grid": [[1]]}, {"grid": []}, "x", "", 10**30, -(10**30),
    2**63, True, 1e308, -1e308, math.nan, math.inf, -math.inf, "a\rb\x00\x7f\u2028\"\\", [1, "x"],
    {"dist": "choice", "values": [[1]]}, {"grid": "log", "low": 1, "high": 2, "num": 10**12}, "1e400",
    "b * 1e308", 0, -1, 0.5, [1, 1], {"x": 1},
]  # fmt: skip


def _paths(data, prefix=()):
    for key, value in data.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))
        elif isinstance(value, list):
            for i, item in enumerate(value):
                yield (*prefix, key, i)
                if isinstance(item, list):
                    yield from ((*prefix, key, i, j) for j in range(len(item)))


@pytest.mark.parametrize(("base", "parser"), [(SPEC, parse), (TEAM, team.parse)], ids=["robots", "teams"])
def test_every_value_at_every_key_is_refused_by_name_or_reads_back(base, parser):
    parsed = refused = 0
    for path in list(_paths(base)):
        for value in VALUES:
            data = copy.deepcopy(base)
            node = data
            for step in path[:-1]:
                node = node[step]
            node[path[-1]] = value
            try:
                spec = parser(data)
            except InvalidInputError as exc:
                message = str(exc)
                assert "\n" not in message and len(message) < 400, (path, value, message)
                refused += 1
                continue
            text = spec.to_toml()
            assert parser(text).to_toml() == text, (path, value)
            parsed += 1
    assert parsed > 50 and refused > 500  # both branches were exercised


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"params": {"b": {"dist": []}}}, "params.b.dist = []: unknown distribution"),
        ({"sweep": {"seed": datetime.date(1979, 5, 27)}}, "sweep.seed = 1979-05-27: expected an integer"),
        ({"sweep": {"log_switches": 2**64}}, "sweep.log_switches = 1.845e+19: must be <="),
        (
            {"sweep": {"t_end": 1e300}},
            "sweep.t_end = 1e+300: 1e+303 steps of dt = 0.001 per robot, more than",
        ),
        ({"sweep": {"t_end": 1.0005}}, "sweep.t_end = 1.0005: not a whole number of steps of dt = 0.001"),
        ({"sweep": {"samples": 2**62}}, "sweep.samples = 4611686018427387904: 4.61e+18 robots, more than"),
        ({"sweep": {"method": "lhs", "samples": 1 << 23}}, 'sweep.samples = 8388608: method = "lhs" builds'),
        ({"initial": {"radius": -1.0}}, "initial.radius = -1: a distance to the goal must be >= 0"),
        (
            {"initial": {"radius": {"dist": "uniform", "low": -1, "high": 1}}},
            "initial.radius = -1: a distance",
        ),
        ({"initial": {"radius": {"dist": "normal", "mean": 1, "std": 1}}}, 'initial.radius: dist = "normal"'),
        (
            {"params": {"b": {"grid": "linear", "low": 1, "high": 2, "num": 10**7}}},
            "params.b.num = 10000000: at",
        ),
        ({"params": {"b": 10**400}}, "params.b: an integer of 1329 bits, too large for a number"),
    ],
)
def test_huge_and_mistyped_specs_are_refused_in_one_line(edit, message):
    data = {
        "sweep": {"samples": 4},
        "params": {"b": {"dist": "uniform", "low": 1, "high": 2}},
        "initial": {"radius": 1.0, "bearing": 0.0, "theta0": 0.0},
    }
    for table, entries in edit.items():
        data[table].update(entries)
    with pytest.raises(InvalidInputError) as info:
        parse(data)
    assert str(info.value).startswith(message), str(info.value)


def test_control_characters_in_strings_read_back():
    text = '[sweep]\nname = "n\\u0001m"\ndescription = "a\\rb\\u0000c\\u007f\\td\\"e\\\\f\\u2028"\n'
    text += "[initial]\nx0 = 1\ny0 = 1\ntheta0 = 0\n"
    spec = parse(text)
    assert spec.description == 'a\rb\x00c\x7f\td"e\\f\u2028' and spec.name == "n\x01m"
    canonical = spec.to_toml()
    assert "\r" not in canonical and "\x00" not in canonical and "\x7f" not in canonical
    assert parse(canonical) == spec


def test_a_nan_entry_is_the_same_spec_on_resume():
    data = {"sweep": {}, "params": {"c_m": "nan"}, "initial": {"x0": 1.0, "y0": 1.0, "theta0": 0.0}}
    spec = parse(data)
    assert differences(spec.canonical(), parse(spec.to_toml()).canonical()) == []
