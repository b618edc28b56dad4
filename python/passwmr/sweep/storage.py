"""Where a sweep's files live: a local directory, or an fsspec URL (s3://bucket/run, ...).

`location(out)` gives a pathlib.Path for a local path or a file:// URL (a shared filesystem is a
local path on every host), and a `Url` for any other fsspec protocol. A Url has the few Path
methods the Store uses (`/`, name, exists, is_dir, is_file, iterdir, mkdir, rmdir, read_text,
unlink), so one Store serves both; the byte-level operations that differ (an atomic put, a move,
a digest, opening a part for pyarrow) are the functions below, which take either.

What an object store changes, and how the store keeps its guarantees there:
- a put is atomic (the object appears whole or not at all), so no temporary-and-rename is needed;
- there is no rename: a move is a server-side copy then a delete (S3 CopyObject is atomic too);
- there is no flock: `Lease` is the lock, an object created only if absent (If-None-Match) and
  renewed by its holder (If-Match on its own ETag); a holder that stopped renewing for
  `lease` seconds (PASSWMR_LOCK_LEASE, default 60) is dead, and the next run takes the lock over.
Credentials and the endpoint come from the usual places of the filesystem (for S3: the AWS_*
environment variables, ~/.aws, or AWS_ENDPOINT_URL for an S3-compatible server).
"""

from __future__ import annotations

import datetime as _dt
import errno
import hashlib
import os
import socket
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from ..errors import InvalidInputError, PasswmrError, SweepLockedError

_OBJECT_STORES = {"s3", "s3a", "gs", "gcs", "az", "abfs", "abfss"}  # no directories to make
LEASE = 60.0  # seconds without renewal after which a remote lock's holder counts as dead


def location(out) -> Path | Url:
    """A Path for a local path or a file:// URL, a Url for another fsspec URL."""
    if isinstance(out, (Path, Url)):
        return out
    text = os.fspath(out)
    if "://" not in text:
        return Path(text)
    if text.startswith("file://"):
        return Path(text[len("file://") :])
    try:
        from fsspec.core import url_to_fs
    except ImportError as exc:
        raise PasswmrError(f"--out {text}: a URL needs fsspec ({exc}): pip install 'passwmr[dask]'") from None
    try:
        fs, path = url_to_fs(text)
    except (ImportError, ValueError) as exc:  # an unknown protocol, or its package missing
        raise InvalidInputError(f"--out {text}: {_line(exc)}") from None
    return Url(fs, path)


class Url:
    """A file or folder of an fsspec filesystem, with the Path methods the Store needs."""

    def __init__(self, fs, path: str):
        self.fs, self.path = fs, path.rstrip("/")

    def __truediv__(self, name: str) -> Url:
        return Url(self.fs, f"{self.path}/{name}")

    def __str__(self) -> str:
        return self.fs.unstrip_protocol(self.path)

    __repr__ = __str__

    def __eq__(self, other) -> bool:
        return isinstance(other, Url) and (self.fs, self.path) == (other.fs, other.path)

    def __hash__(self) -> int:
        return hash(self.path)

    @property
    def name(self) -> str:
        return self.path.rsplit("/", 1)[-1]

    @property
    def parent(self) -> Url:
        return Url(self.fs, self.path.rsplit("/", 1)[0])

    def with_name(self, name: str) -> Url:
        return self.parent / name

    def exists(self) -> bool:
        self.fs.invalidate_cache(self.path)  # workers write beside us: listings cached here go stale
        return self.fs.exists(self.path)

    def is_dir(self) -> bool:
        self.fs.invalidate_cache(self.path)
        return self.fs.isdir(self.path)

    def is_file(self) -> bool:
        return self.fs.isfile(self.path)

    def iterdir(self):
        self.fs.invalidate_cache(self.path)
        try:
            names = self.fs.ls(self.path, detail=False)
        except FileNotFoundError:
            return
        for name in names:
            if name.rstrip("/") != self.path:
                yield Url(self.fs, name)

    @property
    def has_dirs(self) -> bool:
        """Whether folders exist apart from their files (not on an object store: a prefix)."""
        return not _OBJECT_STORES & set(_protocols(self.fs))

    def mkdir(self, parents: bool = False, exist_ok: bool = False) -> None:
        if self.has_dirs:
            self.fs.makedirs(self.path, exist_ok=True)

    def rmdir(self) -> None:
        if next(self.iterdir(), None) is not None:
            raise OSError(f"{self}: not empty")
        if self.has_dirs:
            self.fs.rmdir(self.path)

    def read_text(self, encoding: str = "utf-8") -> str:
        return self.fs.cat_file(self.path).decode(encoding)

    def read_bytes(self) -> bytes:
        return self.fs.cat_file(self.path)

    def unlink(self) -> None:
        self.fs.rm_file(self.path)

    def remove_tree(self) -> None:
        if self.exists():
            self.fs.rm(self.path, recursive=True)


def _protocols(fs) -> tuple[str, ...]:
    return (fs.protocol,) if isinstance(fs.protocol, str) else tuple(fs.protocol)


def put(path: Path | Url, data: bytes) -> None:
    """Write `data` to `path` durably: an object store's put, or a local write and fsync (the caller
    renames it into place, or the client does, after checking its digest)."""
    if isinstance(path, Url):
        path.fs.pipe_file(path.path, data)
        return
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def digest(path: Path | Url) -> str:
    """The md5 of a file's bytes: S3's ETag of a single put or copy (no download), else read here."""
    if isinstance(path, Url):
        etag = str(path.fs.info(path.path).get("ETag", "")).strip('"')
        if len(etag) == 32 and "-" not in etag:
            return etag
    data = path.read_bytes()
    return hashlib.md5(data, usedforsecurity=False).hexdigest()


