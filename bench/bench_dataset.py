"""Benchmark: dataset generation throughput, 1 vs 2 local workers, and Ray vs the pool.

Targets (issue: Dataset): 2 workers >= 1.8x one; Ray within 15% of the local pool on the
same grid. Every run generates the same grid into a fresh directory (so nothing is
resumed) through the same entry point as ``bitesim dataset``; Ray runs against a local
2-CPU cluster started here (with its own auth token, as Ray >= 2.61 requires). The machine
must be otherwise idle for the numbers to mean anything.
Run: ``.venv/bin/python bench/bench_dataset.py [--foods apple banana grape] [--trials 2]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from machine_info import describe

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")


def _run(out: Path, grid, workers=None, ray_address=None) -> float:
    from manipulation.dataset.generate import generate_dataset

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    result = generate_dataset(out, grid, workers=workers, ray_address=ray_address, progress=False)
    elapsed = time.perf_counter() - t0
    assert result.ran == grid.size
    return elapsed


def main() -> None:
    from manipulation.dataset.grid import DatasetGrid

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--foods", nargs="+", default=["apple", "banana", "grape", "lettuce"])
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    grid = DatasetGrid(foods=tuple(args.foods), trials=args.trials, master_seed=0)
    tmp = Path(tempfile.mkdtemp(prefix="bench_dataset_"))
    rows = []
    for workers in (1, 2):
        t = _run(tmp / f"pool{workers}", grid, workers=workers)
        rows.append((f"local pool, {workers} worker(s)", t))
    if not args.no_ray:
        from manipulation.dataset.ray_local import local_ray_cluster

        with local_ray_cluster(num_cpus=2) as (address, env):
            os.environ["RAY_AUTH_TOKEN"] = env["RAY_AUTH_TOKEN"]
            t = _run(tmp / "ray", grid, ray_address=address)
            rows.append(("Ray tasks, local 2-CPU cluster", t))
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"machine: {describe(('drake', 'ray'))}")
    print(
        f"grid: {len(grid.foods)} foods x 3 scenes x 6 actions x {grid.trials} = {grid.size} "
        "trials (each: build, observe, plan, simulate, store)"
    )
    print("\n| backend | wall s | trials/s | vs 1 worker |\n|---|---|---|---|")
    base = rows[0][1]
    for name, t in rows:
        print(f"| {name} | {t:.1f} | {grid.size / t:.2f} | {base / t:.2f}x |")
    if len(rows) == 3:
        print(f"\nRay / pool (2 workers) wall time: {rows[2][1] / rows[1][1]:.3f}")


if __name__ == "__main__":
    main()
