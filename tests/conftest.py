"""Shared fixtures: a GL context that fails any test leaving a GL error, and baked fixtures."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests: in CI the same examples on every run and no example database, so nothing a
# checkout holds (.hypothesis/) can change a result; locally new examples each run, and a
# failing one is replayed from the database until it is fixed.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.fixture(scope="module")
def module_ctx():
    """A headless context of the test module's own: no GL object or state of another module
    (or of an in-process bake, which makes and releases contexts of its own) can reach it.

    moderngl issues every call on whichever context is current, so a fixture that creates GL
    objects on it must make it current first (`module_ctx.__enter__()`); creating it does.
    """
    from seacabin.runtime.gl import create_headless_context

    ctx = create_headless_context()
    ctx.sentinel_fbo = ctx.simple_framebuffer((4, 4))  # bound between tests
    yield ctx
    ctx.release()


@pytest.fixture
def gl_ctx(module_ctx):
    """The module's headless context, current; the test fails if it leaves a GL error behind."""
    import moderngl

    ctx = module_ctx
    ctx.__enter__()  # current again after anything that ran before (a bake, another context)
    before = ctx.error  # reading the error also clears it
    assert before == "GL_NO_ERROR", f"an OpenGL error was pending before the test: {before}"
    # A test may have released the framebuffer it left bound; start each test on a live one.
    ctx.sentinel_fbo.use()
    yield ctx
    err = ctx.error
    ctx.disable(moderngl.BLEND | moderngl.CULL_FACE | moderngl.DEPTH_TEST)
    assert err == "GL_NO_ERROR", f"the test left an OpenGL error: {err}"


def build_fixture_blend(out: Path, *flags: str, script: str = "build_test_scene.py") -> Path:
    """Run a fixture builder in a child Python (bpy) process."""
    cmd = [sys.executable, str(FIXTURES / script), str(out), *flags]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


@pytest.fixture(scope="session")
def test_blend(tmp_path_factory) -> Path:
    """The sphere-on-a-plane test scene as a .blend."""
    return build_fixture_blend(tmp_path_factory.mktemp("blend") / "test.blend")


@pytest.fixture(scope="session")
def baked_test_scene(test_blend, tmp_path_factory) -> Path:
    """The test scene baked with the preview profile; returns baked/<scene>/.

    SEACABIN_TEST_SCENE=DIR/test reuses a baked set instead (quick local iterations)."""
    from seacabin.bake.pipeline import bake

    if os.environ.get("SEACABIN_TEST_SCENE"):
        return Path(os.environ["SEACABIN_TEST_SCENE"])
    root = tmp_path_factory.mktemp("baked")
    bake(test_blend, root, profile="preview")
    return root / "test"


@pytest.fixture(scope="session")
def baked_cabin(tmp_path_factory) -> Path:
    """The real cabin baked with the preview profile (minutes; shared by every e2e test).

    SEACABIN_TEST_CABIN=baked/cabin reuses a baked set instead (for quick local iterations).
    """
    import os

    from seacabin.bake.pipeline import bake

    if os.environ.get("SEACABIN_TEST_CABIN"):
        return Path(os.environ["SEACABIN_TEST_CABIN"])
    blend = ROOT / "assets_src" / "cabin.blend"
    root = tmp_path_factory.mktemp("baked_cabin")
    bake(blend, root, profile="preview")
    return root / "cabin"
