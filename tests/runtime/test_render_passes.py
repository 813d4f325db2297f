"""The renderer's passes share one interface (runtime.passes.RenderPass), in drawing order, and
the GPU timers attach to that list by the passes' names; no pass imports the renderer."""

from __future__ import annotations

import ast
from pathlib import Path

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.gpu_timers import PassTimers
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.renderer import camera_from_preset

PASSES = Path(__file__).resolve().parents[2] / "runtime" / "passes"


def test_passes_in_order_and_timed_by_name(baked_test_scene, gl_ctx):
    view = open_view(BakedSet(baked_test_scene), (64, 36), gl_ctx)
    passes = view.renderer.passes
    assert [p.name for p in passes] == ["pbr", "sky", "ocean", "mirror", "post"]
    for p in passes:
        assert all(callable(getattr(p, m)) for m in ("prepare", "draw", "release"))
    timers = PassTimers(gl_ctx)
    assert timers.instrument(passes) == ["pbr", "sky", "ocean", "mirror", "post"]
    camera = next(iter(view.scene.cameras.values()))
    render_image(view.renderer, view.output, camera_from_preset(camera, 64 / 36), Settings())
    timers.flush()
    assert {"pbr", "sky", "ocean", "post"} <= set(timers.results())
    view.renderer.release()


def test_no_pass_imports_the_renderer():
    for path in PASSES.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                assert node.module not in ("renderer", "seacabin.runtime.renderer"), path


def test_passes_get_their_pieces_not_the_scene():
    """The scene loads; a pass draws with what it is handed and never reads the baked set."""
    for path in PASSES.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                names = {alias.name for alias in node.names}
                assert not names & {"Scene", "BakedSet", "load_shadow_map", "load_ocean"}, path
            if isinstance(node, ast.Attribute):
                assert node.attr not in ("bakeset", "scene"), f"{path}: .{node.attr}"
