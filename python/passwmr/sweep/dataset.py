"""The on-disk dataset of a sweep, and `load` to read it back.

    DIR/sweep.toml                    the spec in canonical form, and a [run] table (versions, start)
    DIR/robots/part-A-B.parquet       robots A..B-1: ids, inputs, summary and bound columns
    DIR/switches/part-A-B.parquet     their switch log (the first log_switches switches of each)
    DIR/.passwmr.lock                 while a run writes: its process id and host
    DIR/damaged/                      parts a resume found damaged or unpaired, moved aside (never deleted)
    DIR/.staged/TOKEN/                parts a Dask worker wrote, until the client commits them (below)

A chunk is written to a hidden temporary file and renamed into place (switches first, robots
last), so a reader never sees a partial file and a chunk is finished exactly when its robots part
exists. Readers that list the directories (pandas, pyarrow, polars, duckdb with `*.parquet`)
ignore the hidden temporaries. Every part carries the spec and the run metadata in its parquet
key-value metadata (`passwmr.spec`, `passwmr.run`), and what it holds (`passwmr.part`: its range
and row count; a robots part also the row count of its switches part); its pages carry CRC
checksums.

One run at a time: a run holds an exclusive lock (flock) on DIR/.passwmr.lock from before it
reads the directory until its last write; a second run is refused, naming the holder's process
and host. The kernel drops the lock of a process that dies however it dies, so a stale lock file
is taken over by the next run. On resume, under the lock, every part is verified (readable footer,
range, row counts, schema, the same spec, the switches part present and of the recorded rows);
a part that fails is moved to DIR/damaged/ with its partner and its chunk runs again. The store
touches only the names it writes (`part-<12 digits>-<12 digits>.parquet`, their hidden
temporaries, sweep.toml, the lock); any other file in DIR is left alone.

DIR is a local path or an fsspec URL (storage.py: s3://bucket/run, ...). On a Dask cluster the
workers may write the parts themselves (`stage`): each attempt of a chunk writes under its own
DIR/.staged/TOKEN/ and reports what it wrote (rows, md5 of each file); the client `commit`s a chunk
only from such a report, after checking the staged files' digests, by moving them to their final
names (switches first, robots last, as above). An attempt never reported, or a client that died
before committing, leaves only DIR/.staged/, which the next run removes under the lock.

A team sweep (team.py; its sweep.toml has a [team] table) has the same layout with teams/ in place
of robots/ (one row per team), written by the same code (team.TeamStore); `read` reads either kind.
"""

from __future__ import annotations

import datetime as _dt
import errno
import hashlib
import json
import os
import re
import socket
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import DamagedFileError, InvalidInputError, PasswmrError, SweepLockedError
from . import sampling
from .spec import Spec, is_team_spec, parse
from .storage import Lease, Url, discard, location, move, opened, publish, put, remove_tree

SPEC_FILE = "sweep.toml"
LOCK_FILE = ".passwmr.lock"
DAMAGED = "damaged"
STAGED = ".staged"
PART_KEY = b"passwmr.part"
_PART = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")
_TMP = re.compile(r"^\.(part-\d{12}-\d{12}\.parquet|sweep\.toml)\.tmp$")
_OURS = (SPEC_FILE, LOCK_FILE, f".{SPEC_FILE}.tmp", STAGED)  # files of DIR itself that the store writes
Table = pa.Table | pd.DataFrame  # a chunk's rows, as the store writes them


def part_name(start: int, stop: int) -> str:
    return f"part-{start:012d}-{stop:012d}.parquet"


