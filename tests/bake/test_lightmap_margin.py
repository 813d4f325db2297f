"""The lightmap's bake margin, grown in the parent (bake/steps/lightmap.py extend_margin), is
Blender's EXTEND margin: imbuf's IMB_filter_extend, transcribed here texel by texel as a loop
(source/blender/imbuf/intern/filter.cc), against the vectorized one on random charts."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.bake.steps.lightmap import extend_margin

_WEIGHT = ((1, 2, 1), (2, 0, 2), (1, 2, 1))


def _imb_filter_extend(light: np.ndarray, mask: np.ndarray, passes: int) -> np.ndarray:
    light, mask = light.astype(np.float64), mask.copy()
    h, w = mask.shape
    for _ in range(passes):
        out, out_mask = light.copy(), mask.copy()
        for y in range(h):
            for x in range(w):
                if mask[y, x]:
                    continue
                cross = ((y, x - 1), (y, x + 1), (y - 1, x), (y + 1, x))
                if not any(0 <= v < h and 0 <= u < w and mask[v, u] for v, u in cross):
                    continue
                acc, wsum = np.zeros(3), 0.0
                for i in (-1, 0, 1):
                    for j in (-1, 0, 1):
                        v, u = y + i, x + j
                        if (i or j) and 0 <= v < h and 0 <= u < w and mask[v, u]:
                            acc += _WEIGHT[i + 1][j + 1] * light[v, u]
                            wsum += _WEIGHT[i + 1][j + 1]
                if wsum:
                    out[y, x], out_mask[y, x] = acc / wsum, True
        light, mask = out, out_mask
    return light


@pytest.mark.parametrize(("seed", "fill", "passes"), [(0, 0.05, 2), (1, 0.2, 1), (2, 0.02, 3)])
def test_the_margin_is_blenders_extend_filter(seed, fill, passes):
    rng = np.random.default_rng(seed)
    mask = rng.random((24, 31)) < fill
    light = np.where(mask[..., None], rng.random((24, 31, 3)), 0.0).astype(np.float32)
    got = extend_margin(light, mask, passes)
    want = _imb_filter_extend(light, mask, passes)
    assert np.abs(got - want).max() <= 1e-6
    assert (got[mask] == light[mask]).all()  # covered texels are never touched
