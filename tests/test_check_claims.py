"""The claims language (passwmr.claims) and `passwmr check-claims`: what it refuses, what it
computes, how a stated number's rounding is read, and that a mismatch or a drifted README fails."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from passwmr import cli
from passwmr.claims import Evaluator, Groups, measure, parse_claims, parse_stated
from passwmr.errors import InvalidInputError

FRAME = pd.DataFrame(
    {
        "sample": [0, 0, 1, 1, 2, 2],
        "replicate": [0, 0, 0, 0, 0, 0],
        "supervisor": ["theorem", "dwell"] * 3,
        "b": [1.0, 1.0, 4.0, 4.0, 9.0, 9.0],
        "settled": [True, False, True, True, False, True],
        "n_switch": [2, 7, 3, 3, 0, 9],
        "t_enter": [1.0, np.nan, 2.0, 2.5, np.nan, 4.0],
    }
)


def ev(text):
    return Evaluator(FRAME)(text)


@pytest.mark.parametrize(
    "text, why",
    [
        ("__import__('os').system('true')", "__import__"),
        ("b.__class__", "is not allowed"),
        ("FRAME", "not a column"),
        ("(lambda: 1)()", "is not allowed"),
        ("b[0]", "is not allowed"),
        ("open('x')", "not a function"),
        ("mean(b, key=1)", "not key="),
        ("[x for x in b]", "is not allowed"),
        ("mean(b", "not an expression"),
        ("supervisor == 'dwell' & settled", "parenthesize"),
        ("mean(b, where=b)", "must be a condition"),
    ],
)
def test_unsafe_or_malformed_expressions_are_refused_with_one_line(text, why):
    with pytest.raises(InvalidInputError) as info:
        ev(text)
    assert why in str(info.value) and "\n" not in str(info.value)


def test_aggregations_over_a_subset_and_by_group():
    assert ev("mean(settled)") == pytest.approx(4 / 6)
    assert ev("mean(settled, where=supervisor == 'dwell')") == pytest.approx(2 / 3)
    assert ev("count(settled & (b > 2))") == 3
    assert ev("count(t_enter)") == 4  # non-missing values
    assert ev("median(n_switch, where=b < 5)") == 3
    assert ev("quantile(n_switch, 0.75)") == pytest.approx(np.quantile(FRAME["n_switch"], 0.75))
    assert ev("max(abs(-b))") == 9 and ev("min(sqrt(b))") == 1
    assert ev("count(supervisor in ['dwell'])") == 3 and ev("count(1 < b <= 4)") == 2
    grouped = ev("mean(settled, by=b)")
    assert isinstance(grouped, Groups) and list(grouped.series) == [0.5, 1.0, 0.5]
    assert ev("max(mean(settled, by=b))") == 1.0 and ev("count(mean(settled, by=b) == 0.5)") == 2
    assert ev("max(nunique(n_switch, by=[b, replicate]))") == 2
    assert ev("all(n_switch >= 0)") == 1.0 and ev("any(n_switch > 100)") == 0.0


def test_paired_reads_the_same_robot_in_another_arm():
    theorem = ev("paired(n_switch, supervisor == 'theorem')")
    assert list(theorem) == [2, 2, 3, 3, 0, 0]
    # settled under the dwell practice only: sample 2
    assert ev("count(settled & ~paired(settled, supervisor == 'theorem') & (supervisor == 'dwell'))") == 1
    with pytest.raises(InvalidInputError, match="more than one row per pair"):
        ev("paired(b, b > 0)")


@pytest.mark.parametrize(
    "stated, value, ok",
    [
        ("3.9 %", 0.0386, True),
        ("3.9 %", 0.03949, True),
        ("3.9 %", 0.0396, False),
        ("100 %", 0.996, True),  # as the README rounds
        ("1,001", 1001, True),
        ("1,001", 1002, False),
        ("7.5e5", 7.46e5, True),
        ("7.5e5", 7.56e5, False),
        ("<= 1", 1.0, True),
        ("< 1", 1.0, False),
        (">= 0.2", 0.2, True),
        ("0", 0.4, True),
    ],
)
def test_the_rounding_is_read_from_the_stated_text(stated, value, ok):
    from passwmr.claims import _agrees

    s = parse_stated(stated)
    assert _agrees(s, value, value) is ok


def test_a_tolerance_overrides_the_rounding_and_ranges_compare_both_ends():
    from passwmr.claims import _agrees

    assert not _agrees(parse_stated("100 %", tolerance=0), 0.996, 0.996)
    r = parse_stated("87-95 %")
    assert r.op == "range" and _agrees(r, 0.869, 0.948) and not _agrees(r, 0.86, 0.948)
    with pytest.raises(InvalidInputError, match="expected a number"):
        parse_stated("about ten")


def test_a_grouped_value_against_a_range_or_a_bound():
    def claim(expr, stated):
        text = f'[[claim]]\nname = "c"\nexpr = "{expr}"\nstated = "{stated}"\n'
        return parse_claims(text).claims[0]

    assert measure(claim("mean(settled, by=b)", "50-100 %"), {"robots": FRAME}) == (0.5, 1.0)
    assert measure(claim("max(n_switch, by=b)", "<= 9"), {"robots": FRAME})[0] == 9  # the largest group
    with pytest.raises(InvalidInputError, match="aggregate it"):
        measure(claim("b", "1"), {"robots": FRAME})


@pytest.mark.parametrize(
    "text, why",
    [
        ('[[claim]]\nname = "a"\nstated = "1"\n', "missing expr"),
        ('[[claim]]\nname = "a"\nexpr = "1"\nstated = "1"\nwhat = 1\n', "unknown key 'what'"),
        ('[[claim]]\nname = "a"\nexpr = "1"\nstated = "1"\n' * 2, "twice"),
        ('[[claim]]\nname = "a"\nexpr = ["1", "2"]\nstated = "1"\n', "range"),
        ('[reduced]\nsamples = "x"\n', "reduced.samples"),
        ("[other]\n", "unknown table"),
    ],
)
def test_a_bad_claims_file_is_refused_naming_the_claim(text, why):
    with pytest.raises(InvalidInputError, match=why.replace("(", r"\(")):
        parse_claims(text)


SPEC = """
[sweep]
name = "tiny"
samples = 4
replicates = 1
method = "sobol"
seed = 3
supervisor = ["theorem", "dwell"]
t_end = 3.0