class Lock:
    """An exclusive flock on DIR/.passwmr.lock, naming its holder in the file.

    Acquired: the file is ours (after locking, it is checked to still be the file at that path,
    since a releasing run unlinks it). Released: unlinked, then closed. A dead holder's lock is
    dropped by the kernel, so its leftover file is simply locked and rewritten."""

    def __init__(self, root: Path):
        self.root, self.path, self.fd = root, root / LOCK_FILE, None

    def acquire(self) -> Lock:
        import fcntl

        _make_dir(self.root)
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise InvalidInputError(f"{self.root}: cannot write there ({exc.strerror})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = os.read(fd, 4096).decode(errors="replace").strip() or "a process starting up"
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    raise SweepLockedError(
                        f"{self.root}: another run is writing this sweep ({holder}); wait for it to end"
                        f" or stop it, then run again (the lock is {self.path})"
                    ) from None
                raise PasswmrError(
                    f"{self.path}: cannot lock ({exc.strerror}); use a local disk for --out"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # unlinked by the run that held it, between our open and our lock
                os.close(fd)
                continue
            now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} on host {socket.gethostname()}, since {now}\n".encode())
            self.fd = fd
            return self

    def check(self) -> None:
        """Nothing to check: a flock is held until released or its holder dies."""

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def _make_dir(path: Path | Url) -> None:
    if isinstance(path, Url) and not path.has_dirs:
        return  # a prefix of an object store: nothing to make, and a file is no obstacle
    if path.exists() and not path.is_dir():
        raise InvalidInputError(f"{path}: a file, not a directory; choose another --out")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot create the directory ({exc.strerror})") from None


class Store:
    """Reads and writes the files of one sweep directory."""

    noun, id_column = "robots", "robot"

    def __init__(self, root: str | Path):
        self.root = location(root)
        self.robots_dir = self.root / "robots"
        self.switches_dir = self.root / "switches"

    def lock(self) -> Lock | Lease:
        return Lease(self.root) if isinstance(self.root, Url) else Lock(self.root)

    def read_spec(self) -> tuple[Spec, dict] | None:
        """The stored spec and run metadata, None for a directory that holds no sweep yet."""
        path = self.root / SPEC_FILE
        if self.root.exists() and not self.root.is_dir():
            raise InvalidInputError(f"{self.root}: a file, not a directory; choose another --out")
        if not path.exists():
            if self.root.exists() and any(p.name not in _OURS for p in self.root.iterdir()):
                raise InvalidInputError(
                    f"{self.root}: not empty and holds no {SPEC_FILE}; choose another --out"
                )
            return None
        text = _read_text(path)
        if is_team_spec(text):
            raise InvalidInputError(f"{self.root} holds a team sweep; use another --out or remove it")
        return _parse_stored(path, text, parse), _run_table(text)

    def initialize(self, spec: Spec, run: dict) -> None:
        for folder in (self.robots_dir, self.switches_dir):
            _make_dir(folder)
        if not (self.root / SPEC_FILE).exists():
            _atomic_write(self.root / SPEC_FILE, spec.to_toml(run).encode())

    def clean(self) -> None:
        """Drop the temporaries of an interrupted write (only their exact names: under the lock no
        other run is writing one)."""
        for folder in (self.root, self.robots_dir, self.switches_dir):
            for path in folder.iterdir() if folder.is_dir() else ():
                if _TMP.match(path.name) and path.is_file():
                    path.unlink()
        self.clean_staged()

    def clean_staged(self) -> None:
        """Drop every uncommitted attempt (DIR/.staged/): under the lock, or once all are committed."""
        remove_tree(self.root / STAGED)

    def repair(self, total: int, meta: dict, schemas: tuple[pa.Schema, pa.Schema] | None) -> list[str]:
        """Verify every part and move aside (to DIR/damaged/) what fails, its partner with it; return
        one line per part moved. Run under the lock, after `clean`.

        A robots part passes if its footer reads, its range lies in 0..total and overlaps no part
        kept before it, its rows are its range, its schema is `schemas[0]`, it was written for this
        spec, and its switches part passes the same (schema `schemas[1]`, the rows recorded in the
        robots part). A switches part without its robots part is moved too."""
        moved = []
        kept_until = 0
        for a, b, name in self._parts(self.robots_dir):
            problem = None
            if not (a < b <= total):
                problem = f"robots {a}..{b - 1} are not all in this sweep of {total}"
            elif a < kept_until:
                problem = f"overlaps a part kept before it (up to {kept_until - 1})"
            problem = problem or self._verify(name, a, b, meta, schemas)
            if problem:
                moved += self._move_aside(name, problem)
            else:
                kept_until = b
        robots = {name for _, _, name in self._parts(self.robots_dir)}
        for _, _, name in self._parts(self.switches_dir):
            if name not in robots:
                moved += self._move_aside(
                    name, f"its {self.noun} part is missing", folders=(self.switches_dir,)
                )
        return moved

    def _verify(self, name: str, a: int, b: int, meta: dict, schemas) -> str | None:
        main = _footer(self.robots_dir / name)
        if isinstance(main, str):
            return main
        info, rows = _part_info(main), b - a
        if (info.get("start", a), info.get("stop", b)) != (a, b):
            return (
                f"it holds {self.noun} {info.get('start')}..{info.get('stop', 0) - 1}, not those of its name"
            )
        if main.num_rows != rows or info.get("rows", rows) != rows:
            return f"{main.num_rows} rows for a range of {rows}"
        if main.metadata.get(b"passwmr.spec") != meta[b"passwmr.spec"]:
            return "written for another spec"
        if schemas and not _same_schema(main.schema.to_arrow_schema(), schemas[0]):
            return "its columns differ from this sweep's"
        partner = self.switches_dir / name
        if not partner.exists():
            return f"its switches part {partner} is missing"
        switches = _footer(partner)
        if isinstance(switches, str):
            return f"its switches part: {switches}"
        if (_part_info(switches).get("start", a), _part_info(switches).get("stop", b)) != (a, b):
            return "its switches part holds other robots"
        if "switches" in info and switches.num_rows != info["switches"]:
            return f"its switches part has {switches.num_rows} rows, {info['switches']} were written"
        if schemas and not _same_schema(switches.schema.to_arrow_schema(), schemas[1]):
            return "its switches part's columns differ from this sweep's"
        for path, whose in ((self.robots_dir / name, ""), (partner, "its switches part: ")):
            if isinstance(path, Url):  # an object store checks its objects' bytes itself; spare the download
                continue
            try:  # every page against its CRC: a flipped bit of a part of the right length
                pq.read_table(path, page_checksum_verification=True, use_threads=False)
            except (OSError, pa.ArrowException) as exc:
                return f"{whose}unreadable ({_line(exc)})"
        return None

    def _move_aside(self, name: str, problem: str, folders=None) -> list[str]:
        out = []
        for folder in folders or (self.robots_dir, self.switches_dir):
            path = folder / name
            if not path.exists():
                continue
            target_dir = self.root / DAMAGED / folder.name
            _make_dir(target_dir)
            target, i = target_dir / name, 0
            while target.exists():
                i += 1
                target = target_dir / f"{name}.{i}"
            move(path, target)
            out.append(f"{path} -> {target}: {problem if not out else 'the partner of the part above'}")
        return out

    def _parts(self, folder: Path) -> list[tuple[int, int, str]]:
        out = []
        for path in folder.iterdir() if folder.is_dir() else ():
            match = _PART.match(path.name)
            if match:
                out.append((int(match[1]), int(match[2]), path.name))
        return sorted(out)

    def finished(self) -> list[tuple[int, int]]:
        return [(a, b) for a, b, _ in self._parts(self.robots_dir)]

    def write(self, start: int, stop: int, robots: Table, switches: Table, meta: dict) -> None:
        """Write one chunk here (the client, or a local run): switches part first, robots part last."""
        name = part_name(start, stop)
        for folder, frame, part_meta in _tables(self, start, stop, robots, switches, meta):
            _write_parquet(folder / name, frame, part_meta)

    def stage(self, start: int, stop: int, robots: Table, switches: Table, meta: dict, token: str) -> dict:
        """Write one chunk as attempt `token` (a worker), under DIR/.staged/TOKEN/; return the report
        the client commits it from: the range, the row counts and the md5 of each file."""
        name, report = part_name(start, stop), {"start": start, "stop": stop, "token": token, "md5": {}}
        report.update(rows=len(robots), switches=len(switches))
        for folder, frame, part_meta in _tables(self, start, stop, robots, switches, meta):
            data = _encode(frame, part_meta)
            staged = self.root / STAGED / token / folder.name
            _make_dir(staged)
            put(staged / name, data)
            report["md5"][folder.name] = hashlib.md5(data, usedforsecurity=False).hexdigest()
        return report

    def commit(self, report: dict) -> None:
        """Publish a staged chunk (the client): its files checked against the worker's report, then
        moved to their final names, switches first; the robots part's arrival is the commit."""
        from .storage import digest

        name, attempt = part_name(report["start"], report["stop"]), self.root / STAGED / report["token"]
        folders = (self.switches_dir, self.robots_dir)
        for folder in folders:
            staged = attempt / folder.name / name
            try:
                got = digest(staged)
            except FileNotFoundError:
                got = "nothing (missing)"
            except OSError as exc:
                raise PasswmrError(
                    f"{staged}: cannot be read to commit it ({_line(exc)}); run again"
                ) from None
            if got != report["md5"][folder.name]:
                raise DamagedFileError(
                    f"{staged}: holds md5 {got}, its worker wrote {report['md5'][folder.name]};"
                    " the store lost or changed a staged part: run the same command again to rerun its chunk"
                )
        try:
            for folder in folders:
                publish(attempt / folder.name / name, folder / name)
            if isinstance(attempt, Url):  # only its objects: an object store has no folders
                discard([attempt / folder.name / name for folder in folders])
            else:
                remove_tree(attempt)
        except OSError as exc:
            raise PasswmrError(
                f"{self.root}: cannot commit {self.noun} {report['start']}..{report['stop'] - 1}"
                f" ({_line(exc)}); the committed chunks are kept: run the same command again to resume"
            ) from None


def _tables(store: Store, start: int, stop: int, robots, switches, meta: dict):
    """(folder, frame, parquet metadata) of a chunk's two parts, in the order they are published."""
    part = {"start": start, "stop": stop}
    info = {**part, "rows": len(robots), "switches": len(switches)}
    return (
        (store.switches_dir, switches, {**meta, PART_KEY: _json({**part, "rows": len(switches)})}),
        (store.robots_dir, robots, {**meta, PART_KEY: _json(info)}),
    )


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DamagedFileError(f"{path}: cannot be read ({_line(exc)})") from None


def _parse_stored(path: Path, text: str, parser):
    try:
        return parser(text)
    except InvalidInputError as exc:
        raise DamagedFileError(f"{path}: not a spec passwmr can read ({exc})") from None


def metadata(spec: Spec, run: dict) -> dict[bytes, bytes]:
    return {
        b"passwmr.spec": spec.to_toml().encode(),
        b"passwmr.run": json.dumps(run, sort_keys=True).encode(),
    }


def schemas(robots: Table, switches: Table) -> tuple[pa.Schema, pa.Schema]:
    """The arrow schemas the parts of these two tables get (what `repair` compares against)."""
    return tuple(_arrow(t).schema.remove_metadata() for t in (robots, switches))


def _same_schema(a: pa.Schema, b: pa.Schema) -> bool:
    def plain(schema):  # string and large_string are one kind (pandas versions differ on it)
        return [(f.name, str(f.type).replace("large_", "")) for f in schema]

    return plain(a) == plain(b)


def _footer(path: Path | Url):
    """The parquet footer of a part, or a one-line reason why it cannot be read."""
    try:
        with opened(path) as source:
            return pq.read_metadata(source)
    except (OSError, pa.ArrowException) as exc:
        return f"unreadable ({_line(exc)})"


def _part_info(footer) -> dict:
    try:
        return json.loads((footer.metadata or {}).get(PART_KEY, b"{}"))
    except ValueError:
        return {}


def _json(data: dict) -> bytes:
    return json.dumps(data, sort_keys=True).encode()


def _line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _arrow(rows: Table) -> pa.Table:
    """A chunk's rows as Arrow: the robot kind builds them so; a frame (teams, a user's) converted."""
    return rows if isinstance(rows, pa.Table) else pa.Table.from_pandas(rows, preserve_index=False)


def _table(rows: Table, meta: dict) -> pa.Table:
    table = _arrow(rows)
    return table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})


