"""Run the Khronos glTF-Validator (npm package gltf-validator, Node.js) on a .gltf or .glb.

It is looked for in $GLTF_VALIDATOR_MODULES, then .cache-node/node_modules (where `make test`
installs it), then ./node_modules. Used by `seacabin-bake validate` when present, and by the
tests (tests/gltf_validator.py).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCRIPT = Path(__file__).with_suffix(".js")  # prints the JSON report
INSTALL = (
    "npm install --no-save --no-package-lock --prefix .cache-node gltf-validator@2.0.0-dev.3.10"
)


class ValidatorMissing(Exception):
    pass


def modules_dir() -> Path | None:
    candidates = [os.environ.get("GLTF_VALIDATOR_MODULES")]
    candidates += [str(REPO / ".cache-node" / "node_modules"), str(Path.cwd() / "node_modules")]
    for c in candidates:
        if c and (Path(c) / "gltf-validator" / "package.json").is_file():
            return Path(c)
    return None


def available() -> bool:
    return shutil.which("node") is not None and modules_dir() is not None


def validate(path: Path | str) -> dict:
    """The validator's report for `path` (issues.numErrors, numWarnings, messages, info)."""
    modules = modules_dir()
    if modules is None or not shutil.which("node"):
        raise ValidatorMissing(f"glTF-Validator not installed: run `{INSTALL}`")
    proc = subprocess.run(
        ["node", str(SCRIPT), str(modules), str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"glTF-Validator failed on {path}: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def problems(report: dict, max_severity: int = 1) -> list[str]:
    """Messages of a report up to `max_severity` (0 errors, 1 warnings), one line each."""
    return [
        f"{m['code']} {m.get('pointer', '')}: {m['message']}"
        for m in report["issues"]["messages"]
        if m["severity"] <= max_severity
    ]
