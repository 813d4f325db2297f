"""A step's cache key covers the code it is made of, found by reading the code: an edit to a
file format writer, a shader include or a Blender helper changes the key of exactly the steps
whose outputs that file shapes (the others stay cached).

Checked in a copy of the repository's code (no Blender, no GL: keys only). The expected sets
are read off the code by hand: bake/formats/exr.py writes the sky and probe panoramas, the
shadow map and the ocean spectrum; brdf.glsl is included by the LUT and prefilter shaders;
blender_scripts/markers.py is imported by the markers reader and the scene exporter."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from seacabin.bake.code_deps import step_sources
from seacabin.bake.pipeline import STEP_NAMES, code_hash

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def repo(tmp_path) -> Path:
    for folder in ("bake", "runtime", "blender_scripts"):
        shutil.copytree(
            ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__")
        )
    return tmp_path


def _keys(root: Path) -> dict[str, str]:
    return {name: code_hash(root / "bake" / "steps" / f"{name}.py", root) for name in STEP_NAMES}


def _changed_by(root: Path, rel: str, edit: str) -> set[str]:
    before = _keys(root)
    path = root / rel
    path.write_text(path.read_text() + edit)
    after = _keys(root)
    return {name for name in STEP_NAMES if before[name] != after[name]}


@pytest.mark.parametrize(
    "rel, edit, steps",
    [
        ("bake/formats/exr.py", "\n# an edit\n", {"shadow", "ocean", "sky", "probes", "lightmap"}),
        ("runtime/shaders/brdf.glsl", "\n// an edit\n", {"brdf_lut", "ibl"}),
        ("blender_scripts/markers.py", "\n# an edit\n", {"markers", "scene"}),
        (
            "blender_scripts/job.py",
            "\n# an edit\n",
            {"markers", "scene", "sky", "probes", "lightmap"},
        ),
        ("runtime/mathutil.py", "\n# an edit\n", {"shadow"}),
        ("runtime/ibl_textures.py", "\n# an edit\n", {"brdf_lut", "ibl"}),
    ],
)
def test_an_edit_reruns_exactly_the_steps_it_shapes(repo, rel, edit, steps):
    assert _changed_by(repo, rel, edit) == steps


def test_an_unused_module_reruns_nothing(repo):
    """The viewer's own modules shape no bake output."""
    assert _changed_by(repo, "runtime/viewer.py", "\n# an edit\n") == set()


def test_sources_are_repository_files(repo):
    for name in STEP_NAMES:
        files = step_sources(repo / "bake" / "steps" / f"{name}.py", repo)
        assert Path("bake/steps", f"{name}.py") in files
        assert all((repo / f).is_file() for f in files)
    shadow = step_sources(repo / "bake" / "steps" / "shadow.py", repo)
    assert Path("runtime/shaders/shadow_depth.glsl") in shadow  # named as a string constant
