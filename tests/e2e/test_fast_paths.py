"""The fast paths keep the picture: every camera preset of the cabin drawn with culling, the
lamp masks, the shadow bounds and deferred shading (Settings.fast_paths, the default) against
the same frame with them off, which draws every primitive forward with every lamp. Mean
FLIP < 0.01 per preset; and for the test to mean anything, some primitive is culled and some
draw loses a lamp in at least one preset."""

from __future__ import annotations

from dataclasses import replace

import flip_evaluator
import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.culling import box_outside_planes, frustum_planes
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.renderer import camera_from_preset

SIZE = (640, 360)
FLIP_LIMIT = 0.01


@pytest.mark.slow
def test_fast_paths_keep_every_preset(baked_cabin, module_ctx, tmp_path):
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    pbr = view.renderer.pbr
    culled = masked = 0
    report = []
    for name, preset in view.scene.cameras.items():
        camera = camera_from_preset(preset, SIZE[0] / SIZE[1])
        fast = render_image(view.renderer, view.output, camera, Settings())
        slow = replace(Settings(), fast_paths=False)
        full = render_image(view.renderer, view.output, camera, slow)
        to_float = [im.astype(np.float32) / 255.0 for im in (full, fast)]
        mean_flip = float(flip_evaluator.evaluate(*to_float, "LDR")[1])
        planes = frustum_planes(camera.view_proj)
        out = [box_outside_planes(planes, *p.bounds) for p in view.scene.primitives]
        lamps = pbr.lamp_masks[True]
        lost = [m != pbr.all_lamps for m, o in zip(lamps, out, strict=True) if not o]
        culled += sum(out)
        masked += sum(lost)
        report.append(f"{name}: FLIP {mean_flip:.5f}, culled {sum(out)}, lamp-masked {sum(lost)}")
        assert mean_flip < FLIP_LIMIT, "\n".join(report)
    print("\n".join(report))  # noqa: T201 - shown with pytest -s
    assert culled > 0 and masked > 0, "nothing was culled: the comparison tests nothing"