# No dictionary encoding: a part's float columns are nearly all distinct (or constant, which
# zstd takes as well), so the dictionaries cost ~30 % of the encoding and made parts larger.
_PARQUET = {"compression": "zstd", "write_page_checksum": True, "use_dictionary": False}


def _encode(frame: Table, meta: dict) -> bytes:
    """A part's parquet bytes, as `_write_parquet` writes them."""
    sink = pa.BufferOutputStream()
    pq.write_table(_table(frame, meta), sink, **_PARQUET)
    return sink.getvalue().to_pybytes()


def _write_parquet(path: Path | Url, frame: Table, meta: dict) -> None:
    if isinstance(path, Url):  # an object store's put is atomic: no temporary
        _remote_put(path, _encode(frame, meta))
        return
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        pq.write_table(_table(frame, meta), tmp, **_PARQUET)
        _atomic_rename(tmp, path)
    except OSError as exc:
        _write_failed(tmp, path, exc)


def _remote_put(path: Url, data: bytes) -> None:
    try:
        put(path, data)
    except OSError as exc:
        raise PasswmrError(
            f"{path}: cannot write ({_line(exc)}); what was written before is kept: run the same command"
            " again to resume"
        ) from None


def _atomic_write(path: Path | Url, data: bytes) -> None:
    if isinstance(path, Url):
        _remote_put(path, data)
        return
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_bytes(data)
        _atomic_rename(tmp, path)
    except OSError as exc:
        _write_failed(tmp, path, exc)


