"""Shared by the resume tests: a sweep's process killed each time it has written a part of its own,
then run to the end; what it had finished must be kept, and nothing partial ever seen."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pyarrow.parquet as pq


def kill_then_resume(command: list[str], parts: Path, *, kills: int, n_chunks: int) -> None:
    """Start `command` `kills` times, SIGKILLing it as soon as `parts` holds a part it did not
    find; then run it to the end. Checks that every part ever visible reads whole, that the
    parts finished before the last run were kept (not run again) and that no temporary is left."""
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    seen = 0
    for _ in range(kills):
        proc = subprocess.Popen(command, stderr=subprocess.DEVNULL, env=env)
        try:
            deadline = time.monotonic() + 120
            while len(list(parts.glob("part-*.parquet"))) <= seen:
                assert proc.poll() is None, "the sweep ended before it wrote a part"
                assert time.monotonic() < deadline, "no part written in 120 s"
                time.sleep(0.005)
            assert proc.poll() is None, "the sweep finished before it could be killed; make it larger"
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        found = sorted(parts.glob("part-*.parquet"))
        assert seen < len(found) < n_chunks
        seen = len(found)
        for part in found:  # no partial file is ever visible
            pq.read_table(part)
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts.glob("part-*.parquet")}
    subprocess.run(command, check=True, stderr=subprocess.DEVNULL, env=env)
    for name, stamp in kept.items():  # finished chunks were kept, not run again
        path = parts / name
        assert (path.stat().st_ino, path.stat().st_mtime_ns) == stamp
    assert not list(parts.parent.rglob(".*.tmp"))
