"""Load the baked IBL textures (KTX2 cube maps and LUTs) into moderngl textures, all mips.

The KTX 2.0 reading lives here because the runtime may not import `bake`; the bake's writer
(bake/formats/ktx2.py) imports these constants and this reader, so the format is written
down once. Only uncompressed float formats without supercompression are accepted: the
ones the bake writes (see bake/formats/ktx2.py for the layout).

moderngl 5.13's TextureCube.write has no mip level argument, so cube mips are uploaded with
glTextureSubImage3D (GL 4.5 direct state access; cube faces are its z layers), called
through ctypes with the address the context's own loader gives.
"""

from __future__ import annotations

import ctypes
import logging
import struct
from dataclasses import dataclass, field
from pathlib import Path

import moderngl
import numpy as np

from .gl import upload_texture_2d
from .gl_raw import gl_function
from .record_codec import BakedSetError

log = logging.getLogger(__name__)

IDENTIFIER = b"\xabKTX 20\xbb\r\n\x1a\n"
HEADER = struct.Struct("<12s9I4I2Q")  # identifier, 9 header words, dfd/kvd words, sgd offset/len
LEVEL = struct.Struct("<3Q")  # byteOffset, byteLength, uncompressedByteLength
# VkFormat (Vulkan spec enum) -> (numpy dtype, channels), the formats the bake writes.
FORMATS = {
    83: ("float16", 2),  # VK_FORMAT_R16G16_SFLOAT
    90: ("float16", 3),  # VK_FORMAT_R16G16B16_SFLOAT
    97: ("float16", 4),  # VK_FORMAT_R16G16B16A16_SFLOAT
    103: ("float32", 2),  # VK_FORMAT_R32G32_SFLOAT
    106: ("float32", 3),  # VK_FORMAT_R32G32B32_SFLOAT
    109: ("float32", 4),  # VK_FORMAT_R32G32B32A32_SFLOAT
}
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
_GL_FORMAT = {2: 0x8227, 3: 0x1907, 4: 0x1908}  # GL_RG, GL_RGB, GL_RGBA
_GL_TYPE = {"float16": 0x140B, "float32": 0x1406}  # GL_HALF_FLOAT, GL_FLOAT
_DTYPE = {"float16": "f2", "float32": "f4"}
_GL_INTERNAL = {  # what moderngl allocates for these dtypes and channel counts
    ("float16", 2): 0x822F,  # GL_RG16F
    ("float16", 3): 0x881B,  # GL_RGB16F
    ("float16", 4): 0x881A,  # GL_RGBA16F
    ("float32", 2): 0x8230,  # GL_RG32F
    ("float32", 3): 0x8815,  # GL_RGB32F
    ("float32", 4): 0x8814,  # GL_RGBA32F
}
# Bounds checked before anything is read or allocated: far above what the bake writes (a final
# cube is 512 px, 13 MB), far below what would exhaust a viewer's memory.
MAX_FILE_BYTES = 256 << 20
MAX_SIZE = 8192


