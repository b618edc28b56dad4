"""The throughput benchmark's workloads of issue 16 at their tiny size: the main job's sweep robots (both
supervisors), fig6-like teams (4 and 16 robots, chain and complete graphs) and sensor noise each agree
with their numba kernel robot for robot, and every workload's summary line parses. No timing is asserted."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "throughput.py"
TEAMS = ("team4_chain", "team4_complete", "team16_chain", "team16_complete")
NS_KEYS = ("passwmr_2t_ns", "passwmr_1t_ns", "numba_ns", "numba_over_passwmr")


def parse_summaries(stdout: str) -> dict[str, dict[str, str]]:
    """{workload: {key: value}} from the `summary: workload=NAME key=value ...` lines."""
    out = {}
    for line in stdout.splitlines():
        if line.startswith("summary: "):
            fields = dict(part.split("=", 1) for part in line.removeprefix("summary: ").split())
            out[fields.pop("workload")] = fields
    return out


def test_tiny_workloads_agree_and_parse(tmp_path):
    out = tmp_path / "tiny.json"
    command = [sys.executable, str(SCRIPT), "--size", "tiny", "--workload", "main", "--workload", "team",
               "--workload", "noise", "--json", str(out)]  # fmt: skip
    proc = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "all agreements: OK" in proc.stdout, proc.stdout

    summaries = parse_summaries(proc.stdout)
    assert set(summaries) == {"main", "noise", *TEAMS}, proc.stdout
    for name, fields in summaries.items():
        assert fields["agreement"] == "OK", (name, fields)
        for key in NS_KEYS:
            assert float(fields[key]) > 0, (name, key, fields)
    assert float(summaries["main"]["over_gentle"]) > 0
    assert 0 <= float(summaries["main"]["decayed_fraction"]) <= 1
    assert float(summaries["noise"]["over_noiseless_twin"]) > 0

    result = json.loads(out.read_text())["workloads"]
    main, noise = result["main"], result["noise"]
    # Both supervisors ran: the dwell arm switches at every dwell outside L, so far more than 100 here.
    assert main["agreement"]["switches"] >= 1000 and main["agreement"]["mismatches"] == {}
    assert main["agreement"]["max_state_deviation"] <= 1e-9
    assert main["robots"] == 128 and main["steps"] == 30000
    assert noise["streams_bit_identical"] and noise["agreement"]["switches"] >= 100
    assert noise["agreement"]["max_effort_rel_deviation"] <= 1e-9
    # The check needs switching teams: each team size and graph but the stiffest (16, complete) switches.
    for name in TEAMS[:3]:
        assert result["team"][name]["agreement"]["switches"] > 0, name
    for name in TEAMS:
        assert result["team"][name]["agreement"]["mismatches"] == {}, name
        assert result["team"][name]["threads_bit_identical"], name
