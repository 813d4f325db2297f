"""Damaged baked sets stop the runtime with one line that names the damaged file and says
`make bake`: every kind of file the manifest names (glTF, .bin, textures, EXR, KTX2 when the
set has them) missing, truncated or tampered; and a glTF whose bytes match the manifest but
whose content is wrong (accessors outside the buffer, cycles, paths leaving the set), which the
sha256 cannot catch and the glTF reader must. The expected messages are written out in full."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.gltf_model import GltfError, load_model

SHA_MISMATCH = "file does not match its sha256 in the manifest; run `make bake`"
MISSING = "file named by the manifest is missing; run `make bake`"
KINDS = {"gltf": ".gltf", "bin": ".bin", "png": ".png", "exr": ".exr", "ktx2": ".ktx2"}


@pytest.fixture
def baked_copy(baked_test_scene, tmp_path) -> Path:
    dst = tmp_path / "test"
    shutil.copytree(baked_test_scene, dst)
    return dst


def _files_of_kind(root: Path, kind: str) -> list[str]:
    manifest = json.loads((root / "manifest.json").read_text())
    files = sorted(rel for rel in manifest["files"] if rel.endswith(KINDS[kind]))
    if not files:
        pytest.skip(f"the baked test scene has no {KINDS[kind]} files (yet)")
    return files


def _error(root: Path) -> str:
    with pytest.raises(BakedSetError) as info:
        BakedSet(root)
    return str(info.value)


def _rehash(root: Path, rel: str) -> None:
    """Record a file's new sha256 in the manifest, as a (buggy) bake would have."""
    path = root / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["files"][rel] = hashlib.sha256((root / rel).read_bytes()).hexdigest()
    path.write_text(json.dumps(manifest))


def _cli(root: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(root), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("damage", ["missing", "truncated", "tampered"])
def test_every_damaged_file_is_named(baked_copy, kind, damage):
    for rel in _files_of_kind(baked_copy, kind):
        root = baked_copy.parent / f"{damage}-{kind}-{rel.replace('/', '_')}"
        shutil.copytree(baked_copy, root)
        path = root / rel
        data = path.read_bytes()
        if damage == "missing":
            path.unlink()
        elif damage == "truncated":
            path.write_bytes(data[: len(data) // 2])
        else:
            flipped = bytearray(data)
            flipped[len(data) // 2] ^= 0x20
            path.write_bytes(bytes(flipped))
        expected = MISSING if damage == "missing" else SHA_MISMATCH
        assert _error(root) == f"{path.resolve()}: {expected}"


def _edit_gltf(root: Path, edit) -> Path:
    path = root / "scene.gltf"
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    _rehash(root, "scene.gltf")
    return path


def test_accessor_outside_the_buffer_is_one_line_from_the_cli(baked_copy):
    """Valid JSON, matching sha256, but accessor 0 claims a million vertices."""

    def edit(doc):
        doc["accessors"][0]["count"] = 1_000_000

    path = _edit_gltf(baked_copy, edit)
    proc = _cli(baked_copy, "--render", str(baked_copy.parent / "x.png"), "--size", "64x64")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"seacabin-view: error: {path.resolve()}: accessor 0 reads past the end of its buffer; "
        "run `make bake`"
    ]


def test_texture_the_manifest_does_not_name_is_reported(baked_copy):
    """A material pointing at an image that is not there (and not in the manifest)."""

    def edit(doc):
        doc.setdefault("images", []).append({"uri": "textures/gone.png"})
        doc.setdefault("textures", []).append({"source": len(doc["images"]) - 1})
        pbr = doc["materials"][0].setdefault("pbrMetallicRoughness", {})
        pbr["baseColorTexture"] = {"index": len(doc["textures"]) - 1}

    _edit_gltf(baked_copy, edit)
    proc = _cli(baked_copy, "--render", str(baked_copy.parent / "x.png"), "--size", "64x64")
    assert proc.returncode == 2
    image = (baked_copy / "textures" / "gone.png").resolve()
    assert proc.stderr.strip().splitlines() == [
        f"seacabin-view: error: {image}: file is not in the manifest; run `make bake`"
    ]


GLTF_FAULTS = {
    "cycle": (
        lambda d: d["nodes"][0].__setitem__("children", [0]),
        "node 0 appears twice in the scene (a cycle or a shared node)",
    ),
    "buffer outside the set": (
        lambda d: d["buffers"][0].__setitem__("uri", "../../scene.bin"),
        "buffer 0 uri '../../scene.bin' points outside the glTF's folder",
    ),
    "missing mesh": (
        lambda d: [n.__setitem__("mesh", 99) for n in d["nodes"] if "mesh" in n],
        "mesh 99 does not exist (the file has 2)",
    ),
    "short buffer": (
        lambda d: d["buffers"][0].__setitem__("byteLength", 10**9),
        "buffer 0 holds {size} bytes, its byteLength 1000000000",
    ),
    "stride below element": (
        lambda d: d["bufferViews"][0].__setitem__("byteStride", 4),
        "bufferView 0 byteStride 4 < element 12",
    ),
    "bad material factor": (
        lambda d: d["materials"][0].__setitem__("emissiveFactor", [1, 0]),
        "material 0 emissiveFactor must be 3 finite numbers, not [1.0, 0.0]",
    ),
    "wrong accessor type": (
        lambda d: d["accessors"][0].__setitem__("type", "VEC2"),
        "accessor 0 (POSITION) is VEC2 of component 5126, want VEC3",
    ),
}


@pytest.mark.parametrize("fault", GLTF_FAULTS)
def test_gltf_content_faults(baked_copy, fault):
    """What the sha256 cannot see: each fault gets its own message, prefixed by the file."""
    edit, problem = GLTF_FAULTS[fault]
    path = baked_copy / "scene.gltf"
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    size = (baked_copy / "scene.bin").stat().st_size
    with pytest.raises(GltfError) as info:
        load_model(path)
    assert str(info.value) == f"{path}: {problem.format(size=size)}"
