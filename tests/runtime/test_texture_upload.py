"""Every 2D texture upload of the viewer is checked and named by its file (runtime.gl.
upload_texture_2d): a GL error raised by the upload itself is blamed on that file (one line,
exit 2), never on the next texture or on the first draw, and an image wider than the GL's
GL_MAX_TEXTURE_SIZE is refused before anything is allocated.

The GL error is a real one: the upload is followed by a call GL rejects (glEnable of no
capability: GL_INVALID_ENUM), exactly for the upload of the file under test, picked by its
size or format. The size limit is lowered for the test, since the image reader's own side cap
equals llvmpipe's GL_MAX_TEXTURE_SIZE (16384) and no real image can pass one and fail the other.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import moderngl
import pytest
from PIL import Image

from seacabin.runtime import cli, headless
from seacabin.runtime import gl as runtime_gl
from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.gl_raw import RawGL
from seacabin.runtime.scene import Scene

from . import lightmap_scene
from .lightmap_scene import MAP, rehash

NORMAL_SIDE = 16  # the normal map made smaller than any other texture, to single it out


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    root = lightmap_scene.build(tmp_path_factory.mktemp("upload") / "shading")
    normal = Image.open(root / "normal.png").resize((NORMAL_SIDE, NORMAL_SIDE), Image.NEAREST)
    normal.save(root / "normal.png")
    rehash(root, "normal.png")
    return root


@pytest.fixture
def baked(built, tmp_path) -> Path:
    root = tmp_path / "shading"
    shutil.copytree(built, root)
    return root


def _fail_upload(monkeypatch, ctx: moderngl.Context, planted) -> None:
    """Leave a GL error right after each ctx.texture(...) call for which planted(...) holds."""
    real = moderngl.Context.texture
    raw = RawGL(ctx)

    def texture(self, size, components, data=None, **kwargs):
        tex = real(self, size, components, data, **kwargs)
        if planted(size, components, kwargs):
            raw.Enable(0xFFFF)  # not a capability: GL_INVALID_ENUM
        return tex

    monkeypatch.setattr(moderngl.Context, "texture", texture)


@pytest.mark.parametrize(
    "name, planted",
    [
        ("normal.png", lambda size, c, kw: size == (NORMAL_SIDE, NORMAL_SIDE)),
        (MAP, lambda size, c, kw: kw.get("dtype") == "f4" and c == 3),
        ("ibl/brdf_lut.ktx2", lambda size, c, kw: c == 2),
    ],
)
def test_a_gl_error_in_an_upload_names_that_file(gl_ctx, baked, monkeypatch, name, planted):
    _fail_upload(monkeypatch, gl_ctx, planted)
    with pytest.raises(BakedSetError) as info:
        Scene(gl_ctx, BakedSet(baked))
    assert info.value.path.name == Path(name).name, str(info.value)
    assert "texture upload failed (GL_INVALID_ENUM)" in info.value.problem
    assert gl_ctx.error == "GL_NO_ERROR", "the error was read, not left for the next call"


def test_the_viewer_reports_a_failed_upload_in_one_line(gl_ctx, baked, monkeypatch, capsys):
    _fail_upload(monkeypatch, gl_ctx, lambda size, c, kw: size == (NORMAL_SIDE, NORMAL_SIDE))
    monkeypatch.setattr(headless, "create_headless_context", lambda require=450: gl_ctx)
    out = baked.parent / "out.png"
    rc = cli.main(["--baked", str(baked), "--render", str(out), "--size", "64x48"])
    assert rc == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and err[0].startswith("seacabin-view: error: ")
    assert "normal.png" in err[0] and "GL_INVALID_ENUM" in err[0]
    assert not out.exists()


def test_an_image_above_gl_max_texture_size_is_refused(gl_ctx, baked, monkeypatch):
    calls = []
    real = moderngl.Context.texture
    monkeypatch.setattr(
        moderngl.Context, "texture", lambda self, *a, **kw: calls.append(a) or real(self, *a, **kw)
    )
    monkeypatch.setattr(runtime_gl, "max_texture_size", lambda ctx: 48)  # 64 px textures
    with pytest.raises(BakedSetError) as info:
        Scene(gl_ctx, BakedSet(baked))
    # The first texture loaded is the LUT (ibl/brdf_lut.ktx2, 64 x 64).
    assert info.value.path == baked / "ibl" / "brdf_lut.ktx2", str(info.value)
    assert "64x64, above this GPU's GL_MAX_TEXTURE_SIZE 48" in info.value.problem
    assert all(a[0] != (64, 64) for a in calls), "the oversized image reached the GL"
