"""Renderer.resize keeps a few targets (with their G-buffers) allocated, the largest always:
the window returns to its full size after scaled frames while the camera moves, and that
target must not be allocated again then. A frame drawn on a kept target equals the frame
drawn before on it, and no more than KEPT_TARGETS are alive."""

from __future__ import annotations

import numpy as np

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.renderer import KEPT_TARGETS, camera_from_preset

FULL = (320, 180)


def test_the_full_size_target_outlives_a_run_of_scaled_sizes(baked_test_scene, module_ctx):
    view = open_view(BakedSet(baked_test_scene), FULL, module_ctx)
    renderer = view.renderer
    camera = camera_from_preset(next(iter(view.scene.cameras.values())), FULL[0] / FULL[1])
    full_target = renderer.target
    before = render_image(renderer, view.output, camera, Settings()).astype(int)
    for scale in (0.25, 0.3125, 0.375, 0.4375, 0.5):  # more sizes than are kept
        renderer.resize((int(FULL[0] * scale), int(FULL[1] * scale)))
        render_image(renderer, view.output, camera, Settings())
        assert len(renderer._kept) < KEPT_TARGETS
        assert full_target in renderer._kept.values()
    renderer.resize(FULL)
    assert renderer.target is full_target
    after = render_image(renderer, view.output, camera, Settings()).astype(int)
    assert np.abs(after - before).max() <= 1
    check_gl_error(module_ctx, "after the resizes")
