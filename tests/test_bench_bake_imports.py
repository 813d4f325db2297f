"""bench/bench_bake.py times the pipeline of the tree it is given, not the repository's own:
the editable install maps `seacabin` to this checkout, so a copied tree must be imported
through a package of its own."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from bench.bench_bake import _importable

# pyproject.toml, and the package name the pipeline imports its own modules by
LAYOUTS = {
    "seacabin names": (
        '[tool.setuptools.package-dir]\n"seacabin.bake" = "bake"\n',
        "seacabin.bake",
    ),
    "top-level bake": ("[project]\nname = 'old'\n", "bake"),
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_the_bake_imports_the_given_trees_pipeline(tmp_path, layout):
    tree = tmp_path / "tree"
    for folder in ("bake", "runtime", "blender_scripts"):
        (tree / folder).mkdir(parents=True)
        (tree / folder / "__init__.py").write_text("")
    pyproject, package = LAYOUTS[layout]
    (tree / "pyproject.toml").write_text(pyproject)
    (tree / "bake" / "steps.py").write_text("")
    (tree / "bake" / "pipeline.py").write_text(f"from {package} import steps\n")
    path, module = _importable(tree, tmp_path / "imports")
    probe = f"import importlib; print(importlib.import_module({module!r}).steps.__file__)"
    proc = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=tree,
        env=dict(os.environ, PYTHONPATH=str(path)),
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).resolve() == (tree / "bake" / "steps.py").resolve()
