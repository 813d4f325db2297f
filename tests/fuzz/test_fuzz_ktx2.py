"""Fuzzing the KTX2 reader (runtime.ibl_textures.read_ktx2, and bake.formats.ktx2.read_ktx2
that wraps it for the bake): a valid small file (a 4x4 2D texture with 3 mips, and a
cube map) with header words overwritten, its bytes truncated, flipped or grown, or random bytes
behind the identifier, either reads back to levels of the declared shape or raises KTX2Error
(BakeError from the bake's wrapper); never another exception, never a hang."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from seacabin.bake.errors import BakeError
from seacabin.bake.formats import ktx2 as bake_ktx2
from seacabin.bake.formats.ktx2 import write_ktx2
from seacabin.runtime.ibl_textures import HEADER, IDENTIFIER, KTX2Error, read_ktx2

from .budget import FUZZ


def _levels(faces: int, size: int, channels: int, dtype) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    return [
        rng.random((faces, max(size >> i, 1), max(size >> i, 1), channels)).astype(dtype)
        for i in range(size.bit_length())
    ]


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> list[bytes]:
    folder = tmp_path_factory.mktemp("ktx2")
    out = []
    for name, levels in {
        "lut": _levels(1, 4, 2, np.float16),
        "cube": _levels(6, 2, 4, np.float32),
    }.items():
        path = folder / f"{name}.ktx2"
        write_ktx2(path, levels, orientation="ru" if name == "lut" else None)
        out.append(path.read_bytes())
    return out


def _read(folder, raw: bytes) -> None:
    path = folder / "fuzz.ktx2"
    path.write_bytes(raw)
    try:
        bake_ktx2.read_ktx2(path)
    except BakeError as exc:
        assert "\n" not in str(exc), str(exc)
    try:
        image = read_ktx2(path)
    except KTX2Error as exc:
        assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc), str(exc)
        return
    for i, level in enumerate(image.levels):
        assert level.shape[0] in (1, 6)
        assert level.shape[1:3] == (max(image.height >> i, 1), max(image.width >> i, 1))


def test_seeds_read_back(seeds, tmp_path):
    for raw in seeds:
        _read(tmp_path, raw)
        assert read_ktx2(tmp_path / "fuzz.ktx2").levels


@pytest.mark.parametrize("levels", [4, 1000, 2**32 - 1])
def test_level_count_past_the_level_index(seeds, tmp_path, levels):
    """levelCount larger than the file's level index: the index must not be read past its end."""
    fields = list(HEADER.unpack_from(seeds[0]))
    fields[8] = levels  # levelCount
    _read(tmp_path, HEADER.pack(*fields) + seeds[0][HEADER.size :])


def test_file_ending_inside_the_level_index(tmp_path):
    """A 1x1 RGBA32F file that claims 5 levels but ends after 2 well-formed index entries: the
    reader must stop at the end of the file, not read the third entry past it."""
    header = HEADER.pack(IDENTIFIER, 109, 4, 1, 1, 0, 0, 1, 5, 0, 0, 28, 0, 0, 0, 0)
    entry = struct.pack("<3Q", 0, 16, 16)  # each level: 16 bytes at offset 0, as 1x1 wants
    _read(tmp_path, header + entry + entry)


# The 15 header fields after the identifier, by index into HEADER (identifier is field 0;
# 1-9 the 32-bit words vkFormat..supercompressionScheme, 10-13 dfd/kvd, 14-15 the 64-bit sgd).
HEADER_WORDS = list(range(1, 16))


@FUZZ
@given(data=st.data())
def test_ktx2_header_words(seeds, tmp_path, data):
    raw = seeds[data.draw(st.integers(0, len(seeds) - 1))]
    fields = list(HEADER.unpack_from(raw))
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.sampled_from(HEADER_WORDS))
        limit = 2**64 - 1 if i >= 14 else 2**32 - 1
        fields[i] = data.draw(
            st.integers(0, 64)
            | st.integers(0, limit)
            | st.sampled_from([0, 1, 6, 83, 97, 109, limit])
        )
    _read(tmp_path, HEADER.pack(*fields) + raw[HEADER.size :])


@FUZZ
@given(data=st.data())
def test_ktx2_bytes(seeds, tmp_path, data):
    raw = bytearray(seeds[data.draw(st.integers(0, len(seeds) - 1))])
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(raw)))
        edit = data.draw(st.sampled_from(["truncate", "flip", "insert", "word"]))
        if edit == "truncate":
            del raw[at:]
        elif edit == "flip" and at < len(raw):
            raw[at] ^= data.draw(st.integers(1, 255))
        elif edit == "word" and at + 8 <= len(raw):  # a level index or kvd length word
            raw[at : at + 8] = struct.pack("<Q", data.draw(st.integers(0, 2**64 - 1)))
        else:
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=16))
    _read(tmp_path, bytes(raw))


@FUZZ
@given(tail=st.binary(max_size=512))
def test_ktx2_random_after_identifier(tmp_path, tail):
    _read(tmp_path, IDENTIFIER + tail)


@FUZZ
@given(data=st.data())
def test_cube_upload_of_fuzzed_files(seeds, gl_ctx, tmp_path, data):
    """Through to the GPU: the cube seed with its size, face and level words overwritten either
    uploads a cube of the declared size or raises KTX2Error; never a crash or a GL error (the
    gl_ctx fixture fails the test on one)."""
    from seacabin.runtime.ibl_textures import load_cubemap

    raw = seeds[1]
    fields = list(HEADER.unpack_from(raw))
    # Small values first: sizes whose byte count still fits the seed's data (4x1 with one
    # level holds as many texels as 2x2) are the ones only the shape checks can refuse.
    for i in (3, 4, 7, 8):  # pixelWidth, pixelHeight, faceCount, levelCount
        fields[i] = data.draw(
            st.sampled_from([fields[i], 0, 1, 2, 4, 6]) | st.integers(0, 2**32 - 1)
        )
    path = tmp_path / "fuzz.ktx2"
    path.write_bytes(HEADER.pack(*fields) + raw[HEADER.size :])
    try:
        tex = load_cubemap(gl_ctx, path)
    except KTX2Error as exc:
        assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc), str(exc)
        return
    try:
        assert tex.size == (fields[3], fields[4]) and fields[3] == fields[4]
    finally:
        tex.release()


@FUZZ
@given(
    shape=st.tuples(st.integers(0, 7), st.integers(0, 9), st.integers(0, 9), st.integers(0, 5)),
    levels=st.integers(1, 5),
    dtype=st.sampled_from(["float16", "float32", "float64", "uint8"]),
)
def test_cube_upload_of_arbitrary_arrays(gl_ctx, shape, levels, dtype):
    """upload_cube_levels on any level list: a texture exactly when every level is
    (6, s >> i, s >> i, C) of one float dtype, KTX2Error otherwise (before any GL call)."""
    from seacabin.runtime.ibl_textures import upload_cube_levels

    arrays = [
        np.zeros((shape[0], max(shape[1] >> i, 1), max(shape[2] >> i, 1), shape[3]), dtype)
        for i in range(levels)
    ]
    valid = (
        shape[0] == 6
        and shape[1] == shape[2] >= 1
        and shape[3] in (2, 3, 4)
        and dtype in ("float16", "float32")
        and levels <= shape[1].bit_length()
    )
    try:
        tex = upload_cube_levels(gl_ctx, arrays, "fuzz")
    except KTX2Error as exc:
        assert not valid, str(exc)
        assert str(exc).startswith("fuzz: ")
        return
    tex.release()
    assert valid
