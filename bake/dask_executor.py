"""Running the steps on a Dask distributed cluster (`seacabin-bake SCENE --scheduler ...`).

Each step the pipeline submits becomes one Dask task; the pipeline submits a step as soon as its
DEPENDS are met, so independent steps run on different workers at once. Inside a step, the
independent Cycles jobs it hands to `ctx.run_cycles` (a probe, a material pass, a lightmap
pass or part of its atlas: `ctx.cycles_parallel` tells a step how many run at once) become
tasks of their own, submitted from the step's task (`worker_client`, which frees the
step's worker slot while it waits). Every task runs Blender as a child process of its worker.

Nothing but bytes travels: a task gets the files it reads (the .blend snapshot, its inputs'
files) in its arguments and writes them into a private folder on the worker; it returns every
file it wrote as (sha256, bytes). The side that asked (the client for a step, the step's task
for a Cycles job) checks each file's bytes against that sha256 before writing it into its
staging folder, and the pipeline caches and publishes only what arrived whole. Workers share
no folder with the client, so they need no more than the same project version and Blender.

A task whose worker dies, or that fails, is submitted once more; failing again ends the bake
with its error (a BakeError names the client's files, as a local bake's would). A LocalCluster
is started with the scheduler's own retry of tasks on dead workers off (allowed-failures 0), so
that this one retry is the only one; a remote scheduler keeps its own setting.

Progress and log lines from the workers arrive as Dask events and go to the same bar and log as
a local bake's.
"""

from __future__ import annotations

import hashlib
import logging
import tempfile
import time
import uuid
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from .cycles_jobs import CyclesJob, JobTiming, resolve
from .errors import BakeError, BakeErrors
from .executors import LOCAL_CLUSTER, StepDone, StepTask, execute_step

log = logging.getLogger(__name__)

PROGRESS_TOPIC = "seacabin-progress"
LOG_TOPIC = "seacabin-log"
ATTEMPTS = 2  # a task is run at most twice
STEP_PREFIX, CYCLES_PREFIX = "seacabin-step", "seacabin-cycles"  # Dask keys: what runs where


# --- files as bytes ------------------------------------------------------------------------


