"""The PBR pass's deferred shading (runtime/passes/pbr.py, runtime/gbuffer.py) against its
forward shading, on the sphere-on-a-plane test scene: the same lighting code lights the same
values, so every preset's frame must equal the forward frame (Settings.fast_paths off) within
one 8-bit step. The G-buffer must really be the one lit (its surfaces where the frame's are),
and state a panel leaves behind (blending on, as moderngl-window's ImGui renderer does) must
not reach the G-buffer, whose alpha channels are data."""

from __future__ import annotations

from dataclasses import replace

import moderngl
import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.mathutil import look_at
from seacabin.runtime.renderer import camera_from_preset

SIZE = (320, 180)


@pytest.fixture(scope="module")
def view(baked_test_scene, module_ctx):
    return open_view(BakedSet(baked_test_scene), SIZE, module_ctx)


def _cameras(view) -> list[Camera]:
    """The scene's presets, and the first one moved 0.4 m sideways and up (the scene has one)."""
    presets = list(view.scene.cameras.values())
    cameras = [camera_from_preset(p, SIZE[0] / SIZE[1]) for p in presets]
    first = cameras[0]
    eye = first.position + np.array([0.4, 0.4, 0.0])
    target = np.asarray(presets[0].position) + np.asarray(presets[0].forward)
    moved = look_at(eye, target, presets[0].up)
    return [*cameras, Camera(eye, moved, first.proj, first.near, first.far)]


def test_deferred_frames_equal_forward_frames(view):
    forward_settings = replace(Settings(), fast_paths=False)
    for camera in _cameras(view):
        deferred = render_image(view.renderer, view.output, camera, Settings()).astype(int)
        gbuffer = view.renderer.target.gbuffer
        world_ao = np.frombuffer(gbuffer.textures[0].read(), np.float32).reshape(*SIZE[::-1], 4)
        forward = render_image(view.renderer, view.output, camera, forward_settings).astype(int)
        assert np.abs(deferred - forward).max() <= 1
        # The sphere and the plane fill most of each preset; their points lie near the origin.
        surface = world_ao[..., 3] > 0.0
        assert surface.mean() > 0.3
        assert np.abs(world_ao[surface][:, :3]).max() < 50.0


def test_a_leaked_blend_state_leaves_the_frame_as_it_is(view, module_ctx):
    camera = _cameras(view)[0]
    clean = render_image(view.renderer, view.output, camera, Settings()).astype(int)
    other = render_image(view.renderer, view.output, _cameras(view)[-1], Settings())
    assert other.shape == clean.shape  # a frame in between: the G-buffer holds another view
    module_ctx.enable(moderngl.BLEND)
    module_ctx.blend_func = moderngl.DEFAULT_BLENDING
    try:
        leaked = render_image(view.renderer, view.output, camera, Settings()).astype(int)
    finally:
        module_ctx.disable(moderngl.BLEND)
    assert np.abs(leaked - clean).max() <= 1
