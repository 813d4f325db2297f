"""A lightmap missing from or damaged in a baked set stops the viewer with one line naming the
lightmap file, exit 2; a set without a lightmap step renders with the probes alone."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seacabin.bake.formats.exr import write_exr

from . import lightmap_scene
from .lightmap_scene import MAP, rehash


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    return lightmap_scene.build(tmp_path_factory.mktemp("lightmap_loading") / "shading")


@pytest.fixture
def baked(built, tmp_path) -> Path:
    root = tmp_path / "shading"
    shutil.copytree(built, root)
    return root


def _cli(root: Path) -> subprocess.CompletedProcess:
    out = root.parent / "x.png"
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(root), "--render", str(out)]
    cmd += ["--camera", "head_on", "--size", "32x24"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def _one_line(root: Path, problem: str) -> None:
    proc = _cli(root)
    assert proc.returncode == 2, proc.stderr
    path = (root / MAP).resolve()
    assert proc.stderr.strip().splitlines() == [f"seacabin-view: error: {path}: {problem}"]


def _set_size(root: Path, size) -> None:
    manifest = json.loads((root / "manifest.json").read_text())
    manifest["steps"]["lightmap"]["data"]["size"] = size
    (root / "manifest.json").write_text(json.dumps(manifest))


def test_missing_lightmap(baked):
    (baked / MAP).unlink()
    _one_line(baked, "file named by the manifest is missing; run `make bake`")


def test_truncated_lightmap_rehashed(baked):
    """Bytes that match a (wrong) manifest hash: the reader must refuse them. OpenEXR's own
    library prints a diagnostic of its own before the viewer's line; the viewer's is last."""
    data = (baked / MAP).read_bytes()
    (baked / MAP).write_bytes(data[: len(data) // 2])
    rehash(baked, MAP)
    proc = _cli(baked)
    assert proc.returncode == 2
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"seacabin-view: error: {(baked / MAP).resolve()}: lightmap cannot be")


def test_lightmap_of_another_size(baked):
    _set_size(baked, [64, 64])
    _one_line(baked, "lightmap is 32x32, the manifest says 64x64; run `make bake`")


@pytest.mark.parametrize(
    ("value", "problem"), [(np.nan, "holds NaN or infinite values"), (-1.0, "holds negative light")]
)
def test_lightmap_with_bad_values(baked, value, problem):
    pixels = np.ones((32, 32, 3), np.float32)
    pixels[5, 7, 1] = value
    write_exr(baked / MAP, pixels)
    rehash(baked, MAP)
    _one_line(baked, f"lightmap {problem}; run `make bake`")


def test_without_a_lightmap_step_the_probes_light_everything(baked):
    manifest = json.loads((baked / "manifest.json").read_text())
    del manifest["steps"]["lightmap"]
    del manifest["files"][MAP]
    (baked / "manifest.json").write_text(json.dumps(manifest))
    (baked / MAP).unlink()
    proc = _cli(baked)
    assert proc.returncode == 0, proc.stderr
