"""Fuzzing runtime.bakeset.BakedSet: whatever manifest.json holds (bytes, JSON of any shape,
manifest-shaped JSON with hostile file names and digests), reading it either works or raises
BakedSetError, one line ending in `make bake`; never another exception, never a hang."""

from __future__ import annotations

import hashlib
import json

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from seacabin.runtime.bakeset import FIX, SCHEMA_VERSION, BakedSet, BakedSetError

from .budget import FUZZ

PAYLOAD = b"geometry bytes"
DIGEST = hashlib.sha256(PAYLOAD).hexdigest()

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=12),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=16,
)
file_names = st.sampled_from(
    [
        "a.bin",
        "missing.bin",
        "../escape",
        "/etc/hostname",
        "sub/../a.bin",
        "a\x00b",
        "x" * 300,
        "",
        ".",
    ]
) | st.text(max_size=24)
digests = st.sampled_from([DIGEST, "0" * 64, DIGEST.upper()]) | json_values
step_names = st.sampled_from(["markers", "scene", "ocean"]) | st.text(max_size=8)
manifests = st.fixed_dictionaries(
    {
        "schema_version": st.just(SCHEMA_VERSION) | json_values,
        "files": st.dictionaries(file_names, digests, max_size=4) | json_values,
        "steps": st.dictionaries(step_names, json_values, max_size=3) | json_values,
    },
    optional={"scene": json_values},
)


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "a.bin").write_bytes(PAYLOAD)
    (tmp_path / "sub").mkdir()
    return tmp_path


def _read_everything(folder, names) -> None:
    """Open the set and touch every accessor the runtime uses; only BakedSetError may escape."""
    try:
        baked = BakedSet(folder)
        _ = baked.name
        for name in names:
            baked.has(name)
            baked.has_step(name)
            for call in (baked.path, baked.step):
                try:
                    call(name)
                except BakedSetError:
                    pass
    except BakedSetError as exc:
        message = str(exc)
        assert "\n" not in message and message.endswith(FIX), message


@FUZZ
@given(raw=st.binary(max_size=1024))
@example(raw=b"[" * 100_000)  # nesting deeper than json's recursion limit
def test_manifest_bytes(folder, raw):
    (folder / "manifest.json").write_bytes(raw)
    _read_everything(folder, ["a.bin", "markers"])


@FUZZ
@given(manifest=manifests)
def test_manifest_json(folder, manifest):
    (folder / "manifest.json").write_text(json.dumps(manifest))
    files = manifest["files"] if isinstance(manifest["files"], dict) else {}
    steps = manifest["steps"] if isinstance(manifest["steps"], dict) else {}
    _read_everything(folder, [*files, *steps, "markers"])


@FUZZ
@given(data=st.data())
def test_manifest_mutated(folder, data):
    """Small edits to a valid manifest's text: truncation, a flipped byte, an inserted one."""
    good = json.dumps(
        {
            "schema_version": SCHEMA_VERSION,
            "files": {"a.bin": DIGEST},
            "steps": {"markers": {"data": {}}},
        }
    ).encode()
    cut = data.draw(st.integers(0, len(good)))
    edit = data.draw(st.sampled_from(["truncate", "flip", "insert"]))
    byte = data.draw(st.integers(0, 255))
    raw = bytearray(good)
    if edit == "truncate":
        raw = raw[:cut]
    elif edit == "flip" and cut < len(raw):
        raw[cut] ^= byte or 1
    else:
        raw.insert(cut, byte)
    (folder / "manifest.json").write_bytes(bytes(raw))
    _read_everything(folder, ["a.bin", "markers"])
