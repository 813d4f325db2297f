"""The one float image reader (EXR, HDR) for both halves, through OpenImageIO.

The header is read alone first: a damaged or hostile file can claim any size in a few bytes, so
its size is checked (against what the caller expects and against a cap) before anything is
decoded. runtime/image_files.py applies the baked set's rules on top (its cap, finite values).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ImageReadError(OSError):
    """An image that cannot be read: `.path` and `.problem` (one line)."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path, self.problem = Path(path), " ".join(str(problem).split())
        super().__init__(f"{self.path}: {self.problem}")


def read_float_image(
    path: Path | str,
    what: str = "image",
    size: tuple[int, int] | None = None,
    channels: int = 1,
    max_bytes: int | None = None,
    max_side: int | None = None,
) -> np.ndarray:
    """(H, W, C) float32, top row first, as the file stores it. `size` = (width, height) and
    at least `channels` channels are required when given; `max_bytes` caps the decoded size
    and `max_side` each side."""
    import OpenImageIO as oiio  # imported here: the viewer needs it only for EXRs

    path = Path(path)
    if not path.is_file():
        raise ImageReadError(path, "file not found")
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise ImageReadError(path, f"{what} cannot be read ({oiio.geterror()})")
    try:
        spec = image.spec()
        w, h, c = spec.width, spec.height, spec.nchannels
        if size is not None and (w, h) != tuple(size):
            raise ImageReadError(path, f"{what} is {w}x{h}, the manifest says {size[0]}x{size[1]}")
        if c < channels:
            raise ImageReadError(path, f"{what} has {c} channels, want {channels}")
        if w < 1 or h < 1 or (max_side is not None and max(w, h) > max_side):
            raise ImageReadError(path, f"{what} is {w}x{h}, outside 1..{max_side or 'any'}")
        if max_bytes is not None and w * h * 4 * c > max_bytes:
            raise ImageReadError(
                path, f"{what} is {w}x{h}, more than {max_bytes >> 20} MiB decoded"
            )
        pixels = image.read_image(format=oiio.FLOAT)
    finally:
        image.close()
    if pixels is None or np.size(pixels) == 0:
        raise ImageReadError(path, f"{what} cannot be decoded ({oiio.geterror()})")
    return np.asarray(pixels, np.float32).reshape(h, w, c)