def publish(staged: Path | Url, final: Path | Url) -> None:
    """Make a staged file visible under its final name, atomically: a rename on a filesystem
    (same directory tree, so the same filesystem), a server-side copy on an object store (the
    staged object is deleted with `discard` afterwards)."""
    if not isinstance(staged, Url):
        os.replace(staged, final)
    elif _is_s3(staged.fs):  # one CopyObject request (s3fs's copy asks for the size first)
        bucket, key, _ = staged.fs.split_path(staged.path)
        to_bucket, to_key, _ = staged.fs.split_path(final.path)
        staged.fs.call_s3(
            "copy_object", Bucket=to_bucket, Key=to_key, CopySource={"Bucket": bucket, "Key": key}
        )
        staged.fs.invalidate_cache(final.path)
    else:
        staged.fs.copy(staged.path, final.path)


def discard(paths: list[Url]) -> None:
    """Delete these objects (those a commit published); on S3 in one request, without listing."""
    fs = paths[0].fs
    if _is_s3(fs):
        bucket = fs.split_path(paths[0].path)[0]
        keys = [{"Key": fs.split_path(p.path)[1]} for p in paths]
        fs.call_s3("delete_objects", Bucket=bucket, Delete={"Objects": keys, "Quiet": True})
        fs.invalidate_cache()
    else:
        fs.rm([p.path for p in paths])


def _is_s3(fs) -> bool:
    return bool({"s3", "s3a"} & set(_protocols(fs))) and hasattr(fs, "call_s3")


def move(source: Path | Url, target: Path | Url) -> None:
    if isinstance(source, Url):
        source.fs.mv(source.path, target.path)
    else:
        os.replace(source, target)


def remove_tree(path: Path | Url) -> None:
    if isinstance(path, Url):
        path.remove_tree()
        return
    import shutil

    shutil.rmtree(path, ignore_errors=True)


@contextmanager
def opened(path: Path | Url):
    """What pyarrow reads from: the local path, or an fsspec file open for range reads (a footer
    costs a few kilobytes, not the object)."""
    if isinstance(path, Url):
        with path.fs.open(path.path, "rb") as f:
            yield f
    else:
        yield path


class Lease:
    """The lock of a sweep on an object store (docs/dask.md): DIR/.passwmr.lock, created only if
    absent and renewed every lease/3 seconds by a thread; a lock not renewed for `lease` seconds is
    taken over with a put conditional on its ETag, so of two runs taking it over one wins."""

    def __init__(self, root: Url, lease: float | None = None):
        self.root, self.path = root, root / ".passwmr.lock"
        self.lease = float(os.environ.get("PASSWMR_LOCK_LEASE", LEASE)) if lease is None else lease
        self.etag: str | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.lost: str | None = None

    def acquire(self) -> Lease:
        fs, body = self.path.fs, self._body()
        try:
            out = fs.pipe_file(self.path.path, body, mode="create")
        except OSError as exc:
            if not _exists_already(exc):  # no such bucket, no credentials, ...
                raise InvalidInputError(f"{self.root}: cannot write there ({_line(exc)})") from None
            out = self._take_over(body)  # a dead holder's lock is taken over
        self.etag = _etag(out, self.path)
        self._thread = threading.Thread(target=self._renew, name="passwmr-lease", daemon=True)
        self._thread.start()
        return self

    def _take_over(self, body: bytes) -> dict:
        fs = self.path.fs
        info = fs.info(self.path.path, refresh=True)
        holder = self.path.read_text().strip() or "a run starting up"
        age = time.time() - _modified(info)
        if age < self.lease:
            raise SweepLockedError(
                f"{self.root}: another run is writing this sweep ({holder}; renewed {age:.0f} s ago); wait"
                f" for it to end or stop it, then run again (a run that died is taken over"
                f" {self.lease:.0f} s after its last renewal; the lock is {self.path})"
            )
        try:
            return fs.pipe_file(self.path.path, body, IfMatch=info["ETag"])
        except OSError:
            raise SweepLockedError(
                f"{self.root}: another run took this sweep's lock over just now; wait for it to end"
            ) from None

    def _renew(self) -> None:
        while not self._stop.wait(self.lease / 3):
            try:
                out = self.path.fs.pipe_file(self.path.path, self._body(), IfMatch=self.etag)
                self.etag = _etag(out, self.path)
            except OSError as exc:
                self.lost = f"the lock {self.path} was taken over or could not be renewed ({_line(exc)})"
                return

    def check(self) -> None:
        """Refuse to go on writing once the lock is lost (another run holds it now)."""
        if self.lost:
            raise PasswmrError(f"{self.root}: {self.lost}; stopped writing; run the same command again")

    def release(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None
        if not self.lost:
            try:
                if _etag(self.path.fs.info(self.path.path, refresh=True), self.path) == self.etag:
                    self.path.fs.rm_file(self.path.path)
            except OSError:
                pass

    def _body(self) -> bytes:
        now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        return f"pid {os.getpid()} on host {socket.gethostname()}, renewed {now}\n".encode()

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def _exists_already(exc: OSError) -> bool:
    """Whether a create-only put failed because the object exists (s3fs: 412 as EINVAL)."""
    return isinstance(exc, FileExistsError) or exc.errno == errno.EINVAL or "412" in str(exc)


def _etag(out, path: Url) -> str:
    etag = (out or {}).get("ETag") if isinstance(out, dict) else None
    if not etag:
        etag = path.fs.info(path.path, refresh=True).get("ETag")
    return str(etag)


def _modified(info: dict) -> float:
    when = info.get("LastModified") or info.get("mtime") or info.get("last_modified")
    if isinstance(when, _dt.datetime):
        return when.timestamp()
    return float(when) if when is not None else 0.0


def _line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
