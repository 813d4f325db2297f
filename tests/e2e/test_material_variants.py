"""Material variants of the G-buffer pass (runtime/passes/pbr.py MaterialVariant, pbr.glsl):
on the real cabin, every preset drawn with each primitive's variant program against the same
frame with every primitive on the generic program (emission written, occlusion looked up on
its own), which is what the pass drew before it had variants. The variants must leave the
picture exactly as it is; and for the comparison to mean anything the cabin has both
emissive and non-emissive primitives, and ARM-packed ones."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.passes import pbr as pbr_module
from seacabin.runtime.renderer import camera_from_preset

SIZE = (320, 180)


def _frames(view) -> dict[str, np.ndarray]:
    cameras = {n: camera_from_preset(p, SIZE[0] / SIZE[1]) for n, p in view.scene.cameras.items()}
    return {n: render_image(view.renderer, view.output, c, Settings()) for n, c in cameras.items()}


@pytest.mark.slow
def test_variants_draw_what_the_generic_program_draws(baked_cabin, module_ctx, monkeypatch):
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    variants = set(view.renderer.pbr.variants)
    assert {v.emissive for v in variants} == {False, True} and any(v.arm for v in variants)
    frames = _frames(view)
    generic = pbr_module.MaterialVariant(emissive=True, arm=False)
    monkeypatch.setattr(pbr_module.MaterialVariant, "of", classmethod(lambda cls, p: generic))
    reference = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    assert set(reference.renderer.pbr.variants) == {generic}
    for name, want in _frames(reference).items():
        assert np.array_equal(frames[name], want), f"{name}: the variants changed the picture"