def _read_tree(path: Path) -> dict[str, bytes]:
    """A file as {"": bytes}, a folder as {rel: bytes} of every file under it."""
    if path.is_file():
        return {"": path.read_bytes()}
    return {
        p.relative_to(path).as_posix(): p.read_bytes()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


def _write_tree(path: Path, tree: dict[str, bytes]) -> None:
    for rel, data in tree.items():
        dst = path / rel if rel else path
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(data)


def _pack(path: Path) -> dict[str, tuple[str, bytes]]:
    return {rel: (hashlib.sha256(b).hexdigest(), b) for rel, b in _read_tree(path).items()}


def verified(files: dict[str, tuple[str, bytes]], where: Path, what: str) -> dict[str, bytes]:
    """The bytes of every file, each checked against the sha256 its worker reported."""
    for rel, (digest, data) in files.items():
        # A name from another machine may point anywhere: only plain names inside `where`.
        if rel and (Path(rel).is_absolute() or ".." in Path(rel).parts or "\0" in rel):
            raise BakeError(where, f"{what}: the worker reported a file {rel!r} outside its output")
        if hashlib.sha256(data).hexdigest() != digest:
            raise BakeError(
                where / rel if rel else where,
                f"{what}: the bytes that arrived do not match the sha256 the worker reported; "
                "not used",
            )
    return {rel: data for rel, (_, data) in files.items()}


def _remap(exc: BakeError, paths: dict[str, str]) -> BakeError:
    """The error with the worker's private paths replaced by the asking side's own."""
    if isinstance(exc, BakeErrors):
        return BakeErrors([_remap(e, paths) for e in exc.errors])
    path, problem = str(exc.path), exc.problem
    for private, own in sorted(paths.items(), key=lambda kv: -len(kv[0])):  # longest first
        path = path.replace(private, own)
        problem = problem.replace(private, own)
    return BakeError(path, problem)


def _twice(label: str, source: Path, exc: BaseException) -> BaseException:
    """The error that ends the bake after the second failure: a BakeError or the original."""
    from distributed.scheduler import KilledWorker

    if isinstance(exc, KilledWorker):
        return BakeError(source, f"{label}: the Dask worker running it died twice ({exc})")
    return exc


# --- the worker side -------------------------------------------------------------------------


# (private path on this worker, what the client's log calls it) for the tasks running here:
# the client's log then names files as a local bake's does (bake/pipeline.py `_paths_in_log`).
_LOG_PATHS: list[tuple[str, str]] = []


class _EventLog(logging.Handler):
    """Sends the bake's log records from a worker to the client as Dask events."""

    def emit(self, record: logging.LogRecord) -> None:
        from distributed import get_worker

        message = record.getMessage()
        for private, own in sorted(_LOG_PATHS, key=lambda kv: -len(kv[0])):
            message = message.replace(private, own)
        try:
            msg = {"name": record.name, "level": record.levelno, "msg": message}
            get_worker().log_event(LOG_TOPIC, msg)
        except ValueError:  # not in a worker (a test calling the function directly)
            pass


def _forward_logs(level: int) -> None:
    """Once per worker process: the bake's log goes to the client, not the worker's console."""
    logger = logging.getLogger(__package__)
    logger.setLevel(level)
    if not any(isinstance(h, _EventLog) for h in logger.handlers):
        logger.addHandler(_EventLog())
        logger.propagate = False


def _here() -> str:
    from distributed import get_worker

    return get_worker().address


def run_cycles_task(job: CyclesJob, inputs: dict[str, dict[str, bytes]], level: int) -> dict:
    """On a worker: one Cycles job in a private folder; returns its outputs as (sha, bytes)."""
    from .blender import run_blender_script

    _forward_logs(level)
    start = time.time()
    with tempfile.TemporaryDirectory(prefix="seacabin-cycles-") as tmp:
        tmp = Path(tmp)
        paths, own = {}, {}
        for i, (name, tree) in enumerate(sorted(inputs.items())):
            paths[name] = tmp / "in" / str(i) / job.inputs[name].name
            _write_tree(paths[name], tree)
            own[str(paths[name])] = str(job.inputs[name])
        for i, (name, dest) in enumerate(sorted(job.outputs.items())):
            paths[name] = tmp / "out" / str(i) / dest.name
            paths[name].parent.mkdir(parents=True)
            own[str(paths[name])] = str(dest)
        logged = list(own.items())
        _LOG_PATHS.extend(logged)
        try:
            result = run_blender_script(
                job.script, resolve(job.job, paths), job.source, job.timeout
            )
        except BakeError as exc:
            raise _remap(exc, own) from None
        finally:
            for pair in logged:
                _LOG_PATHS.remove(pair)
        outputs = {name: _pack(paths[name]) for name in job.outputs if paths[name].exists()}
    return {
        "result": result,
        "outputs": outputs,
        "timing": JobTiming(job.label, _here(), start, time.time()),
    }


class DaskCycles:
    """StepContext.run_cycles in a step's task: each job its own task, on any worker."""

    def __init__(self, level: int) -> None:
        self.level = level
        self.timeline: list[JobTiming] = []

    def __call__(
        self, jobs: list[CyclesJob], progress: Callable[[float], None] = lambda f: None
    ) -> list[dict]:
        """Each job's result; `progress` moves as jobs finish (they run side by side)."""
        from distributed import wait, worker_client

        inputs = [{n: _read_tree(p) for n, p in job.inputs.items()} for job in jobs]
        results: dict[int, dict] = {}
        with worker_client() as client:  # secedes: the worker may run the jobs meanwhile

            def launch(i: int):
                key = f"{CYCLES_PREFIX}-{jobs[i].label}-{uuid.uuid4().hex[:8]}"
                return client.submit(
                    run_cycles_task, jobs[i], inputs[i], self.level, key=key, pure=False
                )

            running = {launch(i): (i, 1) for i in range(len(jobs))}
            while running:
                done, _ = wait(list(running), return_when="FIRST_COMPLETED")
                for future in done:
                    i, attempt = running.pop(future)
                    try:
                        out = future.result()
                        outputs = {
                            name: verified(files, jobs[i].outputs[name], jobs[i].label)
                            for name, files in out["outputs"].items()
                        }
                    except Exception as exc:  # noqa: BLE001 - retried once, then reported
                        if attempt < ATTEMPTS:
                            log.warning(
                                "%s failed on a worker (%s); retrying it once", jobs[i].label, exc
                            )
                            running[launch(i)] = (i, attempt + 1)
                            continue
                        raise _twice(jobs[i].label, jobs[i].source, exc) from None
                    finally:
                        future.release()
                    for name, tree in outputs.items():  # only bytes whose sha256 checked out
                        _write_tree(jobs[i].outputs[name], tree)
                    results[i] = out["result"]
                    self.timeline.append(out["timing"])
                    progress(len(results) / len(jobs))
        return [results[i] for i in range(len(jobs))]


def run_step_task(
    task: StepTask, blend: bytes, deps: dict[str, dict[str, bytes]], level: int
) -> dict:
    """On a worker: one step in a private folder; returns its files as (sha, bytes)."""
    from distributed import get_worker

    from .pipeline import StepContext

    _forward_logs(level)
    worker = get_worker()
    start, t0 = time.time(), time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="seacabin-step-") as tmp:
        tmp = Path(tmp)
        snapshot = tmp / "blend" / task.blend.name  # the same name: errors and logs read alike
        _write_tree(snapshot, {"": blend})
        own = {str(snapshot): str(task.blend), str(tmp / "out"): str(task.out_dir)}
        dep_results = {}
        for name, tree in deps.items():
            where = tmp / "deps" / name
            _write_tree(where, tree)
            dep_results[name] = replace(task.deps[name], dir=where)
            own[str(where)] = str(task.deps[name].dir)
        out = tmp / "out"
        out.mkdir()

        def progress(fraction: float) -> None:
            worker.log_event(PROGRESS_TOPIC, {"step": task.name, "fraction": float(fraction)})

        cycles = DaskCycles(level)
        slots = sum(worker.client.nthreads().values())  # Cycles jobs the cluster runs at once
        ctx = StepContext(snapshot, task.scene, out, dep_results, progress, cycles, slots)
        # As a local bake logs them: the step's files by their place in the set, the .blend
        # by the client's snapshot (which the client's log then names by its source).
        logged = [(f"{out}/", ""), (str(out), task.name), *own.items()]
        _LOG_PATHS.extend(logged)
        try:
            data = execute_step(task, ctx)
        except BakeError as exc:
            raise _remap(exc, own) from None
        finally:
            for pair in logged:
                _LOG_PATHS.remove(pair)
        files = _pack(out)
    step = JobTiming(f"step {task.name}", worker.address, start, time.time())
    return {
        "data": data,
        "files": files,
        "seconds": time.perf_counter() - t0,
        "timeline": [step, *cycles.timeline],
    }


