"""A sweep directory that cannot be corrupted: resume verifies every part and moves the damaged or
unpaired ones to DIR/damaged/ (never deleting), load names a damaged file, the store touches only
its own names, and a write that fails (no space, a file for --out) stops in one line."""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys

import pandas as pd
import pyarrow.parquet as pq
import pytest

from passwmr import PasswmrError
from passwmr.errors import DamagedFileError
from passwmr.sweep import dataset, load, parse, runner


def spec_text(name: str, samples: int, *, seed: int, t_end: float, log_switches: int, more: str = "") -> str:
    """A small random sweep of two replicates; `more` adds [sweep] keys and [params] lines."""
    sweep, _, params = more.partition("[params]\n")
    return f"""
[sweep]
name = "{name}"
samples = {samples}
replicates = 2
seed = {seed}
dt = 2e-3
t_end = {t_end}
log_switches = {log_switches}
{sweep}
[params]
b = {{ dist = "loguniform", low = 1, high = 8 }}
{params}
[initial]
radius = {{ dist = "uniform", low = 0.3, high = 1.5 }}
bearing = {{ dist = "uniform", low = "-pi", high = "pi" }}
theta0 = {{ dist = "uniform", low = "-pi", high = "pi" }}
"""


def team_text(samples: int, t_end: float, log_switches: int) -> str:
    """A small team sweep: teams of 3 in a disc of 0.5 m."""
    return f"""
[sweep]
name = "teams"
samples = {samples}
dt = 2e-3
t_end = {t_end}
log_switches = {log_switches}
[team]
size = 3
spread = 0.5
[robots]
theta0 = {{ dist = "uniform", low = -1, high = 1 }}
"""


THETA2 = 'theta2 = { dist = "uniform", low = 0.8, high = "pi/2" }\n'
SPEC = spec_text(
    "store", 12, seed=11, t_end=3.0, log_switches=4,
    more='method = "sobol"\nsupervisor = ["theorem", "dwell"]\n[params]\n' + THETA2,
)  # fmt: skip
CHUNK = 8  # 48 robots: 6 parts


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("store") / "ref"
    runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    return load(out)


def assert_same(got, expected):
    pd.testing.assert_frame_equal(got.robots, expected.robots, check_exact=True)
    pd.testing.assert_frame_equal(got.switches, expected.switches, check_exact=True)


def parts(folder):
    return sorted(p.name for p in folder.glob("part-*.parquet"))


