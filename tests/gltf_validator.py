"""The Khronos glTF-Validator for the tests: bake/gltf_validator.py, skipped where it is not
installed (in CI a failure instead).

Install it once (node >= 18):  npm install --no-save --no-package-lock \
    --prefix .cache-node gltf-validator@2.0.0-dev.3.10
"""

from __future__ import annotations

import os

import pytest

from seacabin.bake.gltf_validator import INSTALL, available, modules_dir, problems, validate  # noqa: F401


def require_validator() -> None:
    """Skip the calling test where the validator is not installed; in CI, fail instead."""
    if available():
        return
    message = f"glTF-Validator not installed (node + `{INSTALL}`)"
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)
