"""`seacabin-bake validate BAKED_SCENE [--json]`: every check a baked set can be put through,
exit 0 when all pass, 2 when one fails.

- manifest: the schema version and every step's data against its runtime/contract.py record
  (runtime/bakeset.py, the viewer's own reader);
- hashes: every file the manifest names exists and has its sha256;
- images: every PNG and EXR within the viewer's limits, from its header, and float maps finite;
- gltf: read by the viewer's loader (every file it uses listed in the manifest, so hashed), then
  the Khronos glTF-Validator, 0 errors (warnings listed), where it is installed
  (bake/gltf_validator.py); skipped, and said so, where it is not;
- usd: every registered UsdValidation validator, 0 errors (warnings listed).
A check that cannot run because an earlier one failed is reported as skipped.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.contract import SceneData, UsdData
from seacabin.runtime.gltf_model import GltfError, load_model

from . import gltf_validator

PASS, FAIL, SKIP = "ok", "FAIL", "skipped"


@dataclass
class Check:
    name: str
    status: str
    detail: str
    warnings: list[str] = field(default_factory=list)


def _images(s: BakedSet) -> Check:
    """Every image of the set read as the viewer reads it, one at a time: sizes from the
    header within its caps before decoding, float maps finite (runtime/image_files.py)."""
    from seacabin.runtime.image_files import check_image_header, read_exr

    pngs = [rel for rel in s.manifest["files"] if rel.endswith(".png")]
    exrs = [rel for rel in s.manifest["files"] if rel.endswith(".exr")]
    try:
        for rel in pngs:
            check_image_header(s.path(rel))
        for rel in exrs:
            read_exr(s.path(rel), "float map")
    except BakedSetError as exc:
        return Check("images", FAIL, str(exc))
    return Check("images", PASS, f"{len(pngs)} PNG and {len(exrs)} EXR files within the limits")


def _gltf(s: BakedSet) -> Check:
    if not s.has_step(SceneData.STEP):
        return Check("gltf", SKIP, "the set has no scene step")
    path = s.path(s.read(SceneData).gltf)
    try:  # the viewer's own reading: well-formed, every file it uses listed and so hashed
        load_model(path, confine=s.listed)
    except GltfError as exc:
        return Check("gltf", FAIL, f"{path}: {exc.problem}")
    if not gltf_validator.available():
        return Check(
            "gltf", SKIP, f"Khronos glTF-Validator not installed ({gltf_validator.INSTALL})"
        )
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
        skipped = ("hashes", "images", "gltf", "usd")
        return out + [Check(n, SKIP, "the manifest failed") for n in skipped]
    try:
        steps = ", ".join(s.manifest["steps"])
        out = [
            Check("manifest", PASS, f"schema {s.manifest['schema_version']}; records of {steps}")
        ]
        try:
            s.verify()
        except BakedSetError as exc:
            out.append(Check("hashes", FAIL, str(exc)))
            skipped = ("images", "gltf", "usd")
            return out + [Check(n, SKIP, "a file failed its hash") for n in skipped]
        out.append(Check("hashes", PASS, f"{len(s.manifest['files'])} files match their sha256"))
        for name, check in (("images", _images), ("gltf", _gltf), ("usd", _usd)):
            try:
                out.append(check(s))
            except BakedSetError as exc:  # e.g. a file the glTF uses that is not listed
                out.append(Check(name, FAIL, str(exc)))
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
