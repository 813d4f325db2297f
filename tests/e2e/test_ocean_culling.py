"""The ocean's tile culling (runtime/ocean/tiles.py OceanTiles.upload, fast paths): the
displacement bound (runtime/ocean OceanSpectrum.displacement_bound) against the displaced
fields themselves, numpy's FFT of a baked spectrum at many times (no vertex moves farther);
and on the real cabin, every preset (the mirror's reflected view included) drawn with the
culling against the same frame drawing every tile: equal, while the culling leaves tiles out."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.culling import frustum_planes
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.mathutil import look_at, perspective
from seacabin.runtime.ocean.fft_cpu import fields_at
from seacabin.runtime.ocean.tiles import OceanTiles, TileLayout, stitched_lattice
from seacabin.runtime.renderer import camera_from_preset
from tests.runtime.test_ocean_fft import baked

SIZE = (640, 360)


@pytest.mark.parametrize("choppiness", [0.5, 1.3])
def test_no_vertex_moves_farther_than_the_bound(choppiness):
    spectrum = baked(n=32, seed=4, choppiness=choppiness)
    across, up = spectrum.displacement_bound()
    seen = np.zeros(3)
    for t in np.linspace(0.0, 40.0, 17):
        disp = fields_at(spectrum, float(t)).displacement[..., :3].astype(np.float64)
        seen = np.maximum(seen, np.abs(disp).max(axis=(1, 2)).sum(axis=0))  # cascades add
    assert seen[0] <= across and seen[2] <= across and seen[1] <= up
    assert up < 20 * seen[1]  # a bound, not a shrug


def test_every_tile_with_a_vertex_in_view_is_kept(module_ctx):
    """For cameras looking every way, each tile with a stitched lattice point (undisplaced, at
    sea level) inside the frustum is among those uploaded; and some tiles are left out."""
    module_ctx.__enter__()
    tiles = OceanTiles(module_ctx, TileLayout(quads=8, unit=0.5, levels=5))
    rng = np.random.default_rng(11)
    left_out = 0
    for _ in range(24):
        eye = np.array([rng.uniform(-30, 30), rng.uniform(0.5, 8.0), rng.uniform(-30, 30)])
        target = eye + rng.normal(size=3) * np.array([1.0, 0.3, 1.0])
        camera = perspective(np.radians(rng.uniform(30, 90)), 1.6, 0.1, 500.0)
        planes = frustum_planes(camera @ look_at(eye, target, (0.0, 1.0, 0.0)))
        tiles.follow(eye[[0, 2]])
        kept = tiles.upload(planes, 0.0, (0.0, 0.0))
        uploaded = np.frombuffer(tiles.instance_buffer.read(), np.int32)[: 4 * kept]
        uploaded = {tuple(row) for row in uploaded.reshape(-1, 4)}
        points = stitched_lattice(tiles.tiles, 8).astype(np.float64) * 0.5  # (T, V, 2) metres
        world = np.stack([points[..., 0], np.zeros(points.shape[:2]), points[..., 1]], -1)
        inside = (world @ planes[:, :3].T + planes[:, 3] >= 0.0).all(-1).any(-1)  # (T,)
        for row, seen in zip(tiles.tiles, inside, strict=True):
            assert not seen or tuple(row) in uploaded, (eye, target, row)
        left_out += len(tiles.tiles) - kept
    tiles.release()
    assert left_out > 0


@pytest.mark.slow
def test_culled_tiles_leave_every_frame_as_it_is(baked_cabin, module_ctx, monkeypatch):
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    cameras = {n: camera_from_preset(p, SIZE[0] / SIZE[1]) for n, p in view.scene.cameras.items()}
    drawn, total = [], []
    upload = OceanTiles.upload

    def counting(self, planes, level, bound):
        count = upload(self, planes, level, bound)
        drawn.append(count)
        total.append(len(self.tiles))
        return count

    monkeypatch.setattr(OceanTiles, "upload", counting)
    culled = {
        n: render_image(view.renderer, view.output, c, Settings()) for n, c in cameras.items()
    }
    assert sum(drawn) < sum(total)  # tiles were left out
    monkeypatch.setattr(OceanTiles, "upload", lambda self, planes, *a: upload(self, None, *a))
    for name, camera in cameras.items():
        every = render_image(view.renderer, view.output, camera, Settings())
        assert np.array_equal(culled[name], every), f"{name}: culling tiles changed the picture"