# --- the client side -------------------------------------------------------------------------


class DaskExecutor:
    """Steps as tasks on a Dask cluster: a scheduler's address, or local:N for a LocalCluster."""

    def __init__(self, scheduler: str, blend: Path) -> None:
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        self.level = logging.getLogger(__package__).getEffectiveLevel()
        if self.level > logging.DEBUG:  # the cluster's own start-up chatter only with -v
            logging.getLogger("distributed").setLevel(logging.WARNING)
        try:
            if scheduler.startswith(LOCAL_CLUSTER):
                # worker-ttl off: a worker whose step holds the GIL for minutes (a busy machine
                # made one miss its heartbeats for 7 minutes) is not restarted mid-step; a dead
                # one is still seen at once, its nanny and its connection go with it.
                config = {
                    "distributed.scheduler.allowed-failures": 0,
                    "distributed.scheduler.worker-ttl": None,
                }
                with dask.config.set(config):
                    self.cluster = LocalCluster(
                        n_workers=int(scheduler[len(LOCAL_CLUSTER) :]),
                        processes=True,
                        threads_per_worker=1,
                        dashboard_address=":0",  # any free port: several bakes may run at once
                        # A task's failure is the bake's to report (once, on one line); the
                        # workers' own log of it only with -v.
                        silence_logs=logging.WARNING if self.level <= logging.DEBUG else 60,
                    )
                self.client = Client(self.cluster)
            else:
                self.client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            if self.cluster is not None:
                self.cluster.close()
            raise BakeError(
                blend, f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})"
            ) from None
        log.info("dask: %s, dashboard %s", scheduler, self.client.dashboard_link)
        self._progress: dict[str, Callable[[float], None]] = {}
        self._running: dict = {}  # Dask future -> (task, attempt)
        self.client.subscribe_topic(PROGRESS_TOPIC, self._on_progress)
        self.client.subscribe_topic(LOG_TOPIC, self._on_log)

    def _on_progress(self, event) -> None:
        _, msg = event
        if msg["step"] in self._progress:
            self._progress[msg["step"]](msg["fraction"])

    def _on_log(self, event) -> None:
        _, msg = event
        logging.getLogger(msg["name"]).log(msg["level"], "%s", msg["msg"])

    def _launch(self, task: StepTask, attempt: int) -> None:
        blend = task.blend.read_bytes()
        deps = {name: _read_tree(r.dir) for name, r in task.deps.items()}
        key = f"{STEP_PREFIX}-{task.name}-{uuid.uuid4().hex[:8]}"
        future = self.client.submit(
            run_step_task, task, blend, deps, self.level, key=key, pure=False
        )
        self._running[future] = (task, attempt)

    def submit(self, task: StepTask, progress: Callable[[float], None]) -> None:
        self._progress[task.name] = progress
        self._launch(task, 1)

    def next_done(self) -> StepDone:
        from distributed import wait

        while True:
            done, _ = wait(list(self._running), return_when="FIRST_COMPLETED")
            future = min(done, key=lambda f: f.key)  # deterministic among several
            task, attempt = self._running.pop(future)
            try:
                out = future.result()
                files = verified(out["files"], task.out_dir, f"step {task.name}")
            except Exception as exc:  # noqa: BLE001 - retried once, then reported
                if attempt < ATTEMPTS:
                    log.warning("step %s failed on a worker (%s); retrying it once", task.name, exc)
                    self._launch(task, attempt + 1)
                    continue
                raise _twice(f"step {task.name}", task.blend, exc) from None
            finally:
                future.release()
            _write_tree(task.out_dir, files)  # only bytes whose sha256 checked out
            return StepDone(task.name, out["data"], out["seconds"], out["timeline"])

    def close(self) -> None:
        for future in self._running:
            future.cancel()
        self._running.clear()
        self.client.close()
        if self.cluster is not None:
            if self.level > logging.DEBUG:  # a busy worker killed at the end costs the bake nothing
                logging.getLogger("distributed").setLevel(logging.ERROR)
            self.cluster.close()
