"""Child job: bake material maps from the copy blender_scripts/export_scene.py prepared.

Job: {"prepared", "objects", "passes", "maps_dir", "resolution", "samples", "ao_samples",
"ao_distance", "threads"}. Bakes the given passes (material_passes.PASSES, all of them or some)
of every material the objects use and writes one .npz of planes per material into maps_dir.
Each pass is independent of the others (its own routing, a cleared image, a fixed seed), so
one child baking every pass and six children baking one each give the same maps.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
from bake_materials import bake_materials, save_maps  # noqa: E402
from job import CyclesPasses, JobError, main, open_blend  # noqa: E402
from material_passes import PASSES  # noqa: E402


def run(job: dict) -> dict:
    scene = open_blend(job["prepared"])
    passes = tuple(job["passes"])
    unknown = sorted(set(passes) - set(PASSES))
    if unknown:
        raise JobError(job["prepared"], f"unknown material passes {unknown}")
    objects = [bpy.data.objects[name] for name in job["objects"]]
    done = CyclesPasses(len(passes))
    maps = bake_materials(scene, objects, job, done.finished, passes)
    return {"maps": save_maps(maps, Path(job["maps_dir"]))}


if __name__ == "__main__":
    main(run)