[params]
b = { dist = "loguniform", low = 20, high = 200 }
tau_d = { grid = [0.2, 0.5] }
k_v = 2.0e4
delta_o = 10.0
delta_m = 0.005

[initial]
radius = { dist = "uniform", low = 0.5, high = 1.0 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = 0.0
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("claims")
    (root / "tiny.toml").write_text(SPEC)
    (root / "tiny").mkdir()
    assert cli.main(["sweep", str(root / "tiny.toml"), "--out", str(root / "data"), "--no-progress"]) == 0
    return root


def _write(study, claims: str, readme: str) -> None:
    (study / "tiny" / "claims.toml").write_text(claims)
    (study / "tiny" / "README.md").write_text(readme)


def test_check_claims_passes_fails_and_names_the_claim(study, capsys):
    from passwmr.sweep import load

    robots = load(study / "data").robots
    n = len(robots)
    good = f'[[claim]]\nname = "robots"\nexpr = "count(b > 0)"\nstated = "{n}"\n'
    _write(study, good, f"We ran {n} robots.\n")
    assert cli.main(["check-claims", str(study / "tiny"), str(study / "data")]) == 0
    out = capsys.readouterr().out
    assert "1 of 1 claims agree" in out and " ok" in out

    bad = good + '[[claim]]\nname = "too many"\nexpr = "count(b > 0)"\nstated = "99"\n'
    _write(study, bad, f"We ran {n} robots, or 99.\n")
    assert cli.main(["check-claims", str(study / "tiny"), str(study / "data")]) == 1
    out = capsys.readouterr().out
    assert f"claim 'too many': stated 99, measured {n}: the data disagree" in out

    _write(study, good, "We ran a few robots.\n")  # the README's number was edited away
    assert cli.main(["check-claims", str(study / "tiny"), str(study / "data")]) == 1
    assert "not in README.md" in capsys.readouterr().out


def test_check_claims_errors_are_one_line_with_exit_2(study, capsys):
    _write(study, '[[claim]]\nname = "x"\nexpr = "mean(nope)"\nstated = "1"\n', "1\n")
    assert cli.main(["check-claims", str(study / "tiny"), str(study / "data")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "passwmr check-claims: error: claim 'x': 'mean(nope)': 'nope' is not a column of the robots table"
    )
    # a dataset of another spec is refused, naming the key that differs
    _write(study, '[[claim]]\nname = "x"\nexpr = "1"\nstated = "1"\n[reduced]\nsamples = 2\n', "1\n")
    assert cli.main(["check-claims", str(study / "tiny"), str(study / "data"), "--reduced"]) == 2
    assert "sweep.samples = 4 there, 2 here" in capsys.readouterr().err


def test_paired_on_named_columns_and_a_readme_elsewhere(tmp_path):
    from passwmr.claims import check

    # pair each dwell row with the theorem row of the same sample, named explicitly
    assert list(ev("paired(b, supervisor == 'theorem', on=[sample])")) == [1.0, 1.0, 4.0, 4.0, 9.0, 9.0]
    with pytest.raises(InvalidInputError, match="column names"):
        ev("paired(b, supervisor == 'theorem', on=[1])")
    side, parent = tmp_path / "side", tmp_path / "parent"
    side.mkdir()
    parent.mkdir()
    (parent / "README.md").write_text("The side run settled 66.7 % of its robots.\n")
    (side / "claims.toml").write_text(
        'readme = "../parent/README.md"\n[[claim]]\nname = "s"\nexpr = "mean(settled)"\nstated = "66.7 %"\n'
    )

    class Data:
        robots = FRAME.assign(robot=range(6))
        switches = pd.DataFrame({"robot": [0], "i": [1]})

    (outcome,) = check(side, Data())
    assert outcome.ok and outcome.in_readme and outcome.measured == "66.667 %"
