"""The repository files a bake step's code is made of, found by reading the code, not listed.

A step's cache key must change whenever code that shapes its output changes, so the file set
is computed from the step's module:
- every in-repo Python module it imports, transitively (`import` and `from` statements
  anywhere in a file, relative ones included, and the packages' `__init__.py` on the way);
- every GLSL file a module names as a string constant ("shadow_depth.glsl"), with the files
  those shaders `#include`, transitively;
- every Blender child script it runs (`run_blender_script("name", ...)` or
  `CyclesJob("name", ...)`), with that script's own imports; a script in blender_scripts/
  imports its neighbours by bare name (its folder is on sys.path in Blender), so bare names
  resolve there first.
Third-party and standard-library modules are not in the repository and are not followed.
Hand-written over importlib/modulefinder: those execute the code (bpy is not importable in
the pipeline's process) and know nothing of shaders or child scripts.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SHADERS = Path("runtime/shaders")
BLENDER_SCRIPTS = Path("blender_scripts")
# Calls whose first argument names a script in blender_scripts/ that the step runs:
# bake/blender.py runs it at once, bake/cycles_jobs.py's CyclesJob wherever an executor puts it.
RUN_SCRIPT = ("run_blender_script", "CyclesJob")
DISTRIBUTION = "seacabin"  # pyproject.toml maps seacabin.<folder> to <folder>/
_GLSL_NAME = re.compile(r"[\w./-]+\.glsl")
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"', re.M)


def step_sources(step_file: Path, root: Path = REPO) -> tuple[Path, ...]:
    """Every repository file (relative to `root`) the step in `step_file` is made of, sorted."""
    return _closure(Path(step_file).resolve(), Path(root).resolve())


def _closure(start: Path, root: Path) -> tuple[Path, ...]:
    seen: set[Path] = set()
    stack = [start]
    while stack:
        path = stack.pop()
        if path in seen:
            continue
        seen.add(path)
        if path.suffix == ".glsl":
            stack.extend(_includes(path))
        else:
            stack.extend(_python_deps(path, root))
    # Paths relative to the repository; a step file outside it (a test's) stays absolute.
    return tuple(sorted(p.relative_to(root) if p.is_relative_to(root) else p for p in seen))


def _includes(shader: Path) -> list[Path]:
    names = _INCLUDE.findall(shader.read_text(encoding="utf-8"))
    return [p for p in (shader.parent / n for n in names) if p.is_file()]


def _python_deps(path: Path, root: Path) -> list[Path]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = _package_of(path, root)
    bare_dirs = [path.parent] if path.parent == root / BLENDER_SCRIPTS else []
    found: list[Path] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found += _module_files(alias.name, root, bare_dirs)
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, package)
            if base is None:
                continue
            found += _module_files(base, root, bare_dirs) if base else []
            for alias in node.names:  # `from pkg import submodule`
                name = f"{base}.{alias.name}" if base else alias.name
                found += _module_files(name, root, bare_dirs, optional=True)
        elif isinstance(node, ast.Call) and _called_name(node) in RUN_SCRIPT and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                script = root / BLENDER_SCRIPTS / f"{arg.value}.py"
                if script.is_file():
                    found.append(script)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if _GLSL_NAME.fullmatch(node.value) and (root / SHADERS / node.value).is_file():
                found.append(root / SHADERS / node.value)
    return found


def _called_name(node: ast.Call) -> str | None:
    func = node.func
    if isinstance(func, ast.Name):
        return func.id
    return func.attr if isinstance(func, ast.Attribute) else None


def _package_of(path: Path, root: Path) -> str:
    if not path.is_relative_to(root):
        return ""
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts if path.name == "__init__.py" else parts[:-1]).removesuffix(".__init__")


def _absolute(node: ast.ImportFrom, package: str) -> str | None:
    """The absolute module a `from` import names ("" for `from . import x` at the top)."""
    if node.level == 0:
        return node.module
    parts = package.split(".") if package else []
    if node.level - 1 > len(parts):
        return None
    base = parts[: len(parts) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _module_files(
    name: str, root: Path, bare_dirs: list[Path], optional: bool = False
) -> list[Path]:
    """The in-repo files importing `name` runs: each package's __init__.py and the module."""
    # Installed as seacabin.bake / seacabin.runtime, kept in the repository as bake/, runtime/.
    parts = name.removeprefix(f"{DISTRIBUTION}.").split(".")
    for base in [*bare_dirs, root]:
        files = []
        for i in range(1, len(parts) + 1):
            here = base.joinpath(*parts[:i])
            if (here / "__init__.py").is_file():
                files.append(here / "__init__.py")
            elif here.with_suffix(".py").is_file() and i == len(parts):
                files.append(here.with_suffix(".py"))
            else:
                break
        else:
            return files
        if files and not optional:
            return files  # a package whose submodule is not a file (an attribute import)
    return []
