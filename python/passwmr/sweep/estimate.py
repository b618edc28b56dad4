"""What a sweep will take: its size, and its disk and time from a short calibration run (the
calibration itself is the kind's: runner.estimate for robots, team.estimate for teams)."""

from __future__ import annotations

import io
from dataclasses import dataclass

import pyarrow as pa
import pyarrow.parquet as pq

from .._simulate import size


@dataclass(frozen=True)
class Size:
    """What a sweep will take, from its spec and a short calibration run (`estimate`)."""

    robots: int
    robot_steps: int
    seconds_per_core: float  # the calibration's robot-steps/s on one core, over robot_steps
    disk: float  # bytes of the dataset
    calibration: str  # how it was measured

    def describe(self, cores: int | None) -> str:
        time = (
            f"{_clock(self.seconds_per_core / cores)} on {cores} cores"
            if cores
            else f"{_clock(self.seconds_per_core)} of one core"
        )
        return (
            f"size: {self.robots:,} robots, {self.robot_steps:.3g} robot-steps; estimated"
            f" {size(self.disk)} on disk and {time} ({self.calibration})"
        )


CALIBRATION_STEPS = 2_000_000  # robot-steps of the calibration run: a few tenths of a second


def size_of(n, robot_steps, ran, seconds, robots, switches, scale, log_switches, k, chunk) -> Size:
    """A Size from a calibration that ran `ran` robot-steps of `k` items in `seconds`; the switch
    log of the whole run is taken as the calibration's, `scale` times longer, capped by log_switches."""

    def parquet_bytes(table):
        sink = io.BytesIO()
        pq.write_table(table, sink, compression="zstd")
        return sink.tell()

    def marginal(frame):  # bytes per row past a part's fixed cost (footer, schema, spec)
        table = frame if isinstance(frame, pa.Table) else pa.Table.from_pandas(frame, preserve_index=False)
        if len(table) < 2:
            return parquet_bytes(table) / max(len(table), 1), 0.0
        half = len(table) // 2
        whole, first = parquet_bytes(table), parquet_bytes(table.slice(0, half))
        per_row = max(whole - first, 0) / (len(frame) - half)
        return per_row, max(whole - per_row * len(frame), 0.0)

    per_item, fixed = marginal(robots)
    per_switch, fixed_switch = marginal(switches) if len(switches) else (40.0, 0.0)
    rows = min(log_switches, len(switches) / k * scale)
    parts = -(-n // chunk)
    rate = ran / max(seconds, 1e-9)
    return Size(
        n, int(robot_steps), robot_steps / rate,
        n * (per_item + rows * per_switch) + parts * (fixed + fixed_switch),
        f"calibrated on {k} for {int(ran):,} robot-steps: {rate / 1e6:.3g} M robot-steps/s on one core",
    )  # fmt: skip


def _clock(seconds: float) -> str:
    if seconds >= 86400 * 365:
        return f"{seconds / (86400 * 365):.3g} years"
    if seconds >= 86400:
        return f"{seconds / 86400:.3g} days"
    seconds = round(seconds)
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"
