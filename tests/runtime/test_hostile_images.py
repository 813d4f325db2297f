"""Hostile EXR and PNG files and non-finite data: refused from the header, before decoding,
with one line naming the file.

An EXR or PNG can claim any size in a few bytes; the files here are real files whose header
was rewritten (an 8x8 EXR claiming 12000x12000, a PNG of a few hundred bytes claiming
23000x23000), so only a reader that looks before it decodes refuses them cheaply. NaN in the
shadow map made shadows vanish and NaN in the ocean spectrum made the ocean disappear, with
exit 0; a zero sun direction became NaN.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import struct
import sys
import zlib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from seacabin.bake.formats.exr import write_exr
from seacabin.runtime.bakeset import BakedSetError
from seacabin.runtime.image_files import read_exr, read_rgba8
from seacabin.runtime.ocean import load_spectrum
from tests.peak_rss import run_measured


def exr_claiming(path: Path, width: int, height: int, channels: int = 1) -> Path:
    """An 8x8 zip EXR whose header's data and display windows claim width x height."""
    write_exr(path, np.zeros((8, 8, channels), np.float32))
    raw = bytearray(path.read_bytes())
    for name in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
        at = raw.index(name) + len(name) + 4  # after the attribute's 4-byte size
        raw[at : at + 16] = struct.pack("<4i", 0, 0, width - 1, height - 1)
    path.write_bytes(bytes(raw))
    return path


def png_claiming(path: Path, width: int, height: int) -> Path:
    """A PNG (RGBA8) whose IHDR claims width x height; its IDAT holds one row."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data)
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    idat = zlib.compress(bytes(1 + 4 * width), 9)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat))
    return path


def _refused(call) -> str:
    with pytest.raises(BakedSetError) as info:
        call()
    return str(info.value)


def test_an_exr_claiming_a_huge_size_is_refused_before_decoding(tmp_path):
    path = exr_claiming(tmp_path / "bomb.exr", 12000, 12000)
    assert _refused(lambda: read_exr(path, "shadow map")) == (
        f"{path}: shadow map is 12000x12000, more than 128 MiB decoded; run `make bake`"
    )


def test_an_exr_whose_size_differs_from_the_manifest_is_refused_before_decoding(tmp_path):
    path = exr_claiming(tmp_path / "bomb.exr", 12000, 12000)
    assert _refused(lambda: read_exr(path, "shadow map", size=(1024, 1024))) == (
        f"{path}: shadow map is 12000x12000, the manifest says 1024x1024; run `make bake`"
    )


def test_an_exr_with_too_few_channels_is_refused(tmp_path):
    path = tmp_path / "two.exr"
    write_exr(path, np.zeros((4, 4, 2), np.float32))
    assert "h0 image has 2 channels, want 4" in _refused(
        lambda: read_exr(path, "h0 image", None, 4)
    )


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_ocean_spectrum_is_refused(tmp_path, value):
    image = np.zeros((8, 4, 4), np.float32)  # two cascades of n = 4
    image[5, 2, 1] = value
    path = tmp_path / "h0.exr"
    write_exr(path, image)
    cascades = (SimpleNamespace(patch_size=50.0), SimpleNamespace(patch_size=9.0))
    data = SimpleNamespace(n=4, cascades=cascades, choppiness=1.0, gravity=9.81)  # OceanData's
    assert _refused(lambda: load_spectrum(path, data)) == (
        f"{path}: h0 image holds NaN or infinite values; run `make bake`"
    )


@pytest.mark.parametrize(
    "size, problem",
    [
        ((12000, 12000), "is 12000x12000, more than 128 MiB decoded"),  # 549 MiB as RGBA8
        ((60000, 60000), "claims more than 16384^2 pixels"),  # PIL's own check, at open
    ],
)
def test_a_png_claiming_a_huge_size_is_refused_before_decoding(tmp_path, size, problem):
    path = png_claiming(tmp_path / "bomb.png", *size)
    assert path.stat().st_size < 300_000
    assert _refused(lambda: read_rgba8(path)) == f"{path}: texture {problem}; run `make bake`"


def test_a_small_png_still_reads(tmp_path):
    from PIL import Image

    Image.new("RGBA", (3, 2), (10, 20, 30, 40)).save(tmp_path / "ok.png")
    image = read_rgba8(tmp_path / "ok.png")
    assert image.size == (3, 2) and image.getpixel((2, 1)) == (10, 20, 30, 40)


# --- through the viewer, on a copy of the baked test scene --------------------------------


@pytest.fixture
def baked_copy(baked_test_scene, tmp_path) -> Path:
    dst = tmp_path / "test"
    shutil.copytree(baked_test_scene, dst)
    return dst


def _rehash(root: Path, rel: str, edit=None) -> None:
    manifest = json.loads((root / "manifest.json").read_text())
    manifest["files"][rel] = hashlib.sha256((root / rel).read_bytes()).hexdigest()
    if edit:
        edit(manifest)
    (root / "manifest.json").write_text(json.dumps(manifest))


def _view(root: Path) -> tuple[int, list[str], float]:
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(root)]
    cmd += ["--render", str(root.parent / "x.png"), "--size", "64x64"]
    rc, output, peak_mib = run_measured(cmd, root.parent / "view.log")
    return rc, output.strip().splitlines(), peak_mib


def _shadow_rel(root: Path) -> str:
    return json.loads((root / "manifest.json").read_text())["steps"]["shadow"]["data"]["map"]


def test_viewer_refuses_a_shadow_map_bomb_with_bounded_memory(baked_copy):
    rel = _shadow_rel(baked_copy)
    path = exr_claiming(baked_copy / rel, 12000, 12000)

    def claim(manifest):  # the manifest agrees with the header: only the cap is left
        manifest["steps"]["shadow"]["data"]["size"] = [12000, 12000]

    _rehash(baked_copy, rel, claim)
    rc, lines, peak_mib = _view(baked_copy)
    assert rc == 2, lines
    assert lines == [
        f"seacabin-view: error: {path.resolve()}: shadow map is 12000x12000, more than "
        "128 MiB decoded; run `make bake`"
    ]
    assert peak_mib < 1024, f"peak RSS {peak_mib:.0f} MiB"


def test_viewer_refuses_a_shadow_map_holding_nan(baked_copy):
    rel = _shadow_rel(baked_copy)
    path = baked_copy / rel
    depth = read_exr(path, "shadow map")
    depth[depth.shape[0] // 2, depth.shape[1] // 3, 0] = np.nan
    write_exr(path, depth)
    _rehash(baked_copy, rel)
    rc, lines, _ = _view(baked_copy)
    assert rc == 2, lines
    assert lines == [
        f"seacabin-view: error: {path.resolve()}: shadow map holds NaN or infinite values; "
        "run `make bake`"
    ]


def test_viewer_refuses_a_zero_sun_direction(baked_copy):
    def zero(manifest):
        manifest["steps"]["markers"]["data"]["sun"]["direction"] = [0.0, 0.0, 0.0]

    _rehash(baked_copy, "scene.gltf", zero)
    rc, lines, _ = _view(baked_copy)
    assert rc == 2, lines
    assert lines == [
        f"seacabin-view: error: {(baked_copy / 'manifest.json').resolve()}: markers step: "
        "sun direction [0.0, 0.0, 0.0] is zero or not finite; run `make bake`"
    ]
