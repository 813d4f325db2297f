"""The executor choice and the Cycles job's file references, without a cluster (fast)."""

from __future__ import annotations

import hashlib

import pytest

from seacabin.bake import cli, pipeline
from seacabin.bake.cycles_jobs import file_ref, resolve
from seacabin.bake.errors import BakeError

from .cheap_bake import CHEAP_STEPS, _load_cheap


def test_file_refs_resolve_to_the_paths_of_the_machine_that_runs_the_job(tmp_path):
    job = {
        "blend": file_ref("blend"),
        "gltf": file_ref("scene", "scene.gltf"),
        "probes": [{"file": file_ref("panorama"), "name": "seacabin-file is only a prefix"}],
        "size": 64,
    }
    paths = {"blend": tmp_path / "a.blend", "scene": tmp_path / "s", "panorama": tmp_path / "p.exr"}
    assert resolve(job, paths) == {
        "blend": str(tmp_path / "a.blend"),
        "gltf": str(tmp_path / "s" / "scene.gltf"),
        "probes": [{"file": str(tmp_path / "p.exr"), "name": "seacabin-file is only a prefix"}],
        "size": 64,
    }


@pytest.mark.parametrize("scheduler", ["local:0", "local:x", "host:8786"])
def test_a_bad_scheduler_is_one_line_and_leaves_the_set(scheduler, tmp_path, capsys):
    blend = tmp_path / "scene.blend"
    blend.write_bytes(b"BLENDER-cheap")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "step_names", lambda: CHEAP_STEPS)
        mp.setattr(pipeline, "load_step", _load_cheap)
        assert cli.main([str(blend), "--out", str(tmp_path / "baked")]) == 0
        published = (tmp_path / "baked" / "scene" / "manifest.json").read_text()
        capsys.readouterr()
        code = cli.main([str(blend), "--out", str(tmp_path / "baked"), "--scheduler", scheduler])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert err[0].startswith(f"seacabin-bake: error: {blend}: --scheduler {scheduler}: ")
    assert (tmp_path / "baked" / "scene" / "manifest.json").read_text() == published


def test_result_bytes_with_a_wrong_sha256_are_refused(tmp_path):
    from seacabin.bake.dask_executor import verified

    good = b"the sky as the worker wrote it"
    files = {"sky.exr": (hashlib.sha256(good).hexdigest(), good[:-1] + b"?")}
    with pytest.raises(BakeError) as info:
        verified(files, tmp_path, "step sky")
    assert str(info.value) == (
        f"{tmp_path / 'sky.exr'}: step sky: the bytes that arrived do not match the sha256 the "
        "worker reported; not used"
    )
    assert verified({"sky.exr": (hashlib.sha256(good).hexdigest(), good)}, tmp_path, "s") == {
        "sky.exr": good
    }


@pytest.mark.parametrize("rel", ["../../elsewhere.txt", "/etc/evil", "a/../../b"])
def test_a_result_file_named_outside_its_output_is_refused(tmp_path, rel):
    from seacabin.bake.dask_executor import verified

    data = b"x"
    with pytest.raises(BakeError) as info:
        verified({rel: (hashlib.sha256(data).hexdigest(), data)}, tmp_path, "step sky")
    assert str(info.value) == (
        f"{tmp_path}: step sky: the worker reported a file {rel!r} outside its output"
    )
