"""Crafted cube maps: refused with one line naming the file before any GL upload.

A cube whose faces are not square used to pass the reader, and the upload read s*s texels
per face from an h*w array: a 390 KB file crashed the viewer (SIGSEGV) after 2 GB of RSS, a
1x64 "cube" drew heap memory as texels. Each file here is written by hand, header field by
header field (KTX 2.0 §3), so it is exactly the hostile file and not what our writer would make.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from seacabin.bake.formats.ktx2 import _dfd
from seacabin.runtime.ibl_textures import (
    HEADER,
    IDENTIFIER,
    LEVEL,
    KTX2Error,
    load_cubemap,
    read_ktx2,
    upload_cube_levels,
)
from tests.peak_rss import run_measured

RGBA32F = 109  # VK_FORMAT_R32G32B32A32_SFLOAT


def craft_ktx2(
    path: Path, width: int, height: int, faces: int, level_bytes: int | None = None, fill=0.5
) -> Path:
    """One-level RGBA32F KTX2 with the given header, holding level_bytes of texels (default:
    exactly faces*height*width texels, so only the shape is wrong)."""
    texels = faces * height * width if level_bytes is None else level_bytes // 16
    dfd = _dfd(np.dtype("float32"), 4)
    dfd_offset = HEADER.size + LEVEL.size
    data_offset = dfd_offset + len(dfd)
    data_offset += -data_offset % 16
    header = HEADER.pack(
        IDENTIFIER, RGBA32F, 4, width, height, 0, 0, faces, 1, 0, dfd_offset, len(dfd), 0, 0, 0, 0
    )
    data = np.full(texels * 4, fill, np.float32).tobytes()
    index = LEVEL.pack(data_offset, len(data), len(data))
    raw = header + index + dfd
    path.write_bytes(raw + bytes(data_offset - len(raw)) + data)
    return path


@pytest.mark.parametrize(
    "width, height, problem",
    [
        (64, 1, "cube map faces are 64x1, not square"),
        (1, 4096, "cube map faces are 1x4096, not square"),  # the 390 KB crash
    ],
)
def test_non_square_cube_faces_are_refused_by_the_reader(tmp_path, width, height, problem):
    path = craft_ktx2(tmp_path / "cube.ktx2", width, height, 6)
    with pytest.raises(KTX2Error) as info:
        read_ktx2(path)
    assert str(info.value) == f"{path}: {problem}"


def test_huge_header_is_refused_before_reading(tmp_path):
    # 65536^2 x 6 faces of RGBA32F would be 384 GiB; the file holds 16 bytes of texels.
    path = craft_ktx2(tmp_path / "huge.ktx2", 65536, 65536, 6, level_bytes=16)
    with pytest.raises(KTX2Error, match="size 65536x65536 is larger than 8192"):
        read_ktx2(path)


def test_wrong_level_byte_count_is_refused(tmp_path):
    path = craft_ktx2(tmp_path / "short.ktx2", 8, 8, 6, level_bytes=6 * 8 * 7 * 16)
    with pytest.raises(KTX2Error, match=r"level 0 has the wrong size \(5376 bytes .*want 6144\)"):
        read_ktx2(path)


def test_non_finite_texels_are_refused(gl_ctx, tmp_path):
    path = craft_ktx2(tmp_path / "nan.ktx2", 4, 4, 6, fill=float("nan"))
    with pytest.raises(KTX2Error, match="level 0 holds NaN or infinite values"):
        load_cubemap(gl_ctx, path)


@pytest.mark.parametrize(
    "shape",
    [(6, 1, 64, 4), (6, 4096, 1, 4), (5, 8, 8, 4), (6, 8, 8, 5), (6, 8, 8)],
)
def test_upload_refuses_levels_of_the_wrong_shape_before_any_gl_call(gl_ctx, shape):
    levels = [np.zeros(shape, np.float32)]
    with pytest.raises(KTX2Error) as info:
        upload_cube_levels(gl_ctx, levels, "crafted.ktx2")
    assert str(info.value).startswith("crafted.ktx2: cube map ")


def test_upload_refuses_a_mip_chain_that_does_not_halve(gl_ctx):
    levels = [np.zeros((6, 8, 8, 4), np.float32), np.zeros((6, 8, 8, 4), np.float32)]
    with pytest.raises(KTX2Error, match=r"level 1 is \(6, 8, 8, 4\) float32, want \(6, 4, 4"):
        upload_cube_levels(gl_ctx, levels, "crafted.ktx2")


def test_a_good_cube_still_uploads(gl_ctx, tmp_path):
    tex = load_cubemap(gl_ctx, craft_ktx2(tmp_path / "good.ktx2", 4, 4, 6, fill=0.25))
    try:
        assert tex.size == (4, 4)
        face = np.frombuffer(tex.read(0), np.float32)
        assert np.all(face == 0.25)
    finally:
        tex.release()


@pytest.mark.parametrize("width, height", [(1, 4096), (64, 1)])
def test_viewer_refuses_a_crafted_cube_in_one_line_with_bounded_memory(
    baked_test_scene, tmp_path, width, height
):
    root = tmp_path / "test"
    shutil.copytree(baked_test_scene, root)
    manifest = json.loads((root / "manifest.json").read_text())
    rel = manifest["steps"]["ibl"]["data"]["sky"]["files"]
    rel = next(f for f in rel if f.endswith("specular.ktx2"))
    path = craft_ktx2(root / rel, width, height, 6)
    manifest["files"][rel] = hashlib.sha256(path.read_bytes()).hexdigest()  # a "valid" set
    (root / "manifest.json").write_text(json.dumps(manifest))
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(root), "--render"]
    cmd += [str(tmp_path / "x.png"), "--size", "64x64"]
    rc, output, peak_mib = run_measured(cmd, tmp_path / "view.log")
    assert rc == 2, output
    assert output.strip().splitlines() == [
        f"seacabin-view: error: {path.resolve()}: cube map faces are {width}x{height}, "
        "not square; run `make bake`"
    ]
    assert peak_mib < 1024, f"peak RSS {peak_mib:.0f} MiB"
    assert not (tmp_path / "x.png").exists()