def _write_failed(tmp: Path, path: Path, exc: OSError):
    try:
        tmp.unlink()
    except OSError:
        pass
    raise PasswmrError(
        f"{path}: cannot write ({exc.strerror or _line(exc)}); what was written before is kept: make room"
        " (or fix the permissions) and run the same command again to resume"
    ) from None


def _atomic_rename(tmp: Path, path: Path) -> None:
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _run_table(text: str) -> dict:
    from .spec import tomllib

    return dict(tomllib.loads(text).get("run", {}))


@dataclass(frozen=True)
class Dataset:
    """A sweep read back: `robots` (one row per robot, by robot id), `switches`, and the `spec`."""

    root: Path
    spec: Spec
    run: dict
    robots: pd.DataFrame
    switches: pd.DataFrame

    @property
    def complete(self) -> bool:
        return len(self.robots) == self.spec.n_robots

    def inputs(self, robot: int) -> tuple[dict, dict]:
        """The `simulate` input of one robot and its settings, recomputed from the spec."""
        where, cols = sampling.robots(self.spec, robot, robot + 1)
        # every setting of the arm: supervisor, decouple, controller and the world
        return sampling.simulate_inputs(cols), self.spec.settings(int(where.arm[0]))

    def rerun(self, robot: int, *, log_switches: int | None = None, record_every: int | None = None):
        """Simulate one robot of the sweep again, e.g. to look at a violation `summarize` names.

        The result is numbered as in the sweep (the summary's index and the `robot` columns are
        `robot`); `log_switches=None` logs every switch (as many as the sweep counted)."""
        from .._simulate import simulate

        robot = int(robot)
        robots, settings = self.inputs(robot)
        if log_switches is None:
            log_switches = _switch_count(self.robots, "robot", robot, settings["t_end"] / settings["dt"])
        result = simulate(robots, **settings, log_switches=log_switches, record_every=record_every)
        return _renumbered(result, "robot", robot, ("switches", "trajectory"))

    def __repr__(self) -> str:
        return _repr(self, "robots", self.robots, self.spec.n_robots, self.spec.arm_name)

    def _repr_html_(self) -> str:
        return _repr_html(self, "robots", self.robots, self.spec.n_robots, self.spec.arm_name)


