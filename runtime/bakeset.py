"""The runtime's one input: baked/<scene>/manifest.json and the files it names.

Everything is checked before anything is uploaded: the schema version, every step's data
against its record in runtime/contract.py, that every file the manifest names exists and has
the recorded sha256. Any failure is a BakedSetError whose message
is one line naming the file and ending with what to do.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TypeVar

from .contract import FIX, RECORD_OF_STEP, SCHEMA_VERSION, BakedSetError, decode

__all__ = ["FIX", "SCHEMA_VERSION", "BakedSet", "BakedSetError", "sha256_file"]
R = TypeVar("R")


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes (the bake writes the manifest with this same function)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class BakedSet:
    """A validated baked/<scene>/ folder."""

    def __init__(self, root: Path | str, verify: bool = True) -> None:
        self.root = Path(root)
        manifest_path = self.root / "manifest.json"
        if not self.root.is_dir():
            raise BakedSetError(self.root, "baked scene folder not found")
        if not manifest_path.is_file():
            raise BakedSetError(manifest_path, "manifest not found")
        try:
            manifest = json.loads(manifest_path.read_text())
        except RecursionError:
            problem = "manifest is not valid JSON (nested too deeply)"
            raise BakedSetError(manifest_path, problem) from None
        except (OSError, UnicodeDecodeError, ValueError) as exc:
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
        self.manifest = manifest
        self._records = {}
        for name, record in RECORD_OF_STEP.items():
            if name in steps:
                self._records[record] = self._decode(record)
        if verify:
            self.verify()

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
        if not str(path).startswith(str(self.root.resolve())):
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
        if record not in self._records:
            self._records[record] = self._decode(record)
        return self._records[record]

    def _step_entry(self, name: str) -> dict:
        where = self.root / "manifest.json"
        entry = self.manifest["steps"].get(name)
        if not isinstance(entry, dict):
            raise BakedSetError(where, f"steps.{name}: missing (no '{name}' step in the manifest)")
        if "data" not in entry:
            raise BakedSetError(where, f"steps.{name}.data: missing")
        return entry

    def _decode(self, record: type[R]) -> R:
        data = self._step_entry(record.STEP)["data"]
        return decode(record, data, self.root / "manifest.json", f"steps.{record.STEP}.data")
