"""`seacabin-bake inspect BAKED_SCENE [--json]`: what a baked set holds, without reading
manifest.json by hand.

Read through runtime/bakeset.py and the contract records (runtime/contract.py), so a set the
viewer would refuse is refused here too, with its one line. File hashes are not checked here
(`seacabin-bake validate` does that), so inspecting a large set takes a moment only.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.contract import (
    IblData,
    LightmapData,
    MarkersData,
    OceanData,
    ProbesData,
    SceneData,
    ShadowData,
    SkyData,
)
from seacabin.runtime.gltf_model import LUMENS_PER_WATT, GltfError, load_model

from .errors import BakeError


def _sizes(s: BakedSet) -> dict:
    """The resolution of each kind of baked map, where the set has it."""
    sizes: dict = {}
    scene = s.manifest["steps"].get("scene", {}).get("options", {})
    if isinstance(scene, dict) and "resolution" in scene:
        sizes["material_textures"] = scene["resolution"]
    if s.has_data(ShadowData):
        shadow = s.read(ShadowData)
        sizes["sun_shadow_map"] = list(shadow.size)
        if shadow.lamps:
            sizes["lamp_shadow_cube_face"] = shadow.lamps[0].size
    if s.has_data(SkyData):
        sky = s.read(SkyData)
        sizes["sky_panorama"] = [sky.width, sky.height]
    if s.has_data(ProbesData):
        probes = s.read(ProbesData)
        sizes["probe_panorama"] = [probes.width, probes.height]
    if s.has_data(IblData):
        ibl = s.read(IblData)
        sizes["ibl_cube_face"] = ibl.sky.size
        sizes["specular_mips"] = ibl.sky.specular_levels
    if s.has_data(LightmapData):
        sizes["lightmap"] = list(s.read(LightmapData).size)
    if s.has_data(OceanData):
        sizes["ocean_grid"] = s.read(OceanData).n
    return sizes


def _lights(s: BakedSet) -> list[dict]:
    """The glTF's lights in its own units (lux, candela) and in the .blend's (W/m², W)."""
    gltf = s.path(s.read(SceneData).gltf)
    try:
        model = load_model(gltf, confine=s.listed)
    except GltfError as exc:
        raise BakeError(gltf, exc.problem) from None
    out = []
    for light in model.lights:
        entry = {"name": light.name, "type": light.type, "color": list(light.color)}
        if light.type == "directional":
            entry["lux"] = light.intensity * LUMENS_PER_WATT
            entry["watts_per_m2"] = light.intensity
        else:
            entry["candela"] = light.intensity * LUMENS_PER_WATT
            entry["watts"] = 4.0 * math.pi * light.intensity  # Blender's power of a point lamp
            entry["position"] = [round(float(v), 4) for v in light.position]
        if light.type == "spot":
            entry["outer_cone_deg"] = math.degrees(light.outer_cone)
        out.append(entry)
    return out


def summary(baked: Path) -> dict:
    """Everything `inspect` reports, as plain JSON values."""
    s = BakedSet(baked, verify=False)
    try:
        m = s.manifest
        steps = {}
        for name, entry in m["steps"].items():
            files = entry.get("files", [])
            steps[name] = {
                "files": len(files),
                "bytes": sum(_size(s, rel) for rel in files),
                "key": str(entry.get("key", ""))[:12],
            }
        markers = s.read(MarkersData)
        presets = [
            {"name": c.name, "yfov_deg": round(math.degrees(c.yfov), 2)} for c in markers.cameras
        ]
        probes = [
            {
                "name": p.name,
                "position": list(p.position),
                "box": [list(p.box.min), list(p.box.max)],
            }
            for p in markers.probes
        ]
        by_size = sorted(m["files"], key=lambda rel: -_size(s, rel))
        return {
            "scene": s.name,
            "path": str(s.root),
            "schema_version": m["schema_version"],
            "profile": m.get("profile"),
            "source": m.get("source"),
            "steps": steps,
            "sizes": _sizes(s),
            "presets": presets,
            "sun": {
                "watts_per_m2": markers.sun.strength,
                "angle_deg": round(math.degrees(markers.sun.angle), 3),
            },
            "lights": _lights(s),
            "probes": probes,
            "files": {
                "count": len(m["files"]),
                "bytes": sum(_size(s, rel) for rel in m["files"]),
                "largest": [{"file": rel, "bytes": _size(s, rel)} for rel in by_size[:5]],
            },
        }
    finally:
        s.close()


def _size(s: BakedSet, rel: str) -> int:
    try:
        return s.path(rel).stat().st_size
    except OSError:
        return 0  # a missing file: `validate` names it


def _mb(n: int) -> str:
    return f"{n / 1e6:.2f} MB"


def format_text(info: dict) -> str:
    source = info["source"] if isinstance(info["source"], dict) else {}
    lines = [
        f"{info['scene']}: {info['path']}",
        f"  profile {info['profile']}, schema {info['schema_version']}, "
        f"source {source.get('file')} ({str(source.get('sha256', ''))[:12]})",
        f"  files: {info['files']['count']}, {_mb(info['files']['bytes'])}",
        "  steps:",
    ]
    for name, step in info["steps"].items():
        lines.append(f"    {name:<10} {step['files']:>3} files {_mb(step['bytes']):>10}")
    lines.append("  sizes: " + ", ".join(f"{k} {v}" for k, v in info["sizes"].items()))
    lines.append(
        "  presets: " + ", ".join(f"{p['name']} ({p['yfov_deg']}°)" for p in info["presets"])
    )
    sun = info["sun"]
    lines.append(f"  sun: {sun['watts_per_m2']:g} W/m², {sun['angle_deg']}° wide")
    lines.append("  lights:")
    for light in info["lights"]:
        if light["type"] == "directional":
            value = f"{light['lux']:.6g} lux = {light['watts_per_m2']:.4g} W/m²"
        else:
            value = f"{light['candela']:.6g} cd = {light['watts']:.4g} W"
        lines.append(f"    {light['name']} ({light['type']}): {value}")
    lines.append("  probes: " + (", ".join(p["name"] for p in info["probes"]) or "none"))
    lines.append("  largest files:")
    for f in info["files"]["largest"]:
        lines.append(f"    {f['file']} {_mb(f['bytes'])}")
    return "\n".join(lines)


def inspect_command(baked: Path, as_json: bool) -> int:
    try:
        info = summary(baked)
    except BakedSetError as exc:
        raise BakeError(exc.path, exc.problem) from None
    text = json.dumps(info, indent=1) if as_json else format_text(info)
    sys.stdout.write(text + "\n")
    return 0
