"""A shader compile error says which file each `#line` number is: the preprocessor reports
"1:3(1): preprocessor error", and the message lists "1=helper.glsl"."""

from __future__ import annotations

import re

import pytest

from seacabin.runtime import glsl
from seacabin.runtime.glsl import ProgramCache, file_legend


@pytest.fixture
def shader_dir(tmp_path, monkeypatch):
    (tmp_path / "main.glsl").write_text(
        '#include "helper.glsl"\nlayout(local_size_x = 1) in;\nvoid main() { helper(); }\n'
    )
    (tmp_path / "helper.glsl").write_text("void helper() {\n  float x = 1.0;\n#error broken\n}\n")
    monkeypatch.setattr(glsl, "SHADER_DIR", tmp_path)
    return tmp_path


def test_legend_numbers_files_in_include_order(shader_dir):
    assert file_legend("main.glsl") == "files: 0=main.glsl, 1=helper.glsl"


def test_compile_error_names_the_included_file(gl_ctx, shader_dir):
    with pytest.raises(RuntimeError) as info:
        ProgramCache(gl_ctx).compute("main.glsl")
    message = str(info.value)
    assert "\n" not in message
    assert message.endswith("(main.glsl files: 0=main.glsl, 1=helper.glsl)")
    # File 1, line 3: the `#error` in helper.glsl.
    assert re.search(r"\b1:3\(\d+\): preprocessor error: #error broken", message), message
