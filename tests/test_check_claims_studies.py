"""Every study's README checked against its data: two studies in full (the cheapest: their whole
sweep and every claim), the others at the reduced size of their claims file's [reduced] table,
where the claims marked `reduced` (statements that hold for every robot, so for any subset of the
draws; the reduced run's draws are the first of the full run's, as Sobol' points and grid
replicates are keyed by their index) must hold too.

Run times measured with --durations on the shared 2-core machine at load ~10 (the whole suite
running): robustness-sampled in full 44 s, robustness-mismatch in full 70 s (14 s and 18 s idle,
their READMEs); every reduced run 2-37 s; the whole file 6 min at that load."""

from __future__ import annotations

from pathlib import Path

import pytest

from passwmr import cli
from passwmr.claims import read_claims
from passwmr.commands.check_claims import reduced_spec
from passwmr.sweep import runner, team

SWEEPS = Path(__file__).resolve().parent.parent / "sweeps"
# A study is a folder with its sweep spec sweeps/<study>.toml; sweeps/falsification is measured by
# its own script, not a sweep, and tests/test_falsify_study.py checks its README against its results.
STUDIES = sorted(
    p.name
    for p in SWEEPS.iterdir()
    if ((p / "README.md").exists() or (p / "claims.toml").exists()) and p.name != "falsification"
)
FULL = ("robustness-sampled", "robustness-mismatch")


def test_every_study_has_a_claims_file_whose_numbers_are_in_its_readme():
    assert len(STUDIES) >= 11
    for study in STUDIES:
        parsed = read_claims(SWEEPS / study)
        claims = parsed.claims
        assert len(claims) >= 5, study
        readme = " ".join((SWEEPS / study / parsed.readme).read_text().split())
        for c in claims:
            assert " ".join((c.quote or c.stated.text).split()) in readme, (study, c.name)


def _run(spec, out: Path) -> None:
    if hasattr(spec, "n_teams"):
        team.run(spec, out, progress=False)
    else:
        runner.run(spec, out, progress=False)


@pytest.mark.parametrize("study", FULL)
def test_a_cheap_study_in_full_agrees_with_every_claim(study, tmp_path, capsys):
    _run(reduced_spec(SWEEPS / study, None), tmp_path / "data")
    code = cli.main(["check-claims", str(SWEEPS / study), str(tmp_path / "data")])
    out = capsys.readouterr().out
    assert code == 0, out
    n = len(read_claims(SWEEPS / study).claims)
    assert f"{n} of {n} claims agree" in out


@pytest.mark.parametrize("study", [s for s in STUDIES if s not in FULL])
def test_a_study_at_reduced_size_keeps_its_universal_claims(study, tmp_path, capsys):
    claims = read_claims(SWEEPS / study)
    assert claims.reduced, f"{study}: claims.toml has no [reduced] table"
    marked = [c for c in claims.claims if c.reduced]
    assert marked, f"{study}: no claim is marked reduced"
    _run(reduced_spec(SWEEPS / study, claims.reduced), tmp_path / "data")
    code = cli.main(["check-claims", str(SWEEPS / study), str(tmp_path / "data"), "--reduced"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"{len(marked)} of {len(marked)} claims agree" in out
