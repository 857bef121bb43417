"""Make (or resume) a dataset: run the grid's missing trials in parallel, store each as it
finishes, consolidate at the end.

Backends: a local process pool (default; every core, workers kept warm: each imports
Drake once, builds a diagram once per kind of trial and loads each trial's piece into it
(manipulation/warm.py), and runs up to TRIALS_PER_WORKER trials before it is replaced) or
Ray tasks
on an existing cluster (``ray_address``; a task whose worker dies is retried). Both run
the same function on the same seeds, so they give the same dataset.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from manipulation.atomic import DirectoryLock
from manipulation.dataset.grid import DatasetGrid, TrialKey
from manipulation.dataset.store import (
    MANIFEST_FILE,
    code_version,
    consolidate,
    done_trial_ids,
    write_part,
)
from manipulation.errors import BitesimError
from manipulation.foods import catalogue_hash
from manipulation.parallel import ray_map, trial_pool_map
from manipulation.skewer_file import skewer_changes
from manipulation.tines import SkewerConfig
from manipulation.user_input import read_json


@dataclass(frozen=True)
class GenerationResult:
    """What a run did: trials run now, trials found already done, wall time, table path."""

    ran: int
    already_done: int
    wall_time_s: float
    trials_path: object


def run_key(job: tuple[TrialKey, SkewerConfig | None]) -> tuple[TrialKey, dict, object, object]:
    """Worker body: one observed trial (its key, and the skewer settings: None for the
    shipped model), as plain data (picklable)."""
    # Drake loads here, in the worker: a parent that only checks its input stays light.
    from manipulation.execute import run_observed_trial

    key, skewer = job
    out = run_observed_trial(key.scene, key.food, key.action, key.seed, skewer=skewer)
    return key, out.record.as_dict(), out.rgb, out.depth


def _pool_results(jobs: list, workers: int):
    return trial_pool_map(run_key, jobs, workers)


def _ray_results(jobs: list, address: str):
    return ray_map(run_key, jobs, address)


RUN_FILE = "run.json"


def _check_compatible(
    root, master_seed: int, catalogue_sha256: str, code: str, will_run: bool, skewer: dict
) -> str:
    """Refuse to add trials to a directory made with another master seed, catalogue,
    skewer settings (``skewer``: :func:`skewer_changes`, {} for the shipped model) or
    code version (the trials would mix two codes under one manifest); returns the code
    version of the directory's trials (``code`` for a new directory). A directory whose
    run file predates the code version (or names another) can still be consolidated, if
    nothing is left to run: its manifest keeps the version its trials were made with."""
    import json

    path = root / RUN_FILE
    this = {"master_seed": master_seed, "catalogue_sha256": catalogue_sha256, "skewer": skewer}
    if not path.is_file():
        path.write_text(json.dumps({**this, "code_version": code}, indent=2) + "\n")
        return code
    before = json.loads(path.read_text())
    for key, value in this.items():
        # A run file from before the skewer settings were recorded was the shipped model's.
        made_with = before.get(key, {} if key == "skewer" else None)
        if made_with != value:
            raise BitesimError(
                f"{root} holds trials made with {key} = {made_with}, this run has "
                f"{value}; use another --out directory (or the same {key})"
            )
    made_by = before.get("code_version") or _manifest_code(root)
    if made_by != code and will_run:
        raise BitesimError(
            f"{root} holds trials made by code {made_by or '(not recorded)'}, this is "
            f"{code}: adding trials would mix two codes in one dataset; use another --out "
            "directory (or that code)"
        )
    return made_by or code


def _manifest_code(root) -> str | None:
    """The code version an existing manifest names, if there is one."""
    path = root / MANIFEST_FILE
    if not path.is_file():
        return None
    manifest = read_json(path, "dataset manifest", "the JSON manifest bitesim wrote")
    return manifest.get("code_version") if isinstance(manifest, dict) else None


def generate_dataset(
    root,
    grid: DatasetGrid | None = None,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    skewer: SkewerConfig | None = None,
) -> GenerationResult:
    """Run every trial of ``grid`` (default: the full grid) not yet under ``root``; consolidate.

    ``skewer``: the skewer model's settings (None: the shipped model); the manifest records
    the fields they change. Safe to interrupt at any point: finished trials are on disk;
    rerunning continues (with the same settings only). A second run into the same directory
    while this one runs is refused.
    """
    from pathlib import Path

    grid = DatasetGrid() if grid is None else grid
    root = Path(root)
    with DirectoryLock(root, "bitesim dataset"):  # one writer; stale temporaries removed
        return _generate(root, grid, workers, ray_address, progress, skewer)


def _generate(root, grid: DatasetGrid, workers, ray_address, progress, skewer) -> GenerationResult:
    from tqdm import tqdm

    t0 = time.perf_counter()
    done = done_trial_ids(root)
    keys = [k for k in grid.keys() if k.trial_id not in done]
    already = grid.size - len(keys)
    changes = skewer_changes(skewer) if skewer is not None else {}
    made_by = _check_compatible(
        root, grid.master_seed, catalogue_hash(), code_version(), bool(keys), changes
    )
    manifest = {
        "code_version": made_by,
        "catalogue_sha256": catalogue_hash(),
        "master_seed": grid.master_seed,
        "grid": grid.as_record(),
        "skewer": changes,
        "observation": "wrist RGB-D at the pre-grasp pose, before contact (docs/dataset.md)",
    }
    if keys:
        workers = max(1, min(workers or os.cpu_count() or 1, len(keys)))
        bar = tqdm(
            total=len(keys),
            desc=f"dataset ({'ray' if ray_address else f'{workers} workers'})",
            unit="trial",
            disable=not progress,
            file=sys.stderr,
            dynamic_ncols=True,
        )
        if already:
            bar.write(f"resuming: {already} of {grid.size} trials already stored in {root}")
        successes = 0
        jobs = [(key, skewer) for key in keys]
        results = _ray_results(jobs, ray_address) if ray_address else _pool_results(jobs, workers)
        try:
            for n, (key, record, rgb, depth) in enumerate(results, start=1):
                record["trial"] = key.k
                write_part(root, key.trial_id, record, rgb, depth)
                successes += bool(record["success"])
                bar.update(1)
                bar.set_postfix(success=f"{successes / n:.0%}")
        finally:
            bar.close()
    trials_path = consolidate(root, manifest)
    return GenerationResult(len(keys), already, time.perf_counter() - t0, trials_path)
