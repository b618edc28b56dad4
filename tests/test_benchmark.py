"""The throughput benchmark in its quick mode: passwmr, the numba kernel and numpy (the reference
integrator) agree on every robot's switch count and final state. No timing is asserted."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "throughput.py"


def test_quick_benchmark_agrees(tmp_path):
    out = tmp_path / "quick.json"
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--json", str(out)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("agreement: ")]
    assert len(lines) == 1 and lines[0].startswith("agreement: OK"), proc.stdout
    result = json.loads(out.read_text())
    assert result["mode"] == "quick" and result["agreement"]["ok"]
    assert result["agreement"]["switches"] >= 50, "the check needs switching robots"
    for pair in ("passwmr-numba", "passwmr-numpy", "numpy-numba"):
        assert result["agreement"][pair]["mismatches"] == {}
        assert result["agreement"][pair]["max_state_deviation"] <= 1e-9
