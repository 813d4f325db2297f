"""Cache entries are checked as strictly as baked sets: a poisoned or malformed step.json, a
file name leaving the entry, or a link, is a miss logged once, and the step reruns.

The steps are the cheap ones (tests/bake/cheap_steps/): what is tested is the runner's cache.
"""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

import pytest

from seacabin.runtime.bakeset import BakedSet
from tests.bake.cheap_bake import cheap_bake

BLEND = b"the source scene"


@pytest.fixture
def baked(tmp_path) -> tuple[Path, Path]:
    blend = tmp_path / "src" / "cabin.blend"
    blend.parent.mkdir()
    blend.write_bytes(BLEND)
    root = tmp_path / "out" / "baked"
    cheap_bake(blend, root)
    return blend, root


def _entry(root: Path) -> Path:
    (record,) = (root / ".cache" / "cabin" / "copy_blend").glob("*/step.json")
    return record.parent


def _edit_record(entry: Path, edit) -> None:
    record = entry / "step.json"
    meta = json.loads(record.read_text())
    meta = edit(meta)
    record.write_text(json.dumps(meta))


def _digest(meta: dict) -> str:
    """The digest as an attacker who knows the format recomputes it."""
    text = json.dumps({k: meta[k] for k in ("key", "files", "data")}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _rebake_expecting_one_miss(blend, root, caplog) -> None:
    with caplog.at_level(logging.WARNING, logger="seacabin.bake.step_cache"):
        report = cheap_bake(blend, root)
    misses = [r for r in caplog.records if "cached copy_blend result not used" in r.getMessage()]
    assert len(misses) == 1, [r.getMessage() for r in caplog.records]
    ran = {r.name: r.cached for r in report.results}
    assert ran["copy_blend"] is False  # reran
    published = BakedSet(root / "cabin")
    assert published.step("copy_blend")["bytes"] == len(BLEND)
    assert published.path("blend/copy.bin").read_bytes() == BLEND
    # The rerun replaced the entry: the next bake uses it.
    assert all(r.cached for r in cheap_bake(blend, root).results)


def test_poisoned_data_is_a_miss(baked, caplog):
    blend, root = baked

    def poison(meta):
        meta["data"]["bytes"] *= 100
        return meta

    _edit_record(_entry(root), poison)
    _rebake_expecting_one_miss(blend, root, caplog)
    assert "changed after the step ran" in caplog.text


@pytest.mark.parametrize("depth", [2, 3])
def test_a_file_name_leaving_the_entry_is_a_miss_and_nothing_is_written_outside(
    baked, caplog, tmp_path, depth
):
    # The publish copies entry/<name> to <build>/<name>; the build folder is two levels
    # shallower than the entry, so the copy would land outside --out (still under tmp_path).
    blend, root = baked
    entry = _entry(root)
    rel = "../" * depth + "x/evil.txt"
    evil = (entry / rel).resolve()
    evil.parent.mkdir(parents=True)
    evil.write_text("evil")

    def add(meta):
        meta["files"][rel] = hashlib.sha256(b"evil").hexdigest()
        meta["digest"] = _digest(meta)
        return meta

    _edit_record(entry, add)
    _rebake_expecting_one_miss(blend, root, caplog)
    assert f"file name {rel!r} leaves the entry" in caplog.text
    assert [p for p in tmp_path.rglob("evil.txt")] == [evil]


def test_a_file_that_is_a_link_is_a_miss(baked, caplog, tmp_path):
    blend, root = baked
    entry = _entry(root)
    outside = tmp_path / "outside.bin"
    outside.write_bytes(BLEND)  # same bytes, so the sha256 matches
    (entry / "blend" / "copy.bin").unlink()
    (entry / "blend" / "copy.bin").symlink_to(outside)
    _rebake_expecting_one_miss(blend, root, caplog)
    assert "is a link" in caplog.text


WRONG_SHAPES = {
    "a list": lambda meta: [],
    "no digest": lambda meta: {k: meta[k] for k in ("key", "files", "data")},
    "files a list": lambda meta: dict(meta, files=list(meta["files"])),
    "data a number": lambda meta: dict(meta, data=1),
    "sha256 a number": lambda meta: dict(meta, files={k: 1 for k in meta["files"]}),
    "name a number": lambda meta: dict(meta, files={"1": meta["files"]["blend/copy.bin"]}),
    "extra key": lambda meta: dict(meta, extra=1),
}


@pytest.mark.parametrize("shape", WRONG_SHAPES)
def test_a_step_record_of_the_wrong_shape_is_a_miss(baked, caplog, shape):
    blend, root = baked
    _edit_record(_entry(root), WRONG_SHAPES[shape])
    _rebake_expecting_one_miss(blend, root, caplog)


def test_a_step_record_that_is_not_json_is_a_miss(baked, caplog):
    blend, root = baked
    (_entry(root) / "step.json").write_text("{" * 100_000)
    _rebake_expecting_one_miss(blend, root, caplog)
