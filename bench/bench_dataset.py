"""Benchmark: dataset generation throughput, 1 vs 2 local workers, and Ray vs the pool.

Targets (issue: Dataset): 2 workers >= 1.8x one; Ray within 15% of the local pool on the
same grid. Every run generates the same grid into a fresh directory (so nothing is
resumed) through the same entry point as ``bitesim dataset``; Ray runs against a local
2-CPU cluster started here (with its own auth token, as Ray >= 2.61 requires). The machine
must be otherwise idle for the numbers to mean anything. ``--repeat N`` runs the 2-worker
pool and Ray alternately N times (pool, Ray, pool, Ray, ...; a fresh Ray cluster for each
Ray run, its start-up not timed) and reports every pair, so that a slow spell of a shared
host shows as spread instead of as a difference between the backends.
Run: ``.venv/bin/python bench/bench_dataset.py [--foods apple banana grape] [--trials 2]
[--repeat 2] [--skip-single]``.
"""

from __future__ import annotations

import argparse
import os
import secrets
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


TOKEN = secrets.token_hex(32)  # one for every cluster of this run (see local_ray_cluster)


def _ray_run(out: Path, grid) -> float:
    from manipulation.dataset.ray_local import local_ray_cluster

    with local_ray_cluster(num_cpus=2, token=TOKEN) as (address, env):
        os.environ["RAY_AUTH_TOKEN"] = env["RAY_AUTH_TOKEN"]
        try:
            return _run(out, grid, ray_address=address)
        finally:
            import ray

            ray.shutdown()  # before the cluster stops, or the driver dies with it


def main() -> None:
    import statistics

    from manipulation.dataset.grid import DatasetGrid

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--foods", nargs="+", default=["apple", "banana", "grape", "lettuce"])
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--repeat", type=int, default=1, help="alternating pool / Ray rounds")
    ap.add_argument("--skip-single", action="store_true", help="no 1-worker run")
    args = ap.parse_args()
    grid = DatasetGrid(foods=tuple(args.foods), trials=args.trials, master_seed=0)
    tmp = Path(tempfile.mkdtemp(prefix="bench_dataset_"))
    single = None if args.skip_single else _run(tmp / "pool1", grid, workers=1)
    if single is not None:
        print(f"1 worker: {single:.1f} s", flush=True)
    pairs = []
    for _ in range(max(1, args.repeat)):
        pool = _run(tmp / "pool2", grid, workers=2)
        ray_t = None if args.no_ray else _ray_run(tmp / "ray", grid)
        pairs.append((pool, ray_t))
        ray_text = "-" if ray_t is None else f"{ray_t:.1f} s"
        print(f"round {len(pairs)}: pool {pool:.1f} s, Ray {ray_text}", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"machine: {describe(('drake', 'ray'))}")
    print(
        f"grid: {len(grid.foods)} foods x 3 scenes x 6 actions x {grid.trials} = {grid.size} "
        "trials (each: build, observe, plan, simulate, store)"
    )
    print("\n| round | backend | wall s | trials/s | vs 1 worker |\n|---|---|---|---|---|")
    if single is not None:
        print(f"| - | local pool, 1 worker | {single:.1f} | {grid.size / single:.2f} | 1.00x |")
    for i, (pool, ray_t) in enumerate(pairs, 1):
        for name, t in (("local pool, 2 workers", pool), ("Ray tasks, local 2-CPU cluster", ray_t)):
            if t is None:
                continue
            speedup = f"{single / t:.2f}x" if single is not None else "-"
            print(f"| {i} | {name} | {t:.1f} | {grid.size / t:.2f} | {speedup} |")
    if single is not None:
        pool_median = statistics.median(p for p, _ in pairs)
        print(f"\n2 workers / 1 worker (median pool round): {single / pool_median:.2f}x")
    ratios = [r / p for p, r in pairs if r is not None]
    if ratios:
        listed = ", ".join(f"{r:.3f}" for r in ratios)
        print(f"Ray / pool wall time per round: {listed}; median {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    main()
