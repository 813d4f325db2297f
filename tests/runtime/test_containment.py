"""One confinement rule for every file the viewer opens: resolved, then inside the resolved
root of the set; the manifest itself a plain file of the set; every file a glTF of the set uses
listed (and so hashed) in the manifest."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from seacabin.runtime.bakeset import BakedSet, BakedSetError


@pytest.fixture
def baked_copy(baked_test_scene, tmp_path) -> Path:
    dst = tmp_path / "test"
    shutil.copytree(baked_test_scene, dst)
    return dst


def _manifest(root: Path) -> dict:
    return json.loads((root / "manifest.json").read_text())


def _write_manifest(root: Path, manifest: dict) -> None:
    (root / "manifest.json").write_text(json.dumps(manifest))


def _list(root: Path, rel: str) -> None:
    manifest = _manifest(root)
    manifest["files"][rel] = hashlib.sha256((root / rel).read_bytes()).hexdigest()
    _write_manifest(root, manifest)


def _error(root: Path) -> str:
    with pytest.raises(BakedSetError) as info:
        BakedSet(root)
    return str(info.value)


def _view(root: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(root)]
    cmd += ["--render", str(root.parent / "x.png"), "--size", "64x64"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_a_sibling_folder_sharing_the_sets_name_as_prefix_is_outside(baked_copy):
    # /tmp/.../test-sibling starts with the string /tmp/.../test but is not inside it.
    sibling = baked_copy.parent / f"{baked_copy.name}-sibling"
    sibling.mkdir()
    (sibling / "x.bin").write_bytes(b"outside the set")
    manifest = _manifest(baked_copy)
    rel = f"../{sibling.name}/x.bin"
    manifest["files"][rel] = hashlib.sha256(b"outside the set").hexdigest()
    _write_manifest(baked_copy, manifest)
    assert _error(baked_copy) == (
        f"{baked_copy / 'manifest.json'}: file path {rel!r} leaves the set; run `make bake`"
    )


def test_a_listed_file_that_is_a_link_out_of_the_set_is_refused(baked_copy, tmp_path):
    rel = "scene.bin"
    outside = tmp_path / "elsewhere.bin"
    shutil.copyfile(baked_copy / rel, outside)  # same bytes: the sha256 alone cannot tell
    (baked_copy / rel).unlink()
    (baked_copy / rel).symlink_to(outside)
    assert _error(baked_copy) == (
        f"{baked_copy / 'manifest.json'}: file path {rel!r} leaves the set; run `make bake`"
    )


@pytest.mark.parametrize("target", ["outside", "inside"])
def test_a_manifest_that_is_a_link_is_refused(baked_copy, tmp_path, target):
    real = baked_copy / "manifest.json"
    if target == "outside":
        moved = tmp_path / "manifest-elsewhere.json"
    else:
        moved = baked_copy / "manifest-real.json"
    real.rename(moved)
    real.symlink_to(moved)
    assert _error(baked_copy) == (
        f"{real}: manifest is a link (a baked set holds only plain files); run `make bake`"
    )


def test_the_set_is_pinned_to_the_build_it_opened(baked_copy, tmp_path):
    # baked/<scene> as the bake publishes it: a link to a build. Switching the link afterwards
    # (a new bake) must not change what an open set reads.
    link = tmp_path / "published"
    link.symlink_to(baked_copy)
    opened = BakedSet(link)
    other = tmp_path / "other"
    shutil.copytree(baked_copy, other)
    (other / "scene.bin").write_bytes(b"the next build's geometry")
    tmp_link = tmp_path / "published.tmp"
    tmp_link.symlink_to(other)
    os.replace(tmp_link, link)
    assert opened.root == baked_copy.resolve()
    assert opened.path("scene.bin").read_bytes() == (baked_copy / "scene.bin").read_bytes()


def _add_base_color_image(root: Path, uri: str) -> None:
    path = root / "scene.gltf"
    doc = json.loads(path.read_text())
    doc.setdefault("images", []).append({"uri": uri})
    doc.setdefault("textures", []).append({"source": len(doc["images"]) - 1})
    pbr = doc["materials"][0].setdefault("pbrMetallicRoughness", {})
    pbr["baseColorTexture"] = {"index": len(doc["textures"]) - 1}
    path.write_text(json.dumps(doc))
    _list(root, "scene.gltf")


def _a_png(root: Path) -> str:
    return next(rel for rel in _manifest(root)["files"] if rel.endswith(".png"))


def test_an_image_the_gltf_uses_but_the_manifest_does_not_list_is_refused(baked_copy):
    unlisted = Path(_a_png(baked_copy)).with_name("unlisted.png").as_posix()
    shutil.copyfile(baked_copy / _a_png(baked_copy), baked_copy / unlisted)  # a readable image
    _add_base_color_image(baked_copy, unlisted)
    proc = _view(baked_copy)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"seacabin-view: error: {(baked_copy / unlisted).resolve()}: file is not in the "
        "manifest; run `make bake`"
    ]


def test_a_buffer_the_manifest_does_not_list_is_refused(baked_copy):
    path = baked_copy / "scene.gltf"
    doc = json.loads(path.read_text())
    shutil.copyfile(baked_copy / "scene.bin", baked_copy / "copy.bin")
    doc["buffers"][0]["uri"] = "copy.bin"
    path.write_text(json.dumps(doc))
    _list(baked_copy, "scene.gltf")
    proc = _view(baked_copy)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"seacabin-view: error: {(baked_copy / 'copy.bin').resolve()}: file is not in the "
        "manifest; run `make bake`"
    ]


def test_a_listed_image_the_gltf_uses_still_renders(baked_copy):
    _add_base_color_image(baked_copy, _a_png(baked_copy))
    proc = _view(baked_copy)
    assert proc.returncode == 0, proc.stderr
    assert (baked_copy.parent / "x.png").is_file()
