"""Filling the texels of a baked map that no triangle covers.

Every uncovered texel takes the value of the nearest covered texel (an exact Euclidean
nearest-texel fill, scipy's distance transform), so bilinear filtering and every mip level
sample chart values, never the background. Used for the material maps (step `scene`) and the
lightmap (step `lightmap`).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def pad(plane: np.ndarray, coverage: np.ndarray) -> np.ndarray:
    """Fill uncovered texels of (H, W, C) `plane` with the nearest covered texel's value."""
    if coverage.all():
        return plane
    index = ndimage.distance_transform_edt(~coverage, return_distances=False, return_indices=True)
    return plane[index[0], index[1]]
