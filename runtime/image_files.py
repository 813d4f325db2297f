"""Reading the baked set's EXR and PNG files with their size checked from the header first.

A damaged or hostile file can claim any size in a few bytes: an 865 KB EXR decoded to 3.3 GB,
a 17 KB PNG to 2.1 GB. So the header is read alone, its size compared with what the manifest
says and with a cap, and only then is the image decoded; float images must hold only finite
values. Every failure is a BakedSetError naming the file.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from PIL import Image

from .bakeset import BakedSetError
from .image_read import ImageReadError, read_float_image

MAX_SIDE = 16384
# Decoded bytes allowed for one image: the largest the bake writes is a 4096^2 RGBA8 texture
# (64 MiB) or a 2048^2 float32 shadow map (16 MiB); the viewer's whole budget is 1 GiB.
MAX_DECODED_BYTES = 128 << 20


def _check_size(path: Path, what: str, width: int, height: int, bytes_per_pixel: int) -> None:
    if width < 1 or height < 1 or max(width, height) > MAX_SIDE:
        raise BakedSetError(path, f"{what} is {width}x{height}, outside 1..{MAX_SIDE}")
    if width * height * bytes_per_pixel > MAX_DECODED_BYTES:
        raise BakedSetError(
            path, f"{what} is {width}x{height}, more than {MAX_DECODED_BYTES >> 20} MiB decoded"
        )


def read_exr(
    path: Path, what: str, size: tuple[int, int] | None = None, channels: int = 1
) -> np.ndarray:
    """(H, W, C) float32 of a float EXR with at least `channels` channels and, when given,
    size = (width, height), both checked before decoding; every value finite."""
    try:
        # The side limit first (a header claiming 1 x 10^9 is refused whatever its channels).
        pixels = read_float_image(path, what, size, channels, MAX_DECODED_BYTES, MAX_SIDE)
    except ImageReadError as exc:
        raise BakedSetError(exc.path, exc.problem) from None
    if not np.isfinite(pixels).all():
        raise BakedSetError(path, f"{what} holds NaN or infinite values")
    return pixels


def check_image_header(path: Path, what: str = "texture") -> tuple[int, int]:
    """(width, height) of an 8-bit image from its header alone, within read_rgba8's limits
    (for tools that hand the file to another decoder)."""
    return _read_8bit(path, what, decode=False)


def read_rgba8(path: Path, what: str = "texture") -> Image.Image:
    """An 8-bit image as RGBA, its size checked from the header before it is decoded."""
    return _read_8bit(path, what, decode=True)


def _read_8bit(path: Path, what: str, decode: bool):
    try:
        with warnings.catch_warnings():
            # PIL warns from 89 Mpx; our cap refuses far less, with its own one line.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as image:  # reads the header only
                _check_size(path, what, image.width, image.height, 4)
                return image.convert("RGBA") if decode else image.size
    except Image.DecompressionBombError:  # PIL's own cap, above ours: a header claiming more
        raise BakedSetError(path, f"{what} claims more than {MAX_SIDE}^2 pixels") from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise BakedSetError(path, f"{what} cannot be read ({exc})") from None
