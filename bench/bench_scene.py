"""Benchmark: build one scene and simulate 1 s of a food resting on the plate, per food.

Target (issue: Foundation): <= 0.3 s wall per simulated second at the default time step.
Reference measured in the same run: Drake's MultibodyPlantConfig defaults (1 ms, lagged).
Run: ``.venv/bin/python bench/bench_scene.py [--scene isolated] [--repeats 3]``; prints a
Markdown table to paste into docs/benchmarks.md. Pin to one core with ``taskset -c 0``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

from machine_info import describe

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")


def measure(scene_name: str, food_name: str, seed: int, **plant_changes) -> tuple[float, float]:
    """(build seconds, wall seconds per simulated second) for one food at rest."""
    from pydrake.systems.analysis import Simulator

    from manipulation.scene_spec import load_scene
    from manipulation.station import StationOptions
    from manipulation.trial_setup import setup_trial, station_for

    scene = load_scene(scene_name)
    if plant_changes:
        scene = replace(scene, plant=replace(scene.plant, **plant_changes))
    setup = setup_trial(scene, food_name, seed)
    t0 = time.perf_counter()
    station = station_for(setup, StationOptions(camera=None), fresh=True)
    build = time.perf_counter() - t0
    simulator = Simulator(station.diagram, station.create_context())
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(1.0)
    return build, time.perf_counter() - t0


def main() -> None:
    from manipulation.foods import food_names

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="isolated")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {describe(('drake',))}; scene {args.scene}")
    print(
        "\n| food | build s | s per sim s (default: 5 ms, sap) "
        "| s per sim s (Drake default: 1 ms, lagged) |"
    )
    print("|---|---|---|---|")
    all_default = []
    for food in food_names():
        runs = [measure(args.scene, food, seed) for seed in range(args.repeats)]
        ref = [
            measure(
                args.scene,
                food,
                seed,
                time_step=0.001,
                discrete_contact_approximation="lagged",
                sap_near_rigid_threshold=1.0,
            )
            for seed in range(args.repeats)
        ]
        build = statistics.median(r[0] for r in runs)
        sim = statistics.median(r[1] for r in runs)
        all_default.append(sim)
        print(f"| {food} | {build:.3f} | {sim:.3f} | {statistics.median(r[1] for r in ref):.3f} |")
    print(
        f"\nmedian over foods (default): {statistics.median(all_default):.3f} s per simulated s; "
        f"worst {max(all_default):.3f}"
    )


if __name__ == "__main__":
    main()
