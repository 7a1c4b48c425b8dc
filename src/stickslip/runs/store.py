"""The run store: one manifest ``run.json`` per experiment folder, and a lock per output folder.

The manifest says what ran (command line, every robot parameter, every option after parsing, the seed, the
package version), when (ISO 8601 start and end, UTC), how it ended (``status``: ``running``, ``complete`` or
``failed``, with the error) and which files it wrote, with their sizes and SHA-256 checksums. It is written
atomically when the experiment starts (status ``running``) and again as the very last file when it ends, so a
folder whose manifest does not say ``complete``, or whose files do not match it, is incomplete.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import hashlib
import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stickslip.common.atomic import remove_temporaries, write_json
from stickslip.common.validation import ParameterError

__all__ = [
    "LOCK_NAME",
    "MANIFEST",
    "FolderLock",
    "FolderLockedError",
    "ManifestError",
    "RunRecord",
    "check_folder",
    "clear_run",
    "file_entry",
    "folder_state",
    "read_manifest",
    "sha256_file",
    "verify",
]

MANIFEST = "run.json"
"""Name of the manifest in every experiment folder."""
LOCK_NAME = ".stickslip.lock"
"""Lock file in an output folder (held with ``flock`` while a run writes; the kernel drops it if we die)."""
FORMAT = "stickslip-run/1"


class ManifestError(ValueError):
    """A manifest that cannot be read (not JSON, or not a stickslip manifest)."""


class FolderLockedError(ParameterError):
    """Another process holds the output folder's lock."""


def now_iso() -> str:
    """The current UTC time, ISO 8601 with seconds."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's contents."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_entry(folder: Path, path: Path) -> dict[str, Any]:
    """Manifest entry of ``path`` (relative to ``folder``): name, size [bytes], sha256."""
    return {"path": str(path.relative_to(folder)), "size": path.stat().st_size, "sha256": sha256_file(path)}


def read_manifest(folder: str | Path) -> dict[str, Any] | None:
    """The manifest of ``folder``, or None when there is none; :class:`ManifestError` when it is unreadable."""
    path = Path(folder) / MANIFEST
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as err:
        raise ManifestError(f"{path}: cannot be read ({err})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ManifestError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT or "status" not in data:
        raise ManifestError(f"{path}: not a stickslip run manifest")
    return data


def verify(folder: str | Path, manifest: dict[str, Any]) -> list[str]:
    """Problems with the files a manifest lists (missing, wrong size, wrong checksum); empty when all match."""
    folder = Path(folder)
    problems = []
    for entry in manifest.get("files", []):
        p = folder / entry["path"]
        if not p.is_file():
            problems.append(f"{entry['path']} is missing")
        elif p.stat().st_size != entry["size"]:
            problems.append(f"{entry['path']} has {p.stat().st_size} bytes, not {entry['size']}")
        elif sha256_file(p) != entry["sha256"]:
            problems.append(f"{entry['path']} does not match its checksum")
    return problems


@dataclass(frozen=True)
class FolderState:
    """What a folder holds: ``state`` is ``empty`` (no manifest), ``complete`` or ``incomplete`` (with why)."""

    state: str
    reason: str = ""
    manifest: dict[str, Any] | None = None


def folder_state(folder: str | Path) -> FolderState:
    """Whether ``folder`` holds a complete experiment (manifest complete and every file matching it)."""
    try:
        m = read_manifest(folder)
    except ManifestError as err:
        return FolderState("incomplete", str(err))
    if m is None:
        return FolderState("empty")
    if m["status"] != "complete":
        why = f"status {m['status']}" + (f": {m['error'].strip().splitlines()[-1]}" if m.get("error") else "")
        return FolderState("incomplete", why, m)
    problems = verify(folder, m)
    if problems:
        return FolderState("incomplete", "; ".join(problems), m)
    return FolderState("complete", "", m)


def clear_run(folder: str | Path, keep_files: bool = False) -> None:
    """Delete an earlier run from ``folder``: the files its manifest lists (unless ``keep_files``: a resumable
    experiment continues from them), the manifest, temporaries."""
    folder = Path(folder)
    with contextlib.suppress(ManifestError):
        m = None if keep_files else read_manifest(folder)
        for entry in (m or {}).get("files", []):
            with contextlib.suppress(OSError):
                (folder / entry["path"]).unlink()
    with contextlib.suppress(FileNotFoundError):
        (folder / MANIFEST).unlink()
    remove_temporaries(folder)


def check_folder(path: str | Path, create: bool = True) -> None:
    """Raise :class:`ParameterError` (one line) unless ``path`` is, or can be created as, a writable folder;
    then create it (``create=False``: only the checks that need no new folder). An empty or blank name is
    refused (``Path("")`` would be the current folder)."""
    if not str(path).strip():
        raise ParameterError(f"--out {str(path)!r}: an empty name; allowed: a folder path (new or existing)")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"--out {path}: exists and is not a folder; allowed: a folder (new or existing)")
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ParameterError(f"--out {path}: {probe} is not a folder; allowed: a writable folder")
    resolved = probe.resolve()
    if resolved.parts[:2] in (("/", "proc"), ("/", "sys")):
        raise ParameterError(f"--out {path}: {resolved} is a kernel pseudo-filesystem; allowed: a writable folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ParameterError(f"--out {path}: {probe} is not writable; allowed: a writable folder")
    if not create:
        return
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ParameterError(
            f"--out {path}: cannot create the folder ({err.strerror}); allowed: a writable folder"
        ) from None


try:  # POSIX
    import fcntl
except ImportError:  # Windows: msvcrt's byte-range lock; elsewhere none (see FolderLock)
    fcntl = None  # type: ignore[assignment]
try:
    import msvcrt
except ImportError:
    msvcrt = None  # type: ignore[assignment]


def _lock(fd: int) -> None:
    """Take the exclusive lock on ``fd`` without waiting (OSError if another process holds it)."""
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    elif msvcrt is not None:
        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)  # type: ignore[attr-defined, unused-ignore]  # Windows only


def _unlock(fd: int) -> None:
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_UN)
    elif msvcrt is not None:
        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)  # type: ignore[attr-defined, unused-ignore]  # Windows only


def _read_holder(fd: int) -> str:
    try:
        os.lseek(fd, 1, os.SEEK_SET)
        return os.read(fd, 64).decode(errors="replace").strip() or "?"
    except OSError:
        return "?"


class FolderLock:
    """An exclusive lock on ``<folder>/.stickslip.lock``, held until :meth:`release` or process exit: ``flock``
    on POSIX, ``msvcrt.locking`` on Windows (a platform with neither runs unlocked)."""

    def __init__(self, folder: str | Path) -> None:
        self.path = Path(folder) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock or raise :class:`FolderLockedError` naming the holder; OSError becomes ParameterError."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise ParameterError(f"--out {self.path.parent}: cannot write there ({err.strerror})") from None
        try:
            _lock(fd)
        except OSError as err:
            holder = _read_holder(fd)
            os.close(fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FolderLockedError(
                    f"--out {self.path.parent} is in use by another stickslip run (pid {holder}); "
                    "wait for it to finish or choose another folder"
                ) from None
            raise ParameterError(f"--out {self.path.parent}: cannot lock ({err.strerror})") from None
        with contextlib.suppress(OSError):  # the holder's pid, for the message of a second run (Windows: after
            os.ftruncate(fd, 1)  # the locked first byte)
            os.lseek(fd, 1, os.SEEK_SET)
            os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        """Drop the lock (the file stays: removing it would race with a process waiting on it)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                _unlock(self._fd)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


