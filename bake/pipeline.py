"""The step graph: content-hashed, cached, atomic.

A step is a module in bake/steps/ with
    NAME: str, DEPENDS: tuple[str, ...], READS_BLEND: bool,
    Options (frozen dataclass), PROFILES: dict[str, Options], run(ctx, options) -> record.
`run` writes its files into ctx.out_dir and returns its record from runtime/contract.py, which
the pipeline serialises as the step's manifest data (steps.<name>.data).

A step's key hashes its code (every repository file it is made of: the modules it imports,
transitively, the shaders they name and include, the Blender scripts it runs; bake/code_deps.py
finds them), its options, the .blend bytes when it reads
the blend, and the *output* hashes of the steps it depends on, so a dependency that reruns with
identical output does not rerun its dependents. Results live in baked/.cache/<scene>/<step>/<key>/,
moved into place only when the step succeeds. The baked set is assembled from cached results in a
fresh folder under baked/.builds/, manifest.json written there last, and `baked/<scene>` is then
switched to it by an atomic symlink replace: a reader sees the old or the new set, never a mix
(bake/publish.py, which also holds the per-scene lock that makes bakes of one scene queue).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import inspect
import json
import logging
import os
import pkgutil
import shutil
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import TypeVar

from seacabin.runtime.bakeset import sha256_file
from seacabin.runtime.contract import SCHEMA_VERSION, BakedSetError, decode

from . import step_cache
from .code_deps import REPO, step_sources
from .cycles_jobs import run_cycles_locally
from .errors import BakeError
from .publish import check_scene_name, publish, scene_lock
from .snapshot import blend_snapshot

log = logging.getLogger(__name__)
R = TypeVar("R")

STEPS_DIR = Path(__file__).resolve().parent / "steps"  # one module per step
PROFILE_NAMES = ("preview", "final")  # the keys of every step's PROFILES
DEFAULT_PROFILE = "preview"  # about a minute for the cabin on 2 cores (CLI and Makefile default)


@dataclass
class StepContext:
    blend: Path
    scene: str
    out_dir: Path
    deps: dict[str, StepResult]
    progress: Callable[[float], None] = lambda fraction: None
    # Runs a list of CyclesJobs, side by side where the executor can (bake/cycles_jobs.py).
    run_cycles: Callable[..., list[dict]] = run_cycles_locally
    # How many of them it runs at once: a step may split its Cycles work into that many jobs.
    cycles_parallel: int = 1


@dataclass
class StepResult:
    name: str
    key: str
    dir: Path
    files: dict[str, str]  # path relative to the baked set -> sha256
    data: dict
    options: dict
    cached: bool = False
    seconds: float = 0.0

    def path(self, rel: str) -> Path:
        return self.dir / rel

    def read(self, record: type[R]) -> R:
        """This result's data as its runtime/contract.py record."""
        return as_record(record, self.data, self.dir / "step.json", f"steps.{self.name}.data")


def as_record(record: type[R], data, where: Path | str, key: str) -> R:
    """`data` decoded as a contract record; a BakeError naming `where` and the key path."""
    try:
        return decode(record, data, where, key)
    except BakedSetError as exc:
        raise BakeError(exc.path, exc.problem) from None


@dataclass
class BakeReport:
    scene_dir: Path
    results: list[StepResult] = field(default_factory=list)
    changed: bool = False
    timeline: list = field(default_factory=list)  # a JobTiming per step and per Cycles job


