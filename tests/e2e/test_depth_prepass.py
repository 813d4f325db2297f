"""The depth pre-pass of the PBR pass (runtime/passes/pbr.py _depth_prepass) culls back faces,
double-sided materials' too, and the frame is the one a pre-pass of both sides gives: on the
real cabin, every preset (the mirror's reflected view included) against the same frame with
the pre-pass drawing both sides of double-sided materials, as it did before. Where a back face
is the nearest surface (an open mesh, a crack between meshes) the shading pass's depth test
and writes must still find it: the cabin's presets have such pixels at full resolution, so a
shading pass that culled back faces too fails here (tests/mutants.py)."""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.mathutil import gl_bytes
from seacabin.runtime.passes.pbr import PbrPass
from seacabin.runtime.renderer import camera_from_preset

SIZE = (1280, 720)  # the cracks the test needs are a pixel wide


def _both_sides_prepass(self, frame, drawn) -> None:
    """The pre-pass as it was: double-sided materials drawn with both sides."""
    p = self.depth_program
    p["u_view_proj"].write(gl_bytes(frame.camera.view_proj))
    p["u_clip_plane"] = tuple(frame.clip_plane)
    self.raw.ColorMask(0, 0, 0, 0)
    for index in drawn:
        if self.primitives[index].material.double_sided:
            self.ctx.disable(moderngl.CULL_FACE)
        else:
            self.ctx.enable(moderngl.CULL_FACE)
        self.depth_vaos[index].render(moderngl.TRIANGLES)
    self.raw.ColorMask(1, 1, 1, 1)


@pytest.mark.slow
def test_front_faces_prepass_keeps_every_frame(baked_cabin, module_ctx, monkeypatch):
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    cameras = {n: camera_from_preset(p, SIZE[0] / SIZE[1]) for n, p in view.scene.cameras.items()}
    culled = {
        n: render_image(view.renderer, view.output, c, Settings()) for n, c in cameras.items()
    }
    monkeypatch.setattr(PbrPass, "_depth_prepass", _both_sides_prepass)
    for name, camera in cameras.items():
        both = render_image(view.renderer, view.output, camera, Settings())
        assert np.array_equal(culled[name], both), f"{name}: the pre-pass changed the picture"