def _switch_count(frame: pd.DataFrame, column: str, key: int, steps: float) -> int:
    """The switch count the sweep stored for one robot (or team): what a rerun must log to keep
    them all; every step's worth when that row is not in the dataset yet."""
    ids = frame[column].to_numpy()
    at = int(np.searchsorted(ids, key))
    if at < len(ids) and ids[at] == key:
        return int(frame["n_switch"].iloc[at])
    return int(steps + 0.5)


def _renumbered(result, column: str, key: int, tables: tuple[str, ...]):
    result.summary.index = pd.Index([key], name=column)
    for name in tables:
        table = getattr(result, name)
        if table is not None:
            table[column] = np.full(len(table), key, dtype=table[column].dtype)
    return result


def _arm_rows(frame: pd.DataFrame, arm_name) -> list[dict]:
    """Per arm of the rows there: counts, ok, settled, and violations of Theorem 1's claims where
    it applies (hypotheses hold and every switch met 1)-2))."""
    from .bounds import CLAIMS

    rows = []
    for arm, sub in frame.groupby("arm", sort=True):
        applies = sub["hypothesis_ok"].to_numpy() & sub["premise_all"].to_numpy()
        claims = [c for c in CLAIMS if c in sub]
        violated = (
            ~np.logical_and.reduce([sub[c].to_numpy() for c in claims])
            if claims
            else np.zeros(len(sub), bool)
        )
        rows.append({
            "arm": int(arm), "name": arm_name(int(arm)), "rows": len(sub),
            "ok": int((sub["status"] == "ok").sum()), "settled": int(sub["settled"].sum()),
            "theorem applies": int(applies.sum()), "claims violated": int((applies & violated).sum()),
        })  # fmt: skip
    return rows


