"""Do the labels converge in the plant's time step? Paired re-simulation at several steps.

Re-runs the first ``--k`` trials of every selected (food, scene, action) cell of the shipped
dataset, on the same seeds, once per time step in ``--steps``: the three scene files are
copied with only ``plant_config.time_step`` changed, and each trial runs on the copy of its
scene. Prints, per step, the successes and failure reasons, how many labels differ from the
shipped ones (made at the scenes' own step) and from the finest step's, and the projected
calibration (as ``bench/resimulate_shipped.py``). A model whose outcome is physics, not
numerics, changes fewer labels with every halving of the step.

Run from the root of the tree whose code you want to test:
``.venv/bin/python bench/bench_timestep.py [--steps 0.01 0.005 0.0025 0.00125] [--k 1]
[--foods apple banana] [--workers 2] [--write FILE.md]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from machine_info import describe, publish
from resimulate_shipped import (
    CALIBRATION_FOODS,
    progress,
    projected_calibration,
    shipped_trials,
)

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
sys.path.insert(0, os.getcwd())  # the code under test, ahead of the editable install


def scene_copies_with(root: Path, key: str, value: float) -> dict[str, Path]:
    """The shipped scene files with ``plant_config``'s numeric field ``key`` set to
    ``value``, written below ``root``."""
    from manipulation.scene_spec import scene_names, scene_text_with

    out = root / f"{key}_{value:g}"
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for name in scene_names():
        files[name] = out / f"{name}.yaml"
        files[name].write_text(scene_text_with(name, key, value))
    return files


def scene_copies(root: Path, dt: float) -> dict[str, Path]:
    """The shipped scene files with ``time_step`` set to ``dt``, written below ``root``."""
    return scene_copies_with(root, "time_step", dt)


def _label(job: tuple) -> tuple[str, float, bool, str]:
    from manipulation.execute import run_trial

    trial_id, dt, scene_file, food, action, seed = job
    record = run_trial(scene_file, food, action, int(seed))
    return trial_id, dt, bool(record.success), record.reason


def main() -> None:

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=float, nargs="+", default=[0.01, 0.005, 0.0025, 0.00125])
    ap.add_argument("--foods", nargs="+", default=list(CALIBRATION_FOODS))
    ap.add_argument("--k", type=int, default=1, help="trials per (food, scene, action) cell")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dataset", type=Path, default=Path("data/dataset"))
    ap.add_argument("--out", type=Path, default=None, help="Parquet of every label")
    ap.add_argument("--write", type=Path, default=None, help="also write the report here")
    args = ap.parse_args()
    stored, chosen = shipped_trials(args.dataset, args.k, args.foods)
    steps = sorted(set(args.steps), reverse=True)
    with tempfile.TemporaryDirectory() as tmp:
        files = {dt: scene_copies(Path(tmp), dt) for dt in steps}
        jobs = [
            (r.trial_id, dt, str(files[dt][r.scene]), r.food, r.action, r.seed)
            for dt in steps
            for r in chosen.itertuples()
        ]
        tic = time.perf_counter()
        with ProcessPoolExecutor(args.workers) as pool:
            done = progress(pool.map(_label, jobs, chunksize=2), len(jobs), "re-simulating")
            results = list(done)
        wall = time.perf_counter() - tic
    labels = {(tid, dt): (ok, reason) for tid, dt, ok, reason in results}
    for dt in steps:
        chosen[f"ok_{dt:g}"] = [labels[(t, dt)][0] for t in chosen.trial_id]
        chosen[f"reason_{dt:g}"] = [labels[(t, dt)][1] for t in chosen.trial_id]
    if args.out is not None:
        chosen.to_parquet(args.out)
    finest = f"ok_{steps[-1]:g}"
    lines = [
        f"# Labels against the plant's time step ({len(chosen)} shipped trials per step)",
        "",
        f"machine: {describe(('drake',))}; {len(jobs)} trials in {wall:.0f} s on "
        f"{args.workers} workers; foods: {' '.join(args.foods)}; first {args.k} trial(s) "
        "of every cell",
        "",
        "| time step | successes | differ from shipped | differ from finest | reasons "
        "| projected pooled Spearman / MAE / cells >= 0.97 |",
        "|---|---|---|---|---|---|",
    ]
    for dt in steps:
        ok = chosen[f"ok_{dt:g}"]
        reasons = chosen[f"reason_{dt:g}"].value_counts().to_dict()
        cal = projected_calibration(stored, chosen, ok, chosen[f"reason_{dt:g}"])
        pooled = cal.pooled
        reason_text = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
        lines.append(
            f"| {dt * 1000:g} ms | {int(ok.sum())} | {int((ok != chosen.success).sum())} "
            f"| {int((ok != chosen[finest]).sum())} | {reason_text} "
            f"| {pooled.spearman:.3f} / {pooled.mae:.3f} / {len(cal.saturated_cells)} |"
        )
    publish(lines, args.write)


if __name__ == "__main__":
    main()
