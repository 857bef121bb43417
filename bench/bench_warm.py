"""Benchmark: a trial on a kept (warm) station against one on a fresh build, paired.

The dataset's trial (``run_observed_trial``: build or load, render the observation, plan,
simulate) over every food x the six actions in one scene, one process, in rounds that
alternate the two ways: ``fresh`` clears the kept stations before every trial (each builds
its own diagram, as before manipulation/warm.py), ``warm`` keeps them. Reports the mean
wall time per trial, of which the build (or load) with the observation, the planning and the
simulation, per round, and the ratio; and checks that both ways gave the same labels.
Run: ``taskset -c 0 .venv/bin/python bench/bench_warm.py [--scene isolated] [--rounds 2]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from machine_info import describe

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")

ACTIONS = ["VS-0", "VS-90", "TV-0", "TV-90", "TA-0", "TA-90"]


def _round(trials, fresh: bool):
    from manipulation import warm
    from manipulation.execute import run_observed_trial

    warm.clear()
    records, tic = [], time.perf_counter()
    for scene, food, action, seed in trials:
        if fresh:
            warm.clear()
        records.append(run_observed_trial(scene, food, action, seed).record)
    return records, time.perf_counter() - tic


def main() -> None:
    from manipulation.execute import run_observed_trial
    from manipulation.foods import food_names

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="isolated")
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    print(describe(("drake",)))
    run_observed_trial(args.scene, "carrot", "VS-90", 0)  # imports, caches, VTK start-up
    trials = [(args.scene, f, a, 0) for f in food_names() for a in ACTIONS]
    print(f"{len(trials)} trials per run ({args.scene}, seed 0), rounds alternate fresh/warm\n")
    print("| round | way | wall s | s/trial | build or load + observation | plan | simulate |")
    print("|---|---|---|---|---|---|---|")
    totals = {"fresh": [], "warm": []}
    labels = {}
    for k in range(1, args.rounds + 1):
        for way in ("fresh", "warm"):
            records, wall = _round(trials, fresh=way == "fresh")
            totals[way].append(wall)
            build, plan, sim = (
                statistics.mean(getattr(r, f) for r in records)
                for f in ("wall_build_s", "wall_plan_s", "wall_sim_s")
            )
            print(
                f"| {k} | {way} | {wall:.1f} | {wall / len(trials):.3f} | {build:.3f} "
                f"| {plan:.3f} | {sim:.3f} |"
            )
            labels.setdefault(way, [(r.success, r.reason) for r in records])
    ratios = [w / f for f, w in zip(totals["fresh"], totals["warm"], strict=True)]
    print(f"\nwarm / fresh wall time per round: {', '.join(f'{r:.3f}' for r in ratios)}")
    same = labels["fresh"] == labels["warm"]
    print(f"labels identical both ways: {same}")


if __name__ == "__main__":
    main()