def _sha256_json(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def load_step(name: str) -> ModuleType:
    return importlib.import_module(f"seacabin.bake.steps.{name}")


@cache
def step_names() -> tuple[str, ...]:
    """Every module in bake/steps/, dependencies first (ties in name order): from DEPENDS."""
    names = sorted(m.name for m in pkgutil.iter_modules([str(STEPS_DIR)]))
    depends = {name: tuple(load_step(name).DEPENDS) for name in names}
    order: list[str] = []
    while len(order) < len(names):
        ready = [n for n in names if n not in order and all(d in order for d in depends[n])]
        if not ready:
            stuck = {n: depends[n] for n in names if n not in order}
            raise BakeError(
                STEPS_DIR, f"steps whose DEPENDS cannot be met or form a cycle: {stuck}"
            )
        order.append(ready[0])
    return tuple(order)


def __getattr__(name: str):
    if name == "STEP_NAMES":  # computed on first use: the step modules import this one
        return step_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def step_options(module: ModuleType, profile: str):
    if set(module.PROFILES) != set(PROFILE_NAMES):
        names = ", ".join(sorted(module.PROFILES))
        raise BakeError(
            f"bake/steps/{module.NAME}.py", f"PROFILES has {names}, not {PROFILE_NAMES}"
        )
    if profile not in module.PROFILES:
        raise BakeError(f"bake/steps/{module.NAME}.py", f"no options for profile '{profile}'")
    return module.PROFILES[profile]


def code_hash(step_file: Path, root: Path = REPO) -> str:
    """sha256 over the names and bytes of every repository file the step is made of."""
    h = hashlib.sha256()
    for rel in step_sources(step_file, root):
        h.update(rel.as_posix().encode() + b"\0")
        h.update(hashlib.sha256((root / rel).read_bytes()).digest())
    return h.hexdigest()


def _input_files(module, deps: dict[str, StepResult]) -> dict[str, str]:
    """sha256 of the files outside the .blend a step reads (a world's HDRI), by content:
    a step may name them with `input_files(deps)`."""
    named = getattr(module, "input_files", None)
    return {str(p): sha256_file(p) for p in named(deps)} if named else {}


def _step_key(module, options, blend_sha: str, deps: dict[str, StepResult]) -> str:
    extra = _input_files(module, deps)
    return _sha256_json(
        {
            **({"input_files": extra} if extra else {}),
            "schema": SCHEMA_VERSION,
            "step": module.NAME,
            "code": code_hash(Path(inspect.getfile(module))),
            "options": dataclasses.asdict(options),
            "blend": blend_sha if module.READS_BLEND else None,
            "deps": {d: {"files": deps[d].files, "data": deps[d].data} for d in module.DEPENDS},
        }
    )


def _hash_tree(root: Path) -> dict[str, str]:
    return {
        p.relative_to(root).as_posix(): sha256_file(p)
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != step_cache.RECORD
    }


def _load_cached(cache_dir: Path, name: str, key: str, options) -> StepResult | None:
    entry = step_cache.load_entry(cache_dir, name, key)
    if entry is None:
        return None
    files, data = entry
    return StepResult(name, key, cache_dir, files, data, dataclasses.asdict(options), cached=True)


class _LoggedPaths(logging.Filter):
    """Log lines name a step's files as they are named in the baked set, not by the step's
    temporary work folder (a new name every run), and the .blend by its source path, not by
    the snapshot the bake reads: a log then reads the same from one bake to the next."""

    def __init__(self, replacements: list[tuple[str, str]]) -> None:
        super().__init__()
        self.replacements = replacements

    def filter(self, record: logging.LogRecord) -> bool:
        message = original = record.getMessage()
        for old, new in self.replacements:
            message = message.replace(old, new)
        if message != original:
            record.msg, record.args = message, None
        return True


@contextmanager
def _paths_in_log(replacements: list[tuple[str, str]]):
    handlers = list(logging.getLogger().handlers)
    rewrite = _LoggedPaths(replacements)
    for handler in handlers:
        handler.addFilter(rewrite)
    try:
        yield
    finally:
        for handler in handlers:
            handler.removeFilter(rewrite)


def _store_step(done, task, cache_root: Path) -> StepResult:
    """Hash the staged files of a finished step and move them into its cache entry."""
    tmp, cache_dir = task.out_dir, cache_root / task.name / task.key
    files = _hash_tree(tmp)
    step_cache.write_record(tmp, task.key, files, done.data)
    if cache_dir.exists():
        shutil.rmtree(cache_dir)
    os.replace(tmp, cache_dir)  # a step's result appears whole or not at all
    options = dataclasses.asdict(task.options)
    return StepResult(
        task.name, task.key, cache_dir, files, done.data, options, False, done.seconds
    )


def _files_summary(result: StepResult) -> str:
    size = sum((result.dir / rel).stat().st_size for rel in result.files)
    return f"{len(result.files)} files, {size / 1e6:.2f} MB"


def build_manifest(scene: str, profile: str, blend: Path, blend_sha: str, results) -> dict:
    files: dict[str, str] = {}
    steps = {}
    for r in results:
        for rel, digest in r.files.items():
            if rel in files:
                raise BakeError(r.dir / rel, f"step {r.name} writes a file another step wrote")
            files[rel] = digest
        steps[r.name] = {
            "key": r.key,
            "options": r.options,
            "files": sorted(r.files),
            "data": r.data,
        }
    return {
        "schema_version": SCHEMA_VERSION,
        "scene": scene,
        "profile": profile,
        "source": {"file": blend.name, "sha256": blend_sha},
        "files": dict(sorted(files.items())),
        "steps": steps,
    }


def bake(
    blend: Path,
    baked_root: Path,
    profile: str = DEFAULT_PROFILE,
    only: str | None = None,
    force: bool = False,
    on_step: Callable[[str, str], None] | None = None,
    progress_factory: Callable[[str], Callable[[float], None]] | None = None,
    scheduler: str | None = None,
) -> BakeReport:
    """Bake `blend` into baked_root/<scene>/. Raises BakeError; never damages the last good set.

    Bakes of one scene into one root run one at a time (a second waits for the first); bakes
    of different scenes run side by side and never touch each other's files. `scheduler`
    picks where the steps run (bake/executors.py): None here, else a Dask scheduler.
    """
    from .executors import open_executor

    blend, baked_root = Path(blend), Path(baked_root)
    if blend.is_dir():
        hint = ""
        if (blend / "manifest.json").exists():
            hint = f" (a baked set: `seacabin-bake inspect {blend}` shows what it holds)"
        raise BakeError(blend, f"is a folder, not a .blend file{hint}")
    if not blend.is_file():
        raise BakeError(blend, "file not found")
    check_scene_name(blend.stem, blend)
    with scene_lock(baked_root, blend.stem), blend_snapshot(blend) as snapshot:
        with _paths_in_log([(str(snapshot), str(blend)), (snapshot.name, blend.name)]):
            executor = open_executor(scheduler, blend)
            try:
                return _bake_locked(
                    blend,
                    snapshot,
                    baked_root,
                    profile,
                    only,
                    force,
                    on_step,
                    progress_factory,
                    executor,
                )
            finally:
                executor.close()


def _bake_locked(
    blend: Path,
    snapshot: Path,
    baked_root: Path,
    profile: str,
    only: str | None,
    force: bool,
    on_step: Callable[[str, str], None] | None,
    progress_factory: Callable[[str], Callable[[float], None]] | None,
    executor,
) -> BakeReport:
    from .executors import StepTask

    scene = blend.stem
    blend_sha = sha256_file(snapshot)  # every step opens the snapshot, so this is what is baked
    cache_root = baked_root / ".cache" / scene
    names = step_names()
    if only is not None:
        if only not in names:
            raise BakeError(blend, f"unknown step '{only}' (steps: {', '.join(names)})")
    for stale in cache_root.glob("*/.tmp-*"):  # left by a bake that was killed mid-step
        shutil.rmtree(stale, ignore_errors=True)
    report = BakeReport(baked_root / scene)
    results: dict[str, StepResult] = {}
    left_out: set[str] = set()  # --only: steps neither cached nor needed
    running: dict[str, StepTask] = {}
    on_step = on_step or (lambda name, state: None)
    try:
        while True:
            # Every step whose DEPENDS are settled is settled now: cached, left out or
            # submitted; the executor may run the submitted ones side by side.
            for name in names:
                module = load_step(name)
                if name in results or name in left_out or name in running:
                    continue
                if any(d not in results and d not in left_out for d in module.DEPENDS):
                    continue  # a dependency is still running
                if any(d in left_out for d in module.DEPENDS):
                    left_out.add(name)
                    continue
                options = step_options(module, profile)
                key = _step_key(module, options, blend_sha, results)
                log.debug("%s: key %s", name, key)
                cached = _load_cached(cache_root / name / key, name, key, options)
                rerun = force and (only is None or only == name)
                if cached is not None and not rerun:
                    results[name] = cached
                    log.info("%s: cached, %s", name, _files_summary(cached))
                    on_step(name, "cached")
                    continue
                if only is not None and name != only and name not in _ancestors(only):
                    left_out.add(name)  # --only: used from cache when present, else left out
                    continue
                tmp = cache_root / name / f".tmp-{uuid.uuid4().hex}"
                tmp.mkdir(parents=True)
                running[name] = StepTask(
                    module=module.__name__,
                    name=name,
                    key=key,
                    options=options,
                    scene=scene,
                    blend=snapshot,
                    blend_sha=blend_sha,
                    out_dir=tmp,
                    deps={d: results[d] for d in module.DEPENDS},
                )
                on_step(name, "running")
                progress = progress_factory(name) if progress_factory else (lambda f: None)
                executor.submit(running[name], progress)
            if not running:
                break
            done = executor.next_done()
            results[done.name] = result = _store_step(done, running.pop(done.name), cache_root)
            log.info("%s: ran in %.1f s, %s", done.name, result.seconds, _files_summary(result))
            report.timeline.extend(done.timeline)
            on_step(done.name, "done")
    finally:
        for task in running.values():  # a failed bake leaves no staging folder behind
            shutil.rmtree(task.out_dir, ignore_errors=True)
    report.results = [results[name] for name in names if name in results]
    manifest = build_manifest(scene, profile, blend, blend_sha, report.results)
    sources = [(r.dir / rel, rel) for r in report.results for rel in r.files]
    report.changed = publish(baked_root, scene, manifest, sources)
    return report


def _ancestors(name: str) -> set[str]:
    seen: set[str] = set()
    stack = list(load_step(name).DEPENDS)
    while stack:
        d = stack.pop()
        if d not in seen:
            seen.add(d)
            stack.extend(load_step(d).DEPENDS)
    return seen
