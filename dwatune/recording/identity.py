"""A recording's identity: its files, their sizes and sha256, hashed once when first asked.

A run's manifest names what it read by these digests, and a cache of what was computed from a
recording (its costmap sequence) is keyed by them; both ask the same :class:`RecordingFiles`,
so a recording is hashed at most once however many runs use it.
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True, slots=True)
class FileDigest:
    """One file of a recording."""

    path: str
    bytes: int
    sha256: str

    def as_dict(self) -> dict[str, str | int]:
        """JSON-ready, as the manifest lists it."""
        return {"path": self.path, "bytes": self.bytes, "sha256": self.sha256}


def sha256_file(path: Path) -> str:
    """The sha256 of ``path``'s bytes, read a MiB at a time."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class RecordingFiles:
    """The files of a recording (a ROS 2 folder lists its files) with their sizes and sha256.

    Nothing is read until :attr:`files` or :attr:`key` is first asked; then each file is hashed
    once and the answer kept.
    """

    __slots__ = ("_files", "_lock", "paths")

    def __init__(self, paths: Sequence[Path]) -> None:
        self.paths = tuple(paths)
        self._files: tuple[FileDigest, ...] | None = None
        self._lock = threading.Lock()

    @property
    def files(self) -> tuple[FileDigest, ...]:
        """Every file, in path order within each given path."""
        with self._lock:
            if self._files is None:
                self._files = tuple(_digests(self.paths))
            return self._files

    @property
    def key(self) -> str:
        """One sha256 over every file's digest and size: equal keys, equal recordings."""
        digest = hashlib.sha256()
        for f in self.files:
            digest.update(f"{f.sha256} {f.bytes}\n".encode())
        return digest.hexdigest()

    def __reduce__(self) -> tuple[object, ...]:
        # A lock does not pickle; the digests travel with the paths.
        return (_restore, (self.paths, self._files))

    def __repr__(self) -> str:
        return f"RecordingFiles({[str(p) for p in self.paths]})"


def _restore(paths: tuple[Path, ...], files: tuple[FileDigest, ...] | None) -> RecordingFiles:
    out = RecordingFiles(paths)
    out._files = files
    return out


def _digests(paths: Sequence[Path]) -> list[FileDigest]:
    out: list[FileDigest] = []
    for path in paths:
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        out.extend(FileDigest(str(f), f.stat().st_size, sha256_file(f)) for f in files)
    return out
