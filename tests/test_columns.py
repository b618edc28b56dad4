"""The input columns are one table, the core's (rust/core/src/columns.rs): passwmr.COLUMNS and
DEFAULTS, the team's columns, the reference's defaults and the docs' tables are derived from it,
and a column the core does not know is refused by name wherever it enters."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import passwmr
from passwmr import _core, _robots, dictionary, reference, team
from passwmr.errors import InvalidInputError

ROOT = Path(__file__).resolve().parents[1]


def _section(page: str, heading: str) -> str:
    """The markdown table that follows `heading` in docs/<page>."""
    text = (ROOT / "docs" / page).read_text()
    after = text[text.index(heading) :]
    return "".join(re.findall(r"^\|.*\n", after[: after.index("\n\n", after.index("\n|"))] + "\n", re.M))


def test_the_python_view_is_the_cores_table():
    assert tuple(passwmr.COLUMNS) == tuple(c[0] for c in _core.COLUMNS)
    for record in _core.COLUMNS:
        column = passwmr.COLUMNS[record[0]]
        assert tuple(column) == record
        if column.default is None:
            assert column.name in passwmr.REQUIRED
        else:
            assert passwmr.DEFAULTS[column.name] == pytest.approx(column.default, nan_ok=True)
    assert set(passwmr.REQUIRED) | set(passwmr.DEFAULTS) == set(passwmr.COLUMNS)
    with pytest.raises(TypeError):
        passwmr.DEFAULTS["b"] = 2.0  # type: ignore[index]
    with pytest.raises(TypeError):
        passwmr.COLUMNS["b"] = passwmr.COLUMNS["m"]  # type: ignore[index]


def test_the_team_table_shares_the_robots_columns():
    for name, column in team.COLUMNS.items():
        if name in passwmr.COLUMNS and name != "c_m":  # c_m's NaN is the team bound there
            assert tuple(column)[:5] == tuple(passwmr.COLUMNS[name]), name
    assert team.TEAM_LEVEL == tuple(n for n, c in team.COLUMNS.items() if c.level == "team")
    assert "k_theta" in team.TEAM_DEFAULTS and "team" in team.REQUIRED and "robot" not in team.REQUIRED


def test_the_reference_and_the_core_take_the_same_defaults():
    # a robot with every default unset, and one with every default written out: the same run,
    # in the core and in the reference
    start = {"x0": [1.0, -0.5], "y0": [0.5, 1.0], "theta0": [0.0, 2.0]}
    written = {**start, **{k: v for k, v in passwmr.DEFAULTS.items()}}
    settings = {"t_end": 1.0, "supervisor": "dwell", "log_switches": 0}
    core = passwmr.simulate(start, **settings).summary
    for other in (
        passwmr.simulate(written, **settings).summary,
        reference.simulate(written, **settings).summary,
    ):
        assert np.allclose(
            other[["x", "y", "theta", "v", "w"]], core[["x", "y", "theta", "v", "w"]], rtol=1e-9
        )
    assert reference.to_columns is _robots.to_columns  # no copy of the defaults of its own


def test_semantics_lists_every_input_column_with_the_registrys_default_and_unit():
    table = _section("semantics.md", "## Input columns")
    assert table == dictionary.input_table(), "regenerate: python -m passwmr.dictionary inputs"
    rows = [line.split(" | ") for line in table.splitlines()[2:]]
    assert [r[0].strip("| `") for r in rows] == list(passwmr.COLUMNS)
    for (_, default, unit, *_rest), column in zip(rows, passwmr.COLUMNS.values(), strict=True):
        assert unit == column.unit
        if column.default is None:
            assert default == "required"
        else:
            value = {"NaN": math.nan, "inf": math.inf, "pi/2": math.pi / 2}.get(default) or float(default)
            assert value == pytest.approx(column.default, nan_ok=True)


def test_the_team_page_lists_the_team_table():
    table = _section("team.md", "## Input: the long table")
    assert table == dictionary.team_input_table(), "regenerate: python -m passwmr.dictionary team-inputs"


@pytest.mark.parametrize("where", ["simulate", "reference", "core", "validate"])
def test_a_column_the_core_does_not_know_is_refused_by_name(where):
    robots = {"x0": [0.0, 1.0], "y0": 0.0, "theta0": 0.0, "tau": 0.5}  # tau_d misspelt
    with pytest.raises(InvalidInputError) as info:
        if where == "simulate":
            passwmr.simulate(robots, t_end=0.01)
        elif where == "reference":
            reference.simulate(robots, t_end=0.01)
        else:  # the binding itself, given a column more than the table
            columns = {
                **_robots.to_columns({k: v for k, v in robots.items() if k != "tau"}),
                "tau": np.ones(2),
            }
            call = _core.simulate if where == "core" else _core.validate
            args = (
                (1e-3, 0.01, "theorem", True, 0, None, None)
                if where == "core"
                else (1e-3, 0.01, "theorem", 0, None, None)
            )
            call(columns, *args)
    error = info.value
    assert (error.column, error.row) == ("tau", None)
    assert error.reason.startswith("unknown column; the columns are x0, y0, theta0, v0")
    assert "\n" not in str(error) and "unknown column 'tau'" in str(error)


def test_a_team_column_the_core_does_not_know_is_refused_by_name():
    pair = {"team": [0, 0], "x0": [0.0, 1.0], "y0": 0.0, "theta0": 0.0}
    columns = {**team._columns.to_team_columns(pair), "arm": np.zeros(2)}
    with pytest.raises(InvalidInputError) as info:
        _core.validate_team(columns, "chain", 1e-3, 0.01, "theorem", 0, None, None)
    assert info.value.column == "arm" and info.value.reason.startswith(
        "unknown column; the columns are team, robot"
    )
    with pytest.raises(InvalidInputError) as info:
        team.simulate_team({**pair, "arm": 0}, t_end=0.01)
    assert info.value.column == "arm"
