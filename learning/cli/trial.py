"""``bitesim trial``: simulate one acquisition (forces, timings, replay).

Plan a primitive for one food in one scene and simulate it in Drake; the physics decides
success. Prints the outcome, forces, depths and wall times.
"""

from __future__ import annotations

import argparse
import json

from learning.cli import options


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_trial(p, food="carrot", action="VS-90")
    options.add_skewer(p)
    options.add_flag(p, "--from-home", "simulate the approach from the ready pose too")
    options.add_value(p, "--replay", "FILE.html", "write a self-contained Meshcat replay")
    options.add_value(p, "--plot", "FILE.png", "plot tine force, food and tip height against time")
    options.add_flag(p, "--json", "print one JSON object")
    p.set_defaults(func=run, output_files=("plot", "replay"))


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import ConfigError
    from manipulation.execute import ExecutionConfig, TrialLog, run_trial
    from manipulation.foods import get_food
    from manipulation.primitives import get_primitive
    from manipulation.scene_spec import load_scene

    get_food(args.food)
    load_scene(args.scene)
    get_primitive(args.action, args.primitive)
    skewer = options.skewer_config(args)
    for option, suffix in (("--replay", ".html"), ("--plot", ".png")):
        value = getattr(args, option[2:])
        if value is not None and not value.endswith(suffix):
            raise ConfigError(option, value, f"a file name ending in {suffix}")
    config = ExecutionConfig(from_home=args.from_home)
    log = TrialLog() if args.plot else None
    kwargs = dict(config=config, primitive_file=args.primitive, log=log, skewer=skewer)
    if args.replay:
        from manipulation.replay import record_trial_html

        record, replay_path = record_trial_html(
            args.replay, args.scene, args.food, args.action, args.seed, **kwargs
        )
    else:
        record, replay_path = (
            run_trial(args.scene, args.food, args.action, args.seed, **kwargs),
            None,
        )
    plot_path = None
    if args.plot:
        from manipulation.plots import plot_trial

        plot_path = plot_trial(log, record, args.plot)
    if args.json:
        out = record.summary()
        out["events"] = record.as_dict()["events"]
        print(json.dumps(out))
        return 0
    verdict = "SUCCESS" if record.success else f"FAILURE ({record.reason})"
    print(f"{record.food} / {record.action} / {record.scene} / seed {record.seed}: {verdict}")
    if record.reason == "planning_failed":
        print(f"  planning: {record.plan}")
    print(
        f"  tines punctured {record.tines_punctured}, peak tine force {record.peak_force_n:.2f} N, "
        f"insert depth {record.insert_depth_mm:.1f} mm, final food height "
        f"{record.final_height_mm:.1f} mm, peak juice-film pull {record.peak_film_n:.2f} N"
    )
    for e in record.as_dict()["events"]:
        print(
            f"  t={e['time_s']:.3f}s {e['tine']} {e['kind']} (depth {1000 * e['depth_m']:.1f} mm,"
            f" force {e['force_n']:.2f} N)"
        )
    print(
        f"  simulated {record.sim_time_s:.2f} s; wall {record.wall_time_s:.2f} s (build "
        f"{record.wall_build_s:.2f}, plan {record.wall_plan_s:.2f}, simulate "
        f"{record.wall_sim_s:.2f})"
    )
    for label, path in (("replay", replay_path), ("plot", plot_path)):
        if path:
            print(f"  {label}: {path}")
    return 0
