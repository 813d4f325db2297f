"""A missing, damaged or foreign baked set stops the runtime with one line that names the file
and says `make bake`, before anything reaches the GPU."""

from __future__ import annotations

import json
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


def _error(root: Path) -> str:
    with pytest.raises(BakedSetError) as info:
        BakedSet(root)
    return str(info.value)


def test_good_set_loads(baked_copy):
    assert BakedSet(baked_copy).step("markers")["sun"]["strength"] > 0


def test_missing_folder(tmp_path):
    assert (
        _error(tmp_path / "nope")
        == f"{tmp_path / 'nope'}: baked scene folder not found; run `make bake`"
    )


def test_missing_manifest(baked_copy):
    (baked_copy / "manifest.json").unlink()
    assert (
        _error(baked_copy) == f"{baked_copy / 'manifest.json'}: manifest not found; run `make bake`"
    )


def test_truncated_manifest(baked_copy):
    path = baked_copy / "manifest.json"
    path.write_bytes(path.read_bytes()[:100])
    assert _error(baked_copy).startswith(f"{path}: manifest is not valid JSON (")


def test_other_schema_version(baked_copy):
    path = baked_copy / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["schema_version"] = 999
    path.write_text(json.dumps(manifest))
    assert _error(baked_copy) == f"{path}: schema version 999, this viewer reads 1; run `make bake`"


def test_missing_file(baked_copy):
    (baked_copy / "scene.bin").unlink()
    assert (
        _error(baked_copy)
        == f"{baked_copy / 'scene.bin'}: file named by the manifest is missing; run `make bake`"
    )


def test_truncated_file(baked_copy):
    path = baked_copy / "scene.bin"
    path.write_bytes(path.read_bytes()[:64])
    assert (
        _error(baked_copy)
        == f"{path}: file does not match its sha256 in the manifest; run `make bake`"
    )


def test_tampered_file(baked_copy):
    path = baked_copy / "scene.gltf"
    data = bytearray(path.read_bytes())
    data[10] ^= 0x01
    path.write_bytes(bytes(data))
    assert (
        _error(baked_copy)
        == f"{path}: file does not match its sha256 in the manifest; run `make bake`"
    )


def test_path_escaping_the_set(baked_copy):
    path = baked_copy / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["files"]["../../etc/passwd"] = "0" * 64
    path.write_text(json.dumps(manifest))
    assert "leaves the set" in _error(baked_copy)


@pytest.mark.parametrize("damage", ["missing", "tampered"])
def test_viewer_cli_exits_with_one_line(baked_copy, damage):
    if damage == "missing":
        shutil.rmtree(baked_copy)
    else:
        (baked_copy / "scene.bin").write_bytes(b"not the geometry")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "seacabin.runtime.cli",
            "--baked",
            str(baked_copy),
            "--render",
            "x.png",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("seacabin-view: error: ") and lines[0].endswith("run `make bake`")
    assert str(baked_copy) in lines[0]
