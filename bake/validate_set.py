"""`seacabin-bake validate BAKED_SCENE [--json]`: every check a baked set can be put through,
exit 0 when all pass, 2 when one fails.

- manifest: the schema version and every step's data against its runtime/contract.py record
  (runtime/bakeset.py, the viewer's own reader);
- hashes: every file the manifest names exists and has its sha256;
- gltf: the Khronos glTF-Validator, 0 errors (warnings listed), where it is installed
  (bake/gltf_validator.py); skipped, and said so, where it is not;
- usd: every registered UsdValidation validator, 0 errors (warnings listed).
A check that cannot run because an earlier one failed is reported as skipped.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from runtime.bakeset import BakedSet, BakedSetError
from runtime.contract import SceneData, UsdData

from . import gltf_validator

PASS, FAIL, SKIP = "ok", "FAIL", "skipped"


@dataclass
class Check:
    name: str
    status: str
    detail: str
    warnings: list[str] = field(default_factory=list)


def _gltf(s: BakedSet) -> Check:
    if not s.has_step(SceneData.STEP):
        return Check("gltf", SKIP, "the set has no scene step")
    if not gltf_validator.available():
        return Check(
            "gltf", SKIP, f"Khronos glTF-Validator not installed ({gltf_validator.INSTALL})"
        )
    path = s.path(s.read(SceneData).gltf)
    report = gltf_validator.validate(path)
    errors = gltf_validator.problems(report, max_severity=0)
    warnings = [w for w in gltf_validator.problems(report) if w not in errors]
    if errors:
        return Check("gltf", FAIL, f"{path}: {len(errors)} errors, first: {errors[0]}", warnings)
    return Check("gltf", PASS, f"{path.name}: Khronos glTF-Validator, 0 errors", warnings)


def _usd(s: BakedSet) -> Check:
    if not s.has_step(UsdData.STEP):
        return Check("usd", SKIP, "the set has no usd step")
    from .steps.usd import validate_usd

    path = s.path(s.read(UsdData).usd)
    problems = validate_usd(path, warnings=True)
    errors = validate_usd(path)
    warnings = [p for p in problems if p not in errors]
    if errors:
        return Check("usd", FAIL, f"{path}: {len(errors)} errors, first: {errors[0]}", warnings)
    return Check(
        "usd", PASS, f"{path.name}: every registered UsdValidation validator, 0 errors", warnings
    )


def checks(baked: Path) -> list[Check]:
    try:
        s = BakedSet(baked, verify=False)
    except BakedSetError as exc:
        out = [Check("manifest", FAIL, str(exc))]
        return out + [Check(n, SKIP, "the manifest failed") for n in ("hashes", "gltf", "usd")]
    try:
        steps = ", ".join(s.manifest["steps"])
        out = [
            Check("manifest", PASS, f"schema {s.manifest['schema_version']}; records of {steps}")
        ]
        try:
            s.verify()
        except BakedSetError as exc:
            out.append(Check("hashes", FAIL, str(exc)))
            return out + [Check(n, SKIP, "a file failed its hash") for n in ("gltf", "usd")]
        out.append(Check("hashes", PASS, f"{len(s.manifest['files'])} files match their sha256"))
        out.append(_gltf(s))
        out.append(_usd(s))
        return out
    finally:
        s.close()


def validate_command(baked: Path, as_json: bool) -> int:
    results = checks(baked)
    failed = any(c.status == FAIL for c in results)
    if as_json:
        doc = {"baked": str(baked), "valid": not failed, "checks": [asdict(c) for c in results]}
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    else:
        for c in results:
            sys.stdout.write(f"{c.status:>7}  {c.name}: {c.detail}\n")
            for w in c.warnings:
                sys.stdout.write(f"         warning: {w}\n")
        sys.stdout.write(f"{baked}: {'INVALID' if failed else 'valid'}\n")
    return 2 if failed else 0