class RunRecord:
    """The manifest of one experiment run in ``folder``: :meth:`start`, then :meth:`complete` or :meth:`fail`.

    ``config`` is what makes two runs the same run (experiment, parameters, options, quick, phase mismatch);
    ``--resume`` keeps a complete folder only when its config equals the new one.
    """

    def __init__(self, folder: str | Path, experiment: str, config: dict[str, Any], command: list[str]) -> None:
        from stickslip.common.version import __version__

        self.folder = Path(folder)
        self.data: dict[str, Any] = {
            "format": FORMAT,
            "experiment": experiment,
            "status": "running",
            "command": command,
            "config": config,
            "seed": config.get("options", {}).get("seed"),
            "version": __version__,
            "pid": os.getpid(),
            "started": now_iso(),
            "ended": None,
            "files": [],
            "warnings": [],
            "error": None,
        }

    def start(self) -> None:
        """Write the manifest with status ``running`` (the folder is incomplete from now on)."""
        write_json(self.folder / MANIFEST, self.data)

    def _finish(self, status: str, files: Iterable[Path], error: str | None, warnings: list[str]) -> None:
        seen: dict[Path, None] = {}
        for p in files:
            p = Path(p)
            if p.name != MANIFEST and p.is_file() and p.resolve().is_relative_to(self.folder.resolve()):
                seen[p] = None
        self.data.update(
            status=status,
            ended=now_iso(),
            error=error,
            warnings=list(dict.fromkeys(warnings)),
            files=[file_entry(self.folder, p) for p in seen],
        )
        write_json(self.folder / MANIFEST, self.data)  # last

    def complete(self, files: Iterable[Path], warnings: list[str] | None = None) -> None:
        """Record the files (sizes and checksums) and status ``complete``, as the last write."""
        self._finish("complete", files, None, warnings or [])

    def fail(self, error: str, files: Iterable[Path] = (), warnings: list[str] | None = None) -> None:
        """Record status ``failed`` with ``error`` (a traceback or a one-line reason)."""
        self._finish("failed", files, error, warnings or [])


def config_difference(old: dict[str, Any], new: dict[str, Any], prefix: str = "") -> str | None:
    """The first key whose value differs between two configs, as ``"name: old -> new"``; None if equal."""
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            diff = config_difference(a, b, f"{prefix}{key}.")
            if diff:
                return diff
        elif a != b:
            return f"{prefix}{key}: {a!r} -> {b!r}"
    return None


@contextlib.contextmanager
def locked(folder: str | Path) -> Iterator[FolderLock]:
    """``with locked(folder):`` hold the folder's lock."""
    lock = FolderLock(folder).acquire()
    try:
        yield lock
    finally:
        lock.release()
