"""A step's cached result, baked/.cache/<scene>/<step>/<key>/, checked as strictly as a baked set.

step.json records the key, every file with its sha256, the step's data, and a sha256 over all
three. An entry is used only when step.json has exactly that shape, its key is the one asked
for, every file name stays inside the entry (relative, no `..`, no link leaving it), every file
has its recorded sha256, and the digest matches: anything else is a miss, logged once, and the
step reruns (its new result replaces the entry).
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
from pathlib import Path, PurePosixPath

from seacabin.runtime.bakeset import sha256_file

log = logging.getLogger(__name__)

RECORD = "step.json"
_SHA256 = re.compile(r"[0-9a-f]{64}")
_FIELDS = {"key", "files", "data", "digest"}


def _digest(key: str, files: dict[str, str], data: dict) -> str:
    text = json.dumps({"key": key, "files": files, "data": data}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def write_record(entry: Path, key: str, files: dict[str, str], data: dict) -> None:
    """Write step.json into a finished entry (before it is moved into place)."""
    record = {"key": key, "files": files, "data": data, "digest": _digest(key, files, data)}
    (entry / RECORD).write_text(json.dumps(record))


def _name_problem(entry: Path, rel: object) -> str | None:
    if not isinstance(rel, str) or not rel or "\0" in rel or "\\" in rel:
        return f"bad file name {rel!r}"
    parts = PurePosixPath(rel).parts
    if rel.startswith("/") or ".." in parts or "." in parts or rel == RECORD:
        return f"file name {rel!r} leaves the entry"
    path = entry / rel
    if not path.resolve().is_relative_to(entry.resolve()) or path.is_symlink():
        return f"file {rel!r} is a link"
    return None


def _problem(entry: Path, meta: object, key: str) -> str | None:
    """Why the entry cannot be used, or None."""
    if not isinstance(meta, dict) or set(meta) != _FIELDS:
        return "step.json does not have the keys key, files, data, digest"
    files, data = meta["files"], meta["data"]
    if not isinstance(files, dict) or not isinstance(data, dict):
        return "step.json files or data is not a JSON object"
    if meta["key"] != key:
        return "step.json is for another key"
    for rel, digest in files.items():
        problem = _name_problem(entry, rel)
        if problem:
            return problem
        if not isinstance(digest, str) or not _SHA256.fullmatch(digest):
            return f"file {rel!r} has no sha256"
    if meta["digest"] != _digest(key, files, data):
        return "step.json's data or file list was changed after the step ran"
    for rel, digest in files.items():
        path = entry / rel
        if not path.is_file() or sha256_file(path) != digest:
            return f"file {rel!r} was changed or removed after the step ran"
    return None


def load_entry(entry: Path, step: str, key: str) -> tuple[dict[str, str], dict] | None:
    """(files, data) of a valid cached result, or None (a miss) when there is none or it is bad."""
    record = entry / RECORD
    if not record.is_file():
        return None
    try:
        meta = json.loads(record.read_text())
    except (OSError, ValueError, RecursionError) as exc:
        problem = f"step.json is not readable JSON ({type(exc).__name__})"
    else:
        problem = _problem(entry, meta, key)
    if problem:
        log.warning("%s: cached %s result not used (%s); rerunning the step", entry, step, problem)
        return None
    return meta["files"], meta["data"]
