"""The public API's annotations, checked by mypy as a user's editor would check a call site."""

import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def _mypy(*args: str) -> subprocess.CompletedProcess:
    pytest.importorskip("mypy", reason="mypy (the test extra) is not installed")
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental", *args],
        capture_output=True, text=True, check=False, cwd=HERE.parent,
    )  # fmt: skip


def test_a_users_calls_type_check_under_strict():
    done = _mypy("--config-file", "pyproject.toml", str(HERE / "typing" / "public_api.py"))
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_check_catches_a_wrong_return_type(tmp_path):
    # a check that cannot fail proves nothing: a call site expecting the wrong type must fail it
    wrong = tmp_path / "wrong.py"
    wrong.write_text(
        "from typing_extensions import assert_type\nimport passwmr\n"
        "assert_type(passwmr.simulate({'x0': 1.0}), passwmr.TeamResult)\n"
    )
    done = _mypy("--config-file", "pyproject.toml", str(wrong))
    assert done.returncode == 1, done.stdout
    assert 'Expression is of type "Result", not "TeamResult"' in done.stdout, done.stdout