def _repr(data, noun: str, frame: pd.DataFrame, total: int, arm_name) -> str:
    state = "complete" if len(frame) == total else "INCOMPLETE"
    arms = "; ".join(
        f"arm {r['arm']} {r['name']}: ok {r['ok']}, settled {r['settled']},"
        f" claims violated {r['claims violated']} of {r['theorem applies']}"
        for r in _arm_rows(frame, arm_name)
    )
    head = f"{type(data).__name__} {data.root}: {data.spec.name!r}, {len(frame)} of {total} {noun} ({state})"
    return f"<{head}; {arms}>"


def _repr_html(data, noun: str, frame: pd.DataFrame, total: int, arm_name) -> str:
    from html import escape

    state = "complete" if len(frame) == total else "<b>INCOMPLETE</b>"
    rows = _arm_rows(frame, arm_name)
    head = ["arm", noun, "ok", "settled", "theorem applies", "claims violated"]
    body = "".join(
        "<tr>" + f"<td>{r['arm']}: {escape(r['name'])}</td>" + "".join(
            f"<td>{r[k]}</td>" for k in ("rows", "ok", "settled", "theorem applies", "claims violated")
        ) + "</tr>"
        for r in rows
    )  # fmt: skip
    return (
        f"<p><b>{type(data).__name__}</b> <code>{escape(str(data.root))}</code>:"
        f" {escape(data.spec.name)}, {len(frame)} of {total} {noun}, {state}</p>"
        "<table><tr>" + "".join(f"<th>{h}</th>" for h in head) + f"</tr>{body}</table>"
    )


def read(store: Store) -> tuple:
    """The spec, the run table, and the two tables of the finished chunks of `store` (of any kind:
    sweep/__init__.py's `load` picks the store and the dataset class). A part that cannot be read
    (or its switches part missing) raises DamagedFileError naming the file."""
    path = store.root / SPEC_FILE
    if not path.is_file():
        raise InvalidInputError(f"{store.root}: no {SPEC_FILE}; not a sweep directory")
    spec, run = store.read_spec()
    parts = store.finished()
    if not parts:
        raise InvalidInputError(f"{store.root}: no finished chunk yet")
    key = store.id_column
    main = _read(store.robots_dir, parts, key).sort_values(key, kind="stable", ignore_index=True)
    switches = _read(store.switches_dir, parts, None).sort_values(
        [key, "i"], kind="stable", ignore_index=True
    )
    if not np.array_equal(main[key].to_numpy(), np.unique(main[key].to_numpy())):
        raise DamagedFileError(
            f"{store.robots_dir}: a {key} appears twice (overlapping parts); run the sweep's command again"
            " to move the extra parts to damaged/"
        )
    return spec, run, main, switches


def _read(folder: Path, parts: list[tuple[int, int]], key: str | None) -> pd.DataFrame:
    tables = []
    for a, b in parts:
        path = folder / part_name(a, b)
        try:
            with opened(path) as source:
                table = pq.read_table(source, page_checksum_verification=True)
        except FileNotFoundError:
            raise DamagedFileError(
                f"{path}: missing (its partner part exists); run the sweep's command again to rerun the chunk"
            ) from None
        except (OSError, pa.ArrowException) as exc:
            raise DamagedFileError(
                f"{path}: damaged, cannot be read ({_line(exc)}); run the sweep's command again: it moves"
                " the part to damaged/ and reruns its chunk"
            ) from None
        if key is not None and table.num_rows != b - a:
            raise DamagedFileError(
                f"{path}: {table.num_rows} rows for {key}s {a}..{b - 1}; run the sweep's command again"
            )
        tables.append(table)
    return pa.concat_tables(tables).to_pandas()
