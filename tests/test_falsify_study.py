"""sweeps/falsification/README.md against the results its scripts wrote (the table, the rates, the
mechanism), so that a number edited in one place and not the other is caught."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

STUDY = Path(__file__).resolve().parent.parent / "sweeps" / "falsification"
README = " ".join((STUDY / "README.md").read_text().split())


def test_the_readme_table_is_the_report_of_the_stored_searches():
    sys.path.insert(0, str(STUDY))
    try:
        import study
    finally:
        sys.path.remove(str(STUDY))
    for line in study.report().splitlines()[2:]:
        assert " ".join(line.split()) in README, line


def test_the_readme_rates_are_the_stored_samples():
    for box in ("box-a", "box-b", "box-a-grid", "box-b-grid"):
        info = json.loads((STUDY / f"rate-{box}.json").read_text())
        fails = info["fails"]["phi_decreasing"]
        row = (
            f"| {box} | {info['robots']:,} | {info['counted']:,} | {fails} | {fails / info['counted']:.1e} |"
        )
        assert row in README, row
        assert info["robots"] >= 100_000 and fails / info["counted"] <= 1e-3


def test_every_stored_counterexample_fails_lemma_1_and_nothing_else():
    table = pd.read_csv(STUDY / "mechanism.csv")
    assert len(table) >= 55
    assert table[["holds_13", "premise_i", "premise_j", "lemma_premise"]].all().all()
    assert not table["lemma_holds"].any()
    assert (table["dissipated"] < table["kappa_i"]).all() and (table["lemma_bound"] > table["kappa_i"]).all()
    assert (
        f"| Lemma 1's conclusion (12): int_{{t_i}}^{{t_j}} b v^2 dt > kappa_v(t_i) | **0 of {len(table)}** |"
        in README
    )
