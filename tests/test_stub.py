"""The type stub of the native module matches what it exports (mypy's stubtest)."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_core_stub_matches_the_native_module():
    pytest.importorskip("mypy.stubtest", reason="mypy (the test extra) is not installed")
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "passwmr._core"], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stdout + run.stderr
