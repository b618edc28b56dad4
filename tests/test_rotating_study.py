"""sweeps/rotating/README.md's falsification against the results its script stored, and the stored
counterexamples against the core: each still ends outside L at t_end and enters it later."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

import passwmr

STUDY = Path(__file__).resolve().parent.parent / "sweeps" / "rotating"
README = " ".join((STUDY / "README.md").read_text().split())


def _script():
    sys.path.insert(0, str(STUDY))
    try:
        import falsify
    finally:
        sys.path.remove(str(STUDY))
    return falsify


def test_the_readme_falsification_is_the_report_of_the_stored_searches():
    for line in _script().report().splitlines()[2:]:
        assert " ".join(line.split()) in README, line


def test_stored_counterexamples_miss_the_deadline_and_enter_later():
    c = pd.read_parquet(STUDY / "falsify-fails.parquet").iloc[::100]  # a dozen of them
    inputs = {k: c[k].to_numpy() for k in passwmr.COLUMNS if k in c}
    t_end = float(c["t_end"].iloc[0])
    at_deadline = passwmr.simulate(inputs, supervisor="rotating", dt=float(c["dt"].iloc[0]), t_end=t_end)
    s = at_deadline.summary
    assert (s["phi"] > s["delta_o"] ** 2).all()  # not in L at t_end: the claim `entered` fails
    assert (s["margin_entered"].to_numpy() < 0).all()
    np.testing.assert_allclose(s["margin_entered"].to_numpy(), c["margin"].to_numpy(), rtol=0, atol=1e-12)
    # and the stored reruns to 4 t_end: every one entered, after the deadline
    assert c["t_enter"].notna().all() and (c["t_enter"] > t_end).all()
