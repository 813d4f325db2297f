"""The planted-bug runner (tests/mutants.py) tests the copy it planted the bug in: `import
seacabin.*` there loads the copy's folders, not this checkout's, which the installed
distribution maps the name to. Were it otherwise every planted bug would read "missed"."""

from __future__ import annotations

import subprocess
import sys

from tests.mutants import PACKAGES, ROOT, _copy_tree, _tree_files, copy_env


def test_the_copy_imports_its_own_code(tmp_path):
    files = [f for f in _tree_files(ROOT) if f.split("/")[0] in PACKAGES]
    _copy_tree(ROOT, tmp_path, files)
    probe = (
        "import seacabin.bake.pipeline as p, seacabin.runtime.scene as s\n"
        "print(p.__file__)\nprint(s.__file__)"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=tmp_path,
        env=copy_env(tmp_path),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out and all(str(tmp_path) in path for path in out), out
