"""GLSL source resolution and program cache.

One resolver for every shader: `#include "file.glsl"` with a cycle guard, a stage `#define`,
and `#line` directives so that compiler errors point at the right file and line (the
`#line N FILE` form with a file number; a compile error lists what each number stands for).
Mesa's preprocessor reports those file numbers; its compiler keeps the line but reports file 0.
Programs are cached per context by (stage files, defines).
"""

from __future__ import annotations

import re
from pathlib import Path

import moderngl
import numpy as np

SHADER_DIR = Path(__file__).parent / "shaders"
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_VERSION = "#version 450 core"


def _expand(name: str, files: list[str], stack: tuple[str, ...]) -> list[str]:
    if name in stack:
        raise ValueError(f"{SHADER_DIR / name}: #include cycle: {' -> '.join(stack + (name,))}")
    path = SHADER_DIR / name
    if not path.is_file():
        raise FileNotFoundError(f"{path}: shader file not found")
    if name not in files:
        files.append(name)
    index = files.index(name)
    out = [f"#line 1 {index}"]
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        match = _INCLUDE.match(line)
        if match:
            out.extend(_expand(match.group(1), files, stack + (name,)))
            out.append(f"#line {number + 1} {index}")
        elif line.strip().startswith("#version"):
            out.append("")  # the resolver writes the one #version line
        else:
            out.append(line)
    return out


def resolve(name: str, stage: str, defines: dict[str, object] | None = None) -> str:
    """Full source for `name` compiled as `stage` (VERTEX, FRAGMENT, COMPUTE, ...)."""
    header = [_VERSION, f"#define {stage}_SHADER 1"]
    for key, value in sorted((defines or {}).items()):
        header.append(f"#define {key} {value}")
    files: list[str] = []
    body = _expand(name, files, ())
    return "\n".join(header + [f"// {file_legend(name)}"] + body) + "\n"


def file_legend(name: str) -> str:
    """'files: 0=pbr.glsl, 1=brdf.glsl, ...': what the file numbers in `#line` (and so in the
    compiler's "1:11(3): error") stand for."""
    files: list[str] = []
    _expand(name, files, ())
    return "files: " + ", ".join(f"{i}={f}" for i, f in enumerate(files))


def _compile_error(names: list[str], exc: moderngl.Error) -> RuntimeError:
    legends = "; ".join(dict.fromkeys(f"{n} {file_legend(n)}" for n in names))
    message = " ".join(str(exc).split())
    return RuntimeError(f"shader {' / '.join(names)}: {message} ({legends})")


class ProgramCache:
    """Compiled programs for one context, keyed by (files, defines)."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self._programs: dict[tuple, moderngl.Program | moderngl.ComputeShader] = {}

    def program(
        self,
        vertex: str,
        fragment: str | None = None,
        defines: dict[str, object] | None = None,
        **kwargs,
    ) -> moderngl.Program:
        key = (vertex, fragment, tuple(sorted((defines or {}).items())))
        if key not in self._programs:
            try:
                self._programs[key] = self.ctx.program(
                    vertex_shader=resolve(vertex, "VERTEX", defines),
                    fragment_shader=resolve(fragment, "FRAGMENT", defines) if fragment else None,
                    **kwargs,
                )
            except moderngl.Error as exc:
                raise _compile_error([n for n in (vertex, fragment) if n], exc) from None
        return self._programs[key]

    def compute(
        self, name: str, defines: dict[str, object] | None = None
    ) -> moderngl.ComputeShader:
        key = ("compute", name, tuple(sorted((defines or {}).items())))
        if key not in self._programs:
            try:
                self._programs[key] = self.ctx.compute_shader(resolve(name, "COMPUTE", defines))
            except moderngl.Error as exc:
                raise _compile_error([name], exc) from None
        return self._programs[key]


def set_uniform(program: moderngl.Program, name: str, value) -> None:
    """Set the uniform `name` (bytes are written as they are) where the program has it: a
    program compiled for one case drops the uniforms it never reads."""
    uniform = program.get(name, None)
    if uniform is None:
        return
    if isinstance(value, bytes):
        uniform.write(value)
    else:
        uniform.value = value


def write_uniform_array(program: moderngl.Program, name: str, rows: np.ndarray, dtype: str) -> None:
    """Write the leading rows of `rows` to the uniform array `name`, as many as the program
    keeps: a compiler drops the trailing elements a program never reads (a shader compiled for
    two lamps keeps two of the eight). A program without the uniform is left as it is."""
    uniform = program.get(name, None)
    if uniform is None:
        return
    uniform.write(np.asarray(rows, dtype)[: uniform.array_length].tobytes())
