"""``bitesim smoke``: scene smoke run: build, settle, report.

Build each scene with each food, simulate the food resting on the plate while the arm holds
its ready pose, and report settling, contact and timing.
"""

from __future__ import annotations

import argparse
import json

from learning.cli import options

DEFAULT_FOODS = ("carrot", "grape", "lettuce")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenes", nargs="+", default=None, help="scene names (default: all)")
    p.add_argument("--foods", nargs="+", default=list(DEFAULT_FOODS), help="food names")
    options.add_seed(p, "trial seed")
    p.add_argument("--duration", type=float, default=1.5, help="simulated seconds (default 1.5)")
    options.add_value(p, "--images", "DIR", "also render the wrist camera's RGB-D view of each "
                      "scene into DIR")  # fmt: skip
    options.add_flag(p, "--json", "print one JSON object per run")
    p.set_defaults(func=run, output_dirs=("images",))


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import ConfigError
    from manipulation.foods import food_names, get_food
    from manipulation.scene_spec import load_scene, scene_names
    from manipulation.user_input import check_names

    scenes = args.scenes or scene_names()
    if len(set(scenes)) != len(scenes):  # names or scene files; each is loaded below
        raise ConfigError("--scenes", " ".join(scenes), "scenes without repeats")
    for name in scenes:
        load_scene(name)  # validate the files before any simulation
    args.foods = check_names("--foods", args.foods, food_names(), "food")
    for name in args.foods:
        get_food(name)
    if not 0.6 <= args.duration <= 30:
        raise ConfigError("--duration", args.duration, "seconds in [0.6, 30]")

    from manipulation.rest import simulate_rest

    header = (
        f"{'scene':9} {'food':14} {'drift_mm':>8} {'clear_mm':>8} {'rise_mm':>7} {'tip_mm':>7} "
        f"{'contact':>7} {'build_s':>7} {'s/sim_s':>7}"
    )
    if not args.json:
        print(header)
    for scene in scenes:
        for food in args.foods:
            report = simulate_rest(
                scene, food, args.seed, args.duration, camera=args.images is not None
            )
            if args.json:
                print(json.dumps(report.as_dict()))
            else:
                print(
                    f"{scene:9} {food:14} {report.settle_drift_mm:8.3f} "
                    f"{report.min_clearance_mm:8.2f} {report.max_rise_mm:7.3f} "
                    f"{report.tip_error_mm:7.3f} "
                    f"{'yes' if report.food_touches_plate else 'NO':>7} "
                    f"{report.build_time_s:7.3f} {report.sim_time_s / report.simulated_s:7.3f}"
                )
            if args.images is not None:
                path = _render(scene, food, args.seed, args.images)
                if not args.json:
                    print(f"  camera view: {path}")
    return 0


def _render(scene_name: str, food_name: str, seed: int, out_dir: str) -> str:
    from pathlib import Path

    from manipulation.camera import save_rgbd_png
    from manipulation.execute import render_observation

    rgb, depth = render_observation(scene_name, food_name, seed)
    return str(save_rgbd_png(rgb, depth, Path(out_dir) / f"{scene_name}_{food_name}_{seed}.png"))
