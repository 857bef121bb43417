"""Run many trials in a pool of warm worker processes, with progress (rate, ETA).

Drake systems do not pickle, so workers receive plain trial specs (scene, food, action,
seed) and return plain records. Results come back in the order of the specs, so the
output does not depend on the number of workers.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class TrialSpec:
    """One trial to run: everything a worker needs, as plain data."""

    scene: str
    food: str
    action: str
    seed: int


def _run(spec: TrialSpec) -> dict:
    from manipulation.execute import run_trial

    return run_trial(spec.scene, spec.food, spec.action, spec.seed).as_dict()


def _init_worker() -> None:
    os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
    import pydrake.all  # noqa: F401  (import once per worker, ~0.6 s)


def run_trials(
    specs: Iterable[TrialSpec],
    workers: int | None = None,
    progress: bool = True,
    desc: str = "trials",
) -> Iterator[dict]:
    """Yield each trial's record (as a dict), in spec order."""
    from tqdm import tqdm

    specs = list(specs)
    workers = max(1, min(workers or os.cpu_count() or 1, len(specs) or 1))
    bar = tqdm(
        total=len(specs),
        desc=desc,
        unit="trial",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    done = successes = 0

    def report(record: dict) -> dict:
        nonlocal done, successes
        done += 1
        successes += bool(record["success"])
        bar.update(1)
        bar.set_postfix(success=f"{successes / done:.0%}")
        return record

    try:
        if workers == 1:
            _init_worker()
            for record in map(_run, specs):
                yield report(record)
            return
        context = mp.get_context("forkserver" if sys.platform != "win32" else "spawn")
        from manipulation.dataset.generate import TRIALS_PER_WORKER

        with context.Pool(
            workers, initializer=_init_worker, maxtasksperchild=TRIALS_PER_WORKER
        ) as pool:
            for record in pool.imap(_run, specs, chunksize=1):
                yield report(record)
    finally:
        bar.close()