def test_damaged_and_unpaired_parts_are_moved_aside_and_rerun(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference.root, out)
    robots, switches = out / "robots", out / "switches"
    names = parts(robots)
    whole = (robots / names[0]).read_bytes()
    (robots / names[0]).write_bytes(whole[: len(whole) // 2])  # truncated
    (robots / names[1]).write_bytes(b"not parquet at all" * 50)  # garbage
    (switches / names[2]).unlink()  # its switches part lost
    (switches / names[3]).write_bytes((switches / names[3]).read_bytes()[:100])  # a truncated switches part
    shutil.copy(robots / names[5], robots / names[4])  # valid parquet, the wrong robots in it
    damaged = {robots / names[0], robots / names[1], switches / names[3]}
    kept = {n: (robots / n).stat().st_mtime_ns for n in names[5:]}

    with pytest.raises(DamagedFileError) as info:  # load names the file
        load(out)
    assert str(info.value).startswith(f"{robots / names[0]}: damaged, cannot be read (")
    assert "\n" not in str(info.value)
    done = subprocess.run(
        [sys.executable, "-m", "passwmr.cli", "summarize", str(out)], capture_output=True, text=True
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and f"{robots / names[0]}: damaged" in done.stderr

    contents = {p: p.read_bytes() for p in damaged}
    log = _run(out)
    moved = [line for line in log.splitlines() if line.startswith("note: moved aside")]
    assert len(moved) == 9, log  # 5 robots parts, and the 4 switches parts beside them
    for path, data in contents.items():  # nothing deleted: every damaged file is in damaged/, as it was
        assert (out / "damaged" / path.parent.name / path.name).read_bytes() == data
    assert parts(out / "damaged" / "robots") == names[:5]
    assert parts(out / "damaged" / "switches") == [names[0], names[1], names[3], names[4]]
    assert f"its switches part {switches / names[2]} is missing" in log
    assert "not those of its name" in log  # the copied part
    assert "written for another spec" not in log
    assert_same(load(out), reference)
    assert {n: (robots / n).stat().st_mtime_ns for n in names[5:]} == kept  # sound parts not rerun


def test_a_copied_part_of_the_wrong_range_or_spec_is_moved(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference.root, out)
    other = tmp_path / "other"
    runner.run(parse(SPEC.replace("seed = 11", "seed = 12")), other, chunk=CHUNK, progress=False)
    name = parts(out / "robots")[2]
    for folder in ("robots", "switches"):
        shutil.copy(other / folder / name, out / folder / name)
    extra = dataset.part_name(48, 56)  # beyond the sweep's 48 robots
    shutil.copy(out / "robots" / parts(out / "robots")[0], out / "robots" / extra)
    log = _run(out)
    assert "written for another spec" in log and "are not all in this sweep of 48" in log
    assert (out / "damaged" / "robots" / extra).exists()
    assert_same(load(out), reference)


def test_overlapping_parts_of_another_chunking_are_resolved(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference.root, out)
    five = tmp_path / "five"
    runner.run(parse(SPEC), five, chunk=5, progress=False)
    for folder in ("robots", "switches"):
        for name in parts(five / folder)[:4]:  # robots 0..19 again, cut at 5, 10, 15
            shutil.copy(five / folder / name, out / folder / name)
    with pytest.raises(DamagedFileError, match="a robot appears twice"):
        load(out)
    runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    assert_same(load(out), reference)
    assert len(parts(out / "damaged" / "robots")) >= 3


def test_files_of_the_user_are_left_alone(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference.root, out)
    names = parts(out / "robots")
    (out / "switches" / names[1]).unlink()  # a resume has something to do
    mine = {
        out / "switches" / "part-mine.parquet": b"mine",
        out / "robots" / "part-1-2.parquet": b"mine",
        out / "robots" / "notes.txt": b"mine",
        out / "robots" / ".hidden.tmp": b"mine",
        out / "robots" / ".part-1.parquet.tmp": b"mine",
        out / "README": b"mine",
        out / "damaged" / "robots" / names[1]: b"an older one",
    }
    for path, data in mine.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    stray = out / "robots" / f".{names[2]}.tmp"  # the store's own temporary: removed
    stray.write_bytes(b"half a part")
    _run(out)
    for path, data in mine.items():
        assert path.read_bytes() == data, path
    assert not stray.exists()
    assert (out / "damaged" / "robots" / f"{names[1]}.1").exists()  # moved beside the older one
    assert_same(load(out), reference)


def test_a_spec_with_control_characters_runs_loads_and_resumes(tmp_path):
    text = SPEC.replace('name = "store"', 'name = "store"\ndescription = "a\\rb\\u0000\\t\\u001bc\\"d"')
    spec = parse(text)
    out = tmp_path / "out"
    runner.run(spec, out, chunk=CHUNK, progress=False)
    data = load(out)
    assert data.spec.description == 'a\rb\x00\t\x1bc"d' and data.spec == spec
    assert (
        parse(pq.read_schema(out / "robots" / parts(out / "robots")[0]).metadata[b"passwmr.spec"].decode())
        == spec
    )
    runner.run(spec, out, chunk=CHUNK, progress=False)  # resume accepts it as the same sweep
    done = subprocess.run(
        [sys.executable, "-m", "passwmr.cli", "summarize", str(out)], capture_output=True, text=True
    )
    assert done.returncode == 0 and 'b\x00\t\x1bc"d' in done.stdout


def test_no_space_left_stops_in_one_line_and_a_rerun_finishes(reference, tmp_path, monkeypatch):
    out = tmp_path / "out"
    real, calls = dataset.pq.write_table, []

    def full_disk(table, where, **kwargs):
        calls.append(where)
        if len(calls) == 5:  # the third chunk's switches part
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(where))
        return real(table, where, **kwargs)

    monkeypatch.setattr(dataset.pq, "write_table", full_disk)
    with pytest.raises(PasswmrError) as info:
        runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    message = str(info.value)
    assert message.startswith(f"{out / 'switches' / dataset.part_name(16, 24)}: cannot write (No space left")
    assert "run the same command again to resume" in message and "\n" not in message
    assert not list(out.rglob("*.tmp")) and not (out / dataset.LOCK_FILE).exists()
    assert len(parts(out / "robots")) == 2
    monkeypatch.setattr(dataset.pq, "write_table", real)
    runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    assert_same(load(out), reference)


@pytest.mark.parametrize("where", ["file", "proc"])
def test_an_out_that_cannot_be_a_directory_is_refused_in_one_line(tmp_path, where):
    spec_file = tmp_path / "s.toml"
    spec_file.write_text(SPEC)
    out = spec_file if where == "file" else "/proc/passwmr-test/out"
    done = subprocess.run(
        [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out), "--yes"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    last = done.stderr.splitlines()[-1]
    assert "Traceback" not in done.stderr
    expected = (
        f"{out}: a file, not a directory" if where == "file" else f"{out}: cannot create the directory ("
    )
    assert last.startswith("passwmr sweep: error: " + expected), last


def test_the_size_is_printed_and_a_huge_sweep_refused_without_yes(tmp_path):
    spec_file = tmp_path / "huge.toml"
    spec_file.write_text(SPEC.replace("samples = 12", "samples = 1000000000"))
    out = tmp_path / "huge"
    done = subprocess.run(
        [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 2 and not out.exists()
    size, error = done.stderr.splitlines()[-2:]
    assert (
        size.startswith("size: 4,000,000,000 robots, 6e+12 robot-steps; estimated ")
        and " on disk and " in size
    )
    assert error.startswith("passwmr sweep: error: ") and "6e+12 robot-steps, more than the 1e+12" in error


def _run(out) -> str:
    import io

    log = io.StringIO()
    runner.run(parse(SPEC), out, chunk=CHUNK, stream=log)
    return log.getvalue()


def test_a_flipped_bit_in_a_part_of_the_right_length_is_found(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference.root, out)
    path = out / "robots" / parts(out / "robots")[3]
    column = pq.read_metadata(path).row_group(0).column(list(reference.robots.columns).index("x"))
    data = bytearray(path.read_bytes())
    data[column.data_page_offset + column.total_compressed_size - 2] ^= 0x10  # in x's page, not the footer
    path.write_bytes(bytes(data))
    assert pq.read_metadata(path).num_rows == CHUNK
    with pytest.raises(DamagedFileError, match=f"^{path}: damaged, cannot be read"):
        load(out)
    log = _run(out)
    assert f"{path} -> {out / 'damaged' / 'robots' / path.name}: unreadable (" in log
    assert_same(load(out), reference)
