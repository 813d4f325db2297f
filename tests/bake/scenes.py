"""Helpers for the bake tests: build fixture .blend files and bake them with chosen steps."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from seacabin.bake import pipeline

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
# The material half of the bake: what these tests exercise (others' steps stay out of them).
MATERIAL_STEPS = ("markers", "scene", "usd")


def build_blend(script: str, out: Path, *flags: str) -> Path:
    """Run tests/fixtures/<script>.py in a child (it imports bpy) to write `out`."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, str(FIXTURES / f"{script}.py"), str(out), *flags]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and out.is_file(), proc.stderr[-2000:]
    return out


def bake(blend: Path, baked: Path, steps: Sequence[str] = MATERIAL_STEPS, **kw):
    """pipeline.bake with only `steps` (in the pipeline's order) for the call."""
    order = tuple(s for s in pipeline.step_names() if s in steps)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "step_names", lambda: order)
        return pipeline.bake(blend, baked, profile=kw.pop("profile", "preview"), **kw)


def snapshot(scene_dir: Path) -> dict[str, str]:
    """sha256 of every file under a published baked/<scene>/ (manifest included)."""
    root = scene_dir.resolve()
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def assert_matches_manifest(scene_dir: Path) -> dict:
    """Every file the manifest names exists with its sha256, and no other file is there."""
    manifest = json.loads((scene_dir / "manifest.json").read_text())
    files = snapshot(scene_dir)
    files.pop("manifest.json")
    assert files == manifest["files"]
    return manifest