class KTX2Error(ValueError):
    """A KTX2 file that cannot be used: str() is 'path: problem' on one line."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path}: {problem}")


@dataclass
class Ktx2Image:
    vk_format: int
    width: int
    height: int
    levels: list[np.ndarray]  # level 0 first, each (faces, h, w, channels)
    key_values: dict[str, bytes] = field(default_factory=dict)

    @property
    def faces(self) -> int:
        return self.levels[0].shape[0]

    @property
    def is_cubemap(self) -> bool:
        return self.faces == 6


def _parse_kvd(raw: bytes) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    pos = 0
    while pos + 4 <= len(raw):
        (length,) = struct.unpack_from("<I", raw, pos)
        key, _, value = raw[pos + 4 : pos + 4 + length].partition(b"\0")
        out[key.decode(errors="replace")] = value
        pos += 4 + length + (-length % 4)
    return out


def read_ktx2(path: Path | str) -> Ktx2Image:
    """Parse a KTX2 file into numpy levels; raises KTX2Error naming the file and the problem."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:  # checked before reading: a huge file never reaches memory
            raise KTX2Error(path, f"file is {size} bytes, more than the {MAX_FILE_BYTES} allowed")
        raw = path.read_bytes()
    except OSError as exc:
        raise KTX2Error(path, f"cannot read ({exc.strerror})") from None
    if len(raw) < HEADER.size or raw[:12] != IDENTIFIER:
        raise KTX2Error(path, "not a KTX2 file (bad identifier)")
    fields = HEADER.unpack_from(raw)
    vk_format, type_size, width, height, depth, layers, faces, n, scheme = fields[1:10]
    dfd_offset, dfd_length, kvd_offset, kvd_length = fields[10:14]
    if vk_format not in FORMATS:
        raise KTX2Error(path, f"vkFormat {vk_format} is not an uncompressed float format")
    if scheme != 0:
        raise KTX2Error(path, f"supercompression scheme {scheme} is not supported")
    if depth > 1 or layers > 1 or faces not in (1, 6):
        raise KTX2Error(path, f"unsupported shape: depth {depth}, layers {layers}, faces {faces}")
    dtype_name, channels = FORMATS[vk_format]
    dtype = np.dtype(dtype_name)
    if type_size != dtype.itemsize:
        raise KTX2Error(path, f"typeSize {type_size} does not match vkFormat {vk_format}")
    if dfd_length < 28 or dfd_offset + dfd_length > len(raw):
        raise KTX2Error(path, "missing or truncated data format descriptor")
    n = max(n, 1)
    if width < 1 or height < 1 or n > max(width, height).bit_length():
        raise KTX2Error(path, f"bad size {width}x{height} with {n} levels")
    if max(width, height) > MAX_SIZE:
        raise KTX2Error(path, f"size {width}x{height} is larger than {MAX_SIZE}")
    if faces == 6 and width != height:
        raise KTX2Error(path, f"cube map faces are {width}x{height}, not square")
    if HEADER.size + n * LEVEL.size > len(raw):
        raise KTX2Error(path, "truncated level index")
    if kvd_length and kvd_offset + kvd_length > len(raw):
        raise KTX2Error(path, "truncated key/value data")
    levels = []
    for i in range(n):
        off, length, _ = LEVEL.unpack_from(raw, HEADER.size + i * LEVEL.size)
        h, w = max(height >> i, 1), max(width >> i, 1)
        want = faces * h * w * channels * dtype.itemsize
        if length != want or off + length > len(raw):
            problem = (
                "runs past the end of the file" if off + length > len(raw) else "has the wrong size"
            )
            raise KTX2Error(path, f"level {i} {problem} ({length} bytes at {off}, want {want})")
        data = np.frombuffer(raw, dtype=dtype, count=want // dtype.itemsize, offset=off)
        levels.append(data.reshape(faces, h, w, channels).copy())
    kv = _parse_kvd(raw[kvd_offset : kvd_offset + kvd_length]) if kvd_length else {}
    return Ktx2Image(vk_format, width, height, levels, kv)


_U, _I = ctypes.c_uint, ctypes.c_int


def _check_cube_levels(levels: list[np.ndarray], source: str) -> None:
    """Every level (6, s >> i, s >> i, C) of one float dtype, so the upload below reads exactly
    the bytes each array holds (GL reads s*s texels per face, whatever the array's shape)."""
    if not levels:
        raise KTX2Error(source, "cube map has no levels")
    first = levels[0]
    if first.ndim != 4 or first.shape[0] != 6 or first.shape[1] != first.shape[2]:
        raise KTX2Error(source, f"cube map level 0 is {first.shape}, not (6, s, s, channels)")
    size, channels, dtype_name = first.shape[1], first.shape[3], first.dtype.name
    if channels not in _GL_FORMAT or dtype_name not in _GL_TYPE:
        raise KTX2Error(source, f"cube map texels are {channels} x {dtype_name}")
    if not 1 <= size <= MAX_SIZE or len(levels) > size.bit_length():
        raise KTX2Error(source, f"cube map of size {size} with {len(levels)} levels")
    for i, data in enumerate(levels):
        s = max(size >> i, 1)
        if data.shape != (6, s, s, channels) or data.dtype != first.dtype:
            raise KTX2Error(
                source, f"cube map level {i} is {data.shape} {data.dtype}, want (6, {s}, {s}, …)"
            )


def upload_cube_levels(
    ctx: moderngl.Context, levels: list[np.ndarray], source: Path | str = "cube map levels"
) -> moderngl.TextureCube:
    """A TextureCube holding levels (level 0 first, each (6, s, s, C) float16/32), trilinear.

    Raises KTX2Error naming `source` for levels of the wrong shape (before any GL call) and for
    a GL error after any level's upload.
    """
    _check_cube_levels(levels, str(source))
    first = levels[0]
    size, channels, dtype_name = first.shape[1], first.shape[3], first.dtype.name
    pending = ctx.error  # reading clears it: an earlier call's error is not this file's
    if pending != "GL_NO_ERROR":
        log.warning("OpenGL error %s was pending before uploading %s", pending, source)
    tex = ctx.texture_cube((size, size), channels, dtype=_DTYPE[dtype_name])
    # Each level specified with its data (glTexImage2D), not allocated by build_mipmaps: that
    # would also generate mips only to overwrite them, and llvmpipe compiles its mipmap blit
    # on first use (about 0.1 s of a start-up or of `seacabin-bake env`).
    tex_image = gl_function(ctx, "glTexImage2D", [_U, _I, _I, _I, _I, _I, _U, _U, ctypes.c_void_p])
    parameter = gl_function(ctx, "glTextureParameteri", [_U, _U, _I])
    bind_buffer = gl_function(ctx, "glBindBuffer", [_U, _U])
    pixel_store = gl_function(ctx, "glPixelStorei", [_U, _I])
    bind_buffer(0x88EC, 0)  # GL_PIXEL_UNPACK_BUFFER: read from client memory
    pixel_store(0x0CF5, 1)  # GL_UNPACK_ALIGNMENT: rows are tightly packed
    tex.use(0)  # glTexImage2D specifies the texture bound to the active unit
    for level, data in enumerate(levels):
        s = data.shape[1]
        data = np.ascontiguousarray(data)
        for face in range(6):
            tex_image(
                0x8515 + face,  # GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, in KTX2/GL order
                level,
                _GL_INTERNAL[dtype_name, channels],
                s,
                s,
                0,
                _GL_FORMAT[channels],
                _GL_TYPE[dtype_name],
                data[face].ctypes.data,
            )
        err = ctx.error
        if err != "GL_NO_ERROR":
            tex.release()
            raise KTX2Error(source, f"OpenGL error {err} uploading cube map level {level}")
    parameter(tex.glo, 0x813C, 0)  # GL_TEXTURE_BASE_LEVEL
    parameter(tex.glo, 0x813D, len(levels) - 1)  # GL_TEXTURE_MAX_LEVEL: the levels given
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    ctx.enable_direct(GL_TEXTURE_CUBE_MAP_SEAMLESS)  # filter across face edges
    return tex


def _check_finite(image: Ktx2Image, path: Path | str) -> None:
    for i, level in enumerate(image.levels):
        if not np.isfinite(level).all():
            raise KTX2Error(path, f"level {i} holds NaN or infinite values")


def load_cubemap(ctx: moderngl.Context, path: Path | str) -> moderngl.TextureCube:
    """A baked KTX2 cube map (prefiltered specular, irradiance, sky) with all its mips."""
    image = read_ktx2(path)
    if not image.is_cubemap:
        raise KTX2Error(path, "not a cube map (faceCount is not 6)")
    _check_finite(image, path)
    return upload_cube_levels(ctx, image.levels, path)


def load_lut(ctx: moderngl.Context, path: Path | str) -> moderngl.Texture:
    """The split-sum LUT: u = N.V, v = roughness, RG = (A, B); bilinear, clamped to edge."""
    image = read_ktx2(path)
    if image.is_cubemap or len(image.levels) != 1:
        raise KTX2Error(path, "not a one-level 2D texture")
    _check_finite(image, path)
    data = image.levels[0][0]

    def finish(tex: moderngl.Texture) -> None:
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = False

    size, channels, dtype = (image.width, image.height), data.shape[2], _DTYPE[data.dtype.name]
    try:
        return upload_texture_2d(ctx, path, size, channels, data.tobytes(), finish, dtype=dtype)
    except BakedSetError as exc:
        raise KTX2Error(path, exc.problem) from None
