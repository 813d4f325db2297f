"""The .blend is copied once at the start of a bake and every step opens the copy: saving the
source mid-bake neither mixes versions in the published set nor stores one version's results
under the other's cache key. Cheap steps (tests/bake/cheap_steps/) stand in for Blender's."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from seacabin.bake.errors import BakeError
from seacabin.runtime.bakeset import BakedSet
from tests.bake import cheap_bake as cheap
from tests.bake.cheap_steps import copy_blend


def _published(root) -> bytes:
    return BakedSet(root / "cabin").path("blend/copy.bin").read_bytes()


def test_saving_the_blend_mid_bake_changes_nothing_the_bake_publishes(tmp_path, monkeypatch):
    blend = tmp_path / "src" / "cabin.blend"
    blend.parent.mkdir()
    blend.write_bytes(b"version A")
    root = tmp_path / "baked"
    real_run = copy_blend.run

    def run_while_saving(ctx, options):
        blend.write_bytes(b"version B")  # the artist saves while the bake runs
        return real_run(ctx, options)

    with monkeypatch.context() as mp:
        mp.setattr(copy_blend, "run", run_while_saving)
        cheap.cheap_bake(blend, root)
    assert _published(root) == b"version A"
    manifest = json.loads((root / "cabin" / "manifest.json").read_text())
    assert manifest["source"] == {
        "file": "cabin.blend",
        "sha256": hashlib.sha256(b"version A").hexdigest(),
    }
    assert sorted(p.name for p in blend.parent.iterdir()) == ["cabin.blend"]  # copy removed

    blend.write_bytes(b"version A")  # back to A: everything is A's, from the cache
    again = cheap.cheap_bake(blend, root)
    assert all(r.cached for r in again.results) and _published(root) == b"version A"
    blend.write_bytes(b"version B")  # B was never baked: it runs
    third = cheap.cheap_bake(blend, root)
    assert not any(r.cached for r in third.results) and _published(root) == b"version B"


def test_errors_name_the_source_not_the_copy(tmp_path, monkeypatch):
    blend = tmp_path / "cabin.blend"
    blend.write_bytes(b"x")

    def fail(ctx, options):
        raise BakeError(ctx.blend, f"no sun lamp in {ctx.blend.name}")

    monkeypatch.setattr(copy_blend, "run", fail)
    with pytest.raises(BakeError) as info:
        cheap.cheap_bake(blend, tmp_path / "baked")
    assert str(info.value) == f"{blend}: no sun lamp in cabin.blend"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["baked", "cabin.blend"]


def test_every_one_of_several_errors_names_the_source(tmp_path, monkeypatch):
    from seacabin.bake.errors import BakeErrors

    blend = tmp_path / "cabin.blend"
    blend.write_bytes(b"x")

    def fail(ctx, options):
        raise BakeErrors([BakeError(ctx.blend, "no camera"), BakeError(ctx.blend, "two suns")])

    monkeypatch.setattr(copy_blend, "run", fail)
    with pytest.raises(BakeErrors) as info:
        cheap.cheap_bake(blend, tmp_path / "baked")
    assert str(info.value).splitlines() == [f"{blend}: no camera", f"{blend}: two suns"]
    assert info.value.path == blend


def _source_folder_read_only(monkeypatch, folder) -> list:
    """shutil.copyfile refuses every destination in `folder`, as a read-only folder does for a
    user that does not own it (the tests run as root, whom chmod does not stop). Returns the
    copies made of files in `folder` elsewhere."""
    from seacabin.bake import snapshot

    real, copies = snapshot.shutil.copyfile, []

    def copyfile(src, dst):
        if Path(dst).parent == folder:
            raise PermissionError(13, "Permission denied", str(dst))
        if Path(src).parent == folder:
            copies.append(Path(dst))
        return real(src, dst)

    monkeypatch.setattr(snapshot.shutil, "copyfile", copyfile)
    return copies


def test_a_read_only_source_folder_bakes_from_a_temporary_copy(tmp_path, monkeypatch, caplog):
    blend = tmp_path / "src" / "cabin.blend"
    blend.parent.mkdir()
    blend.write_bytes(b"version A")
    copies = _source_folder_read_only(monkeypatch, blend.parent)
    seen = []
    real_run = copy_blend.run

    def run_while_saving(ctx, options):
        seen.append(ctx.blend)
        blend.write_bytes(b"version B")  # saved mid-bake: the copy still holds A
        return real_run(ctx, options)

    monkeypatch.setattr(copy_blend, "run", run_while_saving)
    with caplog.at_level("WARNING"):
        cheap.cheap_bake(blend, tmp_path / "baked")
    assert _published(tmp_path / "baked") == b"version A"
    (copy,) = copies
    assert seen == [copy] and copy.parent != blend.parent and copy.name == "cabin.blend"
    assert not copy.parent.exists(), "the temporary folder outlived the bake"
    assert sorted(p.name for p in blend.parent.iterdir()) == ["cabin.blend"]
    warnings = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert warnings == [
        f"{blend}: folder not writable; relative paths in the file will not resolve"
    ]


def test_an_error_in_the_temporary_copy_names_the_source(tmp_path, monkeypatch):
    blend = tmp_path / "src" / "cabin.blend"
    blend.parent.mkdir()
    blend.write_bytes(b"x")
    copies = _source_folder_read_only(monkeypatch, blend.parent)

    def fail(ctx, options):
        raise BakeError(ctx.blend, f"{ctx.blend}: no sun lamp")

    monkeypatch.setattr(copy_blend, "run", fail)
    with pytest.raises(BakeError) as info:
        cheap.cheap_bake(blend, tmp_path / "baked")
    assert info.value.path == blend and str(copies[0]) not in str(info.value)
    assert not copies[0].parent.exists()
