"""``bitesim sweep``: a primitive validation report over foods x scenes x seeds."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run one primitive over foods and scenes (validation report)",
        description="Run a primitive over all foods and scenes for N seeds in parallel and "
        "write the success rate per food and scene with the failure reasons.",
    )
    p.add_argument("--action", default="VS-90", help="primitive name (default VS-90)")
    p.add_argument("--foods", nargs="+", default=None, help="foods (default: all)")
    p.add_argument("--scenes", nargs="+", default=None, help="scenes (default: all)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per food and scene (default 3)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--out", default="out/sweep", help="output directory (default out/sweep)")
    p.set_defaults(func=run, output_dirs=("out",))


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import ConfigError
    from manipulation.foods import food_names
    from manipulation.primitives import get_primitive
    from manipulation.scene_spec import load_scene, scene_names
    from manipulation.sweep import run_sweep, write_report
    from manipulation.user_input import check_names

    get_primitive(args.action)
    foods = check_names("--foods", args.foods or food_names(), food_names(), "food")
    scenes = args.scenes or scene_names()
    if len(set(scenes)) != len(scenes):
        raise ConfigError("--scenes", " ".join(scenes), "names without repeats")
    for s in scenes:
        load_scene(s)
    if not 1 <= args.seeds <= 1000:
        raise ConfigError("--seeds", args.seeds, "an integer in [1, 1000]")
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", args.workers, "a positive integer")
    table, records = run_sweep(args.action, foods, scenes, args.seeds, args.workers)
    paths = write_report(table, records, Path(args.out), args.action)
    print(paths[1].read_text())
    print("written: " + ", ".join(str(p) for p in paths))
    return 0
