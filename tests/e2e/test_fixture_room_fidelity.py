"""The viewer's frame of a small fixture room against Cycles rendering the same .blend.

tests/fixtures/build_fixture_room.py: a window letting the sun in, a point lamp inside an open
tube shade, an emissive panel, the room's corners. The whole pipeline bakes it (preview
profile) and bake/fidelity.py compares the viewer at 160x90 with Cycles (32 samples,
OpenImageDenoise, Khronos PBR Neutral on both sides) by mean FLIP (LDR).

Measured on Mesa llvmpipe: 0.196 with every effect on; 0.356 with the lightmap switched off
(the probe's SH9 then carries all diffuse indirect light: the bright patch's bounce and the
lamp's light off the ceiling land in the wrong places), 0.338 with the lamp's shadow cube
switched off (its light then leaks through the shade's wall onto walls and floor) and 0.295
with the shader ignoring the cube (the lamp still left out beyond the cube's reach). The limit
0.25 sits between them. What remains is the preview lightmap's noise and 10 cm texels on the
walls, and the window, where the viewer's FFT ocean stands in for the flat sea plane.
"""

from __future__ import annotations

import pytest

from seacabin.bake.fidelity import Options, run_fidelity
from seacabin.runtime.frame import Settings
from tests.bake.scenes import build_blend

pytestmark = pytest.mark.slow
FLIP_LIMIT = 0.25
OPTIONS = Options(size=(160, 90), samples=32)


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    from seacabin.bake.pipeline import bake

    d = tmp_path_factory.mktemp("fixture_room")
    blend = build_blend("build_fixture_room", d / "room.blend")
    bake(blend, d / "baked", profile="preview")
    return d / "baked" / "room", blend, d / "fidelity"


def test_viewer_matches_cycles(room):
    baked, blend, out = room
    (result,) = run_fidelity(baked, blend, out, OPTIONS)
    assert result.flip <= FLIP_LIMIT, f"mean FLIP {result.flip:.3f} > {FLIP_LIMIT}; see {out}"


def test_fails_without_lamp_shadows(room):
    baked, blend, out = room
    (result,) = run_fidelity(baked, blend, out, OPTIONS, Settings(lamp_shadows=False))
    assert result.flip > FLIP_LIMIT, f"mean FLIP {result.flip:.3f} without lamp shadows"


def test_fails_without_lightmap(room):
    baked, blend, out = room
    (result,) = run_fidelity(baked, blend, out, OPTIONS, Settings(lightmap=False))
    assert result.flip > FLIP_LIMIT, f"mean FLIP {result.flip:.3f} without the lightmap"


def test_no_sky_light_on_the_probe_box_boundary(room):
    """The room's probe box is its interior, so every wall lies on the box's boundary. With the
    sky's irradiance made pure green (SH9 L00 only), a pixel lit by the sky instead of the probe
    shows up green. Only the window's reveal (the wall's 0.1 m thickness around the opening)
    lies outside the box and rightly takes some sky: 53 pixels of 14,400 (0.4%) measured; with
    an exact box test (no fade) 3,337 flip to the sky. Limit: 1% of the surface pixels."""
    import numpy as np

    from seacabin.bake.fidelity import ViewerFrames
    from seacabin.runtime.bakeset import BakedSet

    baked, _, _ = room
    viewer = ViewerFrames(BakedSet(baked), OPTIONS.size, Settings(sky=False, ocean=False))
    try:
        sh = np.zeros((9, 3), "f4")
        sh[0] = (0.0, 200.0, 0.0)
        for program in viewer.renderer.pbr.lighting_programs:  # forward and deferred
            program["u_sky_sh"].write(sh.tobytes())
        frames = viewer.render(next(iter(viewer.scene.cameras)))
    finally:
        viewer.ctx.release()
    rgb = frames["hdr"][frames["surfaces"]]
    green = rgb[:, 1] > 2.0 * (rgb[:, 0] + rgb[:, 2]) + 0.5
    assert frames["surfaces"].sum() > 0.5 * frames["surfaces"].size
    assert green.sum() <= 0.01 * len(rgb), f"{green.sum()} pixels lit by the sky inside the room"
