"""Run many trials in a pool of warm worker processes or on Ray, with progress (rate, ETA).

Drake systems do not pickle, so workers receive plain trial specs (scene, food, action or
primitive, seed) and return plain records as they finish (:func:`run_specs`, with each
record's index in the specs); :func:`run_trials` puts them back in spec order. The same
spec gives the same record on any backend.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from manipulation.allocator import trial_process_env
from manipulation.errors import BitesimError
from manipulation.pools import WorkerPool

RAY_MAX_RETRIES = 3  # a Ray task whose worker dies is run again this many times
# A worker is replaced after this many trials. It bounds what Drake's C++ objects may
# leave behind: each trial once left ~15 MB (a diagram per trial); on kept stations a
# worker's RSS stays at ~410 MB over 300 observed trials. The restart (Drake import, the
# kept stations' builds and first renders) costs ~1%: never replacing a worker made a
# 576-trial grid no faster (docs/benchmarks.md, "The grid against the code").
TRIALS_PER_WORKER = 100


@dataclass(frozen=True)
class TrialSpec:
    """One trial to run: everything a worker needs, as plain data."""

    scene: str
    food: str
    action: str
    seed: int
    primitive: object = None  # a Primitive to run instead of the named action
    skewer: object = None  # a SkewerConfig to run the skewer model with (None: shipped)


def _run(spec: TrialSpec) -> dict:
    # Drake loads here, in the worker: a parent that only checks its input stays light.
    from manipulation.execute import run_trial

    action = spec.primitive if spec.primitive is not None else spec.action
    return run_trial(spec.scene, spec.food, action, spec.seed, skewer=spec.skewer).as_dict()


def _ray_task(fn, item):
    _init_worker()
    return fn(item)


def ray_map(
    fn,
    items: list,
    address: str,
    max_retries: int = RAY_MAX_RETRIES,
    calls_per_worker: int = TRIALS_PER_WORKER,
):
    """Yield ``fn(item)`` for every item as Ray tasks on the cluster at ``address`` finish
    (a task whose worker dies is retried ``max_retries`` times). ``fn`` must be a
    module-level function of plain, picklable data."""
    try:
        import ray
    except ImportError as err:
        raise BitesimError("--ray needs the ray package: pip install -e '.[ray]'") from err
    try:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise BitesimError(f"--ray {address}: cannot connect to a Ray cluster ({err})") from err
    # Its workers start as the pool's do: on jemalloc where this machine has it (a node
    # without the library at that path says so in its worker log and runs without it).
    env = trial_process_env()
    task = ray.remote(
        max_retries=max_retries,
        retry_exceptions=False,
        num_cpus=1,
        max_calls=calls_per_worker,
        runtime_env={"env_vars": env} if env else None,
    )(_ray_task)
    pending = [task.remote(fn, item) for item in items]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    # The task's own exception, as the pool would raise it (Ray's wrapper
                    # carries the remote traceback in its message).
                    cause = getattr(err, "cause", None)
                    if isinstance(cause, BaseException):
                        raise cause from None
                    raise
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def _init_worker() -> None:
    os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
    import pydrake.all  # noqa: F401  (import once per worker, ~0.6 s)


def _run_indexed(job: tuple[int, TrialSpec]) -> tuple[int, dict]:
    index, spec = job
    return index, _run(spec)


def run_specs(
    specs: Iterable[TrialSpec],
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
    ray_address: str | None = None,
) -> Iterator[tuple[int, dict]]:
    """Yield (index in ``specs``, record as a dict) for every trial as it finishes: on a
    local pool of ``workers`` warm processes (default every core), or as Ray tasks on the
    cluster at ``ray_address``. Progress (rate, ETA, success so far) goes to stderr."""
    from tqdm import tqdm

    jobs = list(enumerate(specs))
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs) or 1))
    bar = tqdm(
        total=len(jobs),
        desc=desc,
        unit="trial",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    done = successes = 0
    try:
        if ray_address:
            results = ray_map(_run_indexed, jobs, ray_address)
        else:
            results = trial_pool_map(_run_indexed, jobs, workers)
        for index, record in results:
            done += 1
            successes += bool(record["success"])
            bar.update(1)
            bar.set_postfix(success=f"{successes / done:.0%}")
            yield index, record
    finally:
        bar.close()


def trial_pool_map(fn, items: list, workers: int) -> Iterator:
    """``fn(item)`` for every item on a local pool of trial workers (Drake imported once
    per worker, each replaced after TRIALS_PER_WORKER trials, on jemalloc where the
    machine has it), as they finish."""
    env = trial_process_env()  # jemalloc where the machine has it (manipulation/allocator.py)
    with WorkerPool(workers, _init_worker, max_tasks_per_child=TRIALS_PER_WORKER, env=env) as pool:
        yield from pool.map_unordered(fn, items)


def run_trials(
    specs: Iterable[TrialSpec],
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
    ray_address: str | None = None,
) -> Iterator[dict]:
    """Yield each trial's record (as a dict), in spec order, whatever the backend."""
    specs = list(specs)
    waiting: dict[int, dict] = {}
    next_index = 0
    for index, record in run_specs(specs, workers, progress, desc, ray_address):
        waiting[index] = record
        while next_index in waiting:
            yield waiting.pop(next_index)
            next_index += 1
