"""Benchmark: wall time per full trial (build + plan + simulate) over foods x actions.

Target (issue: Execution): median <= 1.0 s per trial on one core. Reports the real-time
factor (simulated s per wall s of the simulation) and where the time goes: station build,
planning, Drake's AdvanceTo (plant dynamics, hydroelastic contact, SAP solve, and the arm's
systems), the skewer model's per-step update; and, from a cProfile of a subset, the share
of AdvanceTo spent in Drake's C++ (the rest: the Python juice film).
Run: ``taskset -c 0 .venv/bin/python bench/bench_trial.py [--scene isolated] [--seeds 1]``.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics

from machine_info import describe

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")

ACTIONS = ["VS-0", "VS-90", "TV-0", "TV-90", "TA-0", "TA-90"]


def main() -> None:
    from manipulation.dataset.store import WALL_CLOCK_COLUMNS
    from manipulation.execute import run_trial
    from manipulation.foods import food_names

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="isolated")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--profile-trials", type=int, default=12)
    args = ap.parse_args()
    run_trial(args.scene, "carrot", "VS-90", 0)  # warm imports and caches
    records = []
    for food in food_names():
        for action in ACTIONS:
            for seed in range(args.seeds):
                records.append(run_trial(args.scene, food, action, seed))
    planned = [r for r in records if r.sim_time_s > 0]

    def med(key, rs=records):
        return statistics.median(getattr(r, key) for r in rs)

    print(
        f"machine: {describe(('drake',))}, scene {args.scene}, "
        f"{len(records)} trials ({len(planned)} simulated)"
    )
    print("\n| quantity | median | p90 |\n|---|---|---|")
    for key in (*WALL_CLOCK_COLUMNS, "sim_time_s"):
        rs = (
            planned
            if key in ("wall_sim_s", "wall_advance_s", "wall_skewer_s", "sim_time_s")
            else records
        )
        vals = sorted(getattr(r, key) for r in rs)
        print(f"| {key} | {statistics.median(vals):.3f} | {vals[int(0.9 * (len(vals) - 1))]:.3f} |")
    rtf = statistics.median(r.sim_time_s / r.wall_sim_s for r in planned)
    print(f"\nreal-time factor of the simulation (median): {rtf:.2f}")
    total = sum(r.wall_time_s for r in records)
    parts = {
        k: sum(getattr(r, k) for r in records) / total
        for k in ("wall_build_s", "wall_plan_s", "wall_advance_s", "wall_skewer_s")
    }
    print(
        "share of total wall time: "
        + ", ".join(f"{k[5:-2]} {v:.0%}" for k, v in parts.items())
        + f", other {1 - sum(parts.values()):.0%}"
    )
    reasons: dict[str, int] = {}
    for r in records:
        reasons[r.reason] = reasons.get(r.reason, 0) + 1
    print(f"outcomes: {reasons}")

    profiler = cProfile.Profile()
    subset = [
        (f, a) for f in food_names()[:: max(1, 16 // args.profile_trials)] for a in ("VS-90",)
    ][: args.profile_trials]
    profiler.enable()
    for food, action in subset:
        run_trial(args.scene, food, action, 0)
    profiler.disable()
    stats = pstats.Stats(profiler)
    by_name = {}
    for (filename, _, name), (_, _, tottime, cumtime, _) in stats.stats.items():
        by_name.setdefault((os.path.basename(filename), name), [0.0, 0.0])
        by_name[(os.path.basename(filename), name)][0] += tottime
        by_name[(os.path.basename(filename), name)][1] += cumtime
    advance = sum(v[1] for (f, n), v in by_name.items() if "AdvanceTo" in n)
    own = sum(v[0] for (f, n), v in by_name.items() if "AdvanceTo" in n)
    print(
        f"profile of {len(subset)} trials: AdvanceTo {advance:.2f} s, of which Drake's C++ "
        f"(plant, hydroelastic contact, SAP, the arm's TrajectorySource and InverseDynamics) "
        f"{own:.2f} s ({own / max(advance, 1e-9):.0%}); the rest is the Python systems it "
        f"calls (the juice film of wet foods)"
    )


if __name__ == "__main__":
    main()
