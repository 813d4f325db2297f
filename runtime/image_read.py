"""The one float image reader (EXR, HDR) for both halves, through OpenImageIO."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ImageReadError(OSError):
    """An image that cannot be read: `.path` and `.problem` (one line)."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path, self.problem = Path(path), " ".join(str(problem).split())
        super().__init__(f"{self.path}: {self.problem}")


def read_float_image(path: Path | str) -> np.ndarray:
    """(H, W, C) float32, top row first, as the file stores it."""
    import OpenImageIO as oiio  # imported here: the viewer needs it only for EXRs

    path = Path(path)
    if not path.is_file():
        raise ImageReadError(path, "file not found")
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise ImageReadError(path, f"cannot open the image ({oiio.geterror()})")
    try:
        pixels = image.read_image(format=oiio.FLOAT)
    finally:
        image.close()
    if pixels is None or np.size(pixels) == 0:
        raise ImageReadError(path, f"cannot read the pixels ({oiio.geterror()})")
    pixels = np.asarray(pixels, dtype=np.float32)
    return pixels if pixels.ndim == 3 else pixels[..., None]
