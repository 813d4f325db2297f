"""The runtime's one input: baked/<scene>/manifest.json and the files it names.

Everything is checked before anything is uploaded: the schema version, every step's data
against its record in runtime/contract.py, that every file the manifest names exists and has
the recorded sha256. Any failure is a BakedSetError whose message
is one line naming the file and ending with what to do.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import stat
from pathlib import Path
from typing import TypeVar

from .contract import FIX, RECORD_OF_STEP, SCHEMA_VERSION, BakedSetError, decode, record_for

MAX_MANIFEST_BYTES = 64 << 20  # the cabin's is 40 KB; more is not a manifest the bake wrote

__all__ = ["FIX", "SCHEMA_VERSION", "BakedSet", "BakedSetError", "sha256_file"]
R = TypeVar("R")


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes (the bake writes the manifest with this same function)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _open_pinned(given: Path) -> tuple[Path, int]:
    """(the resolved build, its manifest open and share-locked), retried when a publish
    removed the build between resolving the link and locking (its manifest is then unlinked)."""
    for _ in range(3):
        root = given.resolve()
        path = root / "manifest.json"
        if path.is_symlink() or (path.exists() and not path.resolve().is_relative_to(root)):
            raise BakedSetError(path, "manifest is a link (a baked set holds only plain files)")
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
        except FileNotFoundError:
            if given.resolve() != root:
                continue  # switched to a new build meanwhile
            raise BakedSetError(given / "manifest.json", "manifest not found") from None
        except OSError as exc:
            raise BakedSetError(path, f"manifest cannot be read ({exc.strerror})") from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise BakedSetError(given / "manifest.json", "manifest not found")
        fcntl.flock(fd, fcntl.LOCK_SH)
        if os.fstat(fd).st_nlink:
            return root, fd
        os.close(fd)  # removed by a publish while this waited for the lock
    raise BakedSetError(given / "manifest.json", "the set kept changing while it was opened")


class BakedSet:
    """A validated baked/<scene>/ folder, pinned to the build it opened.

    `root` is resolved once: baked/<scene> is a symlink that a later bake switches to a new
    build, and every file of this set must come from the one build that was verified. A shared
    flock on that build's manifest, held for the set's whole life, tells the bake to keep the
    build (bake/publish.py). Every path the set hands out is resolved and must lie inside the
    resolved root, symlinks included: the manifest itself, each file it names, and each file a
    glTF of the set refers to (`listed`).
    """

    def __init__(self, root: Path | str, verify: bool = True) -> None:
        self._manifest_fd: int | None = None
        given = Path(root)
        if not given.is_dir():
            raise BakedSetError(given, "baked scene folder not found")
        self.root, self._manifest_fd = _open_pinned(given)
        manifest_path = self.root / "manifest.json"
        with os.fdopen(os.dup(self._manifest_fd), "rb") as fh:
            text = fh.read(MAX_MANIFEST_BYTES + 1)
        if len(text) > MAX_MANIFEST_BYTES:
            raise BakedSetError(manifest_path, f"manifest is over {MAX_MANIFEST_BYTES} bytes")
        try:
            manifest = json.loads(text)
        except RecursionError:
            problem = "manifest is not valid JSON (nested too deeply)"
            raise BakedSetError(manifest_path, problem) from None
        except (UnicodeDecodeError, ValueError) as exc:
            raise BakedSetError(manifest_path, f"manifest is not valid JSON ({exc})") from None
        if not isinstance(manifest, dict):
            raise BakedSetError(manifest_path, "manifest is not a JSON object")
        version = manifest.get("schema_version")
        if version != SCHEMA_VERSION:
            raise BakedSetError(
                manifest_path, f"schema version {version!r}, this viewer reads {SCHEMA_VERSION}"
            )
        files = manifest.get("files")
        steps = manifest.get("steps")
        if not isinstance(files, dict) or not isinstance(steps, dict):
            raise BakedSetError(manifest_path, "manifest lacks its 'files' or 'steps' table")
        for name, entry in steps.items():
            step_files = entry.get("files", []) if isinstance(entry, dict) else None
            if not isinstance(step_files, list) or not all(f in files for f in step_files):
                problem = f"steps.{name}: not an object whose 'files' are files of the manifest"
                raise BakedSetError(manifest_path, problem)
        self.manifest = manifest
        self._listed = {self._resolve(rel) for rel in files}
        self._records = {}
        for name in steps:
            if name in RECORD_OF_STEP:
                self._records[name] = self._decode(name)
        if verify:
            self.verify()

    def close(self) -> None:
        """Release the build (the bake may then remove it once it is no longer published)."""
        if self._manifest_fd is not None:
            os.close(self._manifest_fd)
            self._manifest_fd = None

    def __del__(self) -> None:
        try:
            self.close()
        except OSError:  # at interpreter exit the descriptor may already be closed
            pass

    def listed(self, path: Path) -> Path:
        """`path` resolved, if it is a file the manifest names (and so one verify() hashed)."""
        resolved = Path(path).resolve()
        if not resolved.is_relative_to(self.root):
            raise BakedSetError(path, "file lies outside the baked set")
        if resolved not in self._listed:
            raise BakedSetError(resolved, "file is not in the manifest")
        return resolved

    def verify(self) -> None:
        for rel, digest in sorted(self.manifest["files"].items()):
            path = self._resolve(rel)
            if not isinstance(digest, str):
                raise BakedSetError(path, "the manifest's sha256 for this file is not a string")
            try:
                if not path.is_file():
                    raise BakedSetError(path, "file named by the manifest is missing")
                matches = sha256_file(path) == digest
            except OSError as exc:
                raise BakedSetError(path, f"file cannot be read ({exc.strerror})") from None
            if not matches:
                raise BakedSetError(path, "file does not match its sha256 in the manifest")

    def _resolve(self, rel: str) -> Path:
        if not isinstance(rel, str) or not rel or "\0" in rel:
            raise BakedSetError(self.root / "manifest.json", f"bad file path {rel!r}")
        path = (self.root / rel).resolve()
        if not path.is_relative_to(self.root):
            raise BakedSetError(self.root / "manifest.json", f"file path {rel!r} leaves the set")
        return path

    @property
    def name(self) -> str:
        return str(self.manifest.get("scene", self.root.name))

    def has(self, rel: str) -> bool:
        return rel in self.manifest["files"]

    def path(self, rel: str) -> Path:
        """Path of a baked file; it must be one the manifest names."""
        if rel not in self.manifest["files"]:
            raise BakedSetError(self.root / rel, "file is not in the manifest")
        return self._resolve(rel)

    def has_step(self, name: str) -> bool:
        return name in self.manifest["steps"]

    def step(self, name: str) -> dict:
        """The raw JSON a bake step recorded (for tools and tests; the runtime uses `read`)."""
        self._step_entry(name)
        return self.manifest["steps"][name]["data"]

    def read(self, record: type[R]) -> R:
        """A step's data as its runtime/contract.py record (checked when the set was opened)."""
        name = record.STEP
        if name not in self._records:
            self._records[name] = self._decode(name)
        found = self._records[name]
        if not isinstance(found, record):
            where = self.root / "manifest.json"
            raise BakedSetError(where, f"steps.{name}.data: {getattr(found, 'reason', 'empty')}")
        return found

    def has_data(self, record: type) -> bool:
        """Whether the set holds `record`'s step with data (not its "nothing to bake" record)."""
        return self.has_step(record.STEP) and isinstance(self.read_any(record.STEP), record)

    def read_any(self, name: str):
        """The decoded data of step `name`, whichever of its records it is."""
        if name not in self._records:
            self._records[name] = self._decode(name)
        return self._records[name]

    def _step_entry(self, name: str) -> dict:
        where = self.root / "manifest.json"
        entry = self.manifest["steps"].get(name)
        if not isinstance(entry, dict):
            raise BakedSetError(where, f"steps.{name}: missing (no '{name}' step in the manifest)")
        if "data" not in entry:
            raise BakedSetError(where, f"steps.{name}.data: missing")
        return entry

    def _decode(self, name: str):
        data = self._step_entry(name)["data"]
        record = record_for(name, data)
        return decode(record, data, self.root / "manifest.json", f"steps.{name}.data")
