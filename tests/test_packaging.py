"""The distribution installs one top-level name, `seacabin`, and the code imports only through it.

The repository keeps bake/, runtime/ and blender_scripts/ at its top; pyproject.toml maps them
to seacabin.bake, seacabin.runtime and seacabin.blender_scripts. A bare `import bake` would
still work inside the repository (pytest puts the root on sys.path) and then load a second copy
of every module, so it is refused here; a package folder missing from pyproject's list would be
left out of a wheel.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("bake", "runtime", "blender_scripts")


def _python_files():
    for top in (*FOLDERS, "tests", "bench"):
        yield from (ROOT / top).rglob("*.py")


def test_no_module_imports_a_bare_top_level_name():
    bare = []
    for path in _python_files():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            bare += [
                f"{path.relative_to(ROOT)}:{node.lineno} {n}"
                for n in names
                if n.split(".")[0] in FOLDERS
            ]
    assert not bare, bare


def test_every_package_folder_is_in_the_distribution():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]
    setuptools = config["setuptools"]
    listed = set(setuptools["packages"])
    folders = {
        "seacabin." + ".".join(d.relative_to(ROOT).parts)
        for top in FOLDERS
        for d in [ROOT / top, *(ROOT / top).rglob("*")]
        if d.is_dir() and (d / "__init__.py").is_file()
    }
    assert folders <= listed, sorted(folders - listed)
    assert all(name.startswith("seacabin.") for name in listed)
    assert setuptools["package-dir"] == {f"seacabin.{t}": t for t in FOLDERS}


def test_the_installed_distribution_names_only_seacabin():
    from importlib.metadata import distribution

    top_level = distribution("seacabin").read_text("top_level.txt") or ""
    assert top_level.split() == ["seacabin"]
