"""``bitesim sweep``: validate primitives over foods and scenes: rates, paired comparison,
parameter study, report.html.

Run primitives (built-in names and/or primitive files) over foods and scenes on the same
seeds, in parallel (or on Ray), resuming from the output directory's journal. Writes the
success rate per primitive, food and scene with Wilson intervals, failure reasons, planning
failures and costs; with --compare, the paired difference against a baseline; with --vary, a
parameter study; and report.html with the tables, the plots and Meshcat replays of one
failure and one success per primitive and food.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from learning.cli import options


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--action", nargs="+", default=None, help="built-in primitive names")
    p.add_argument(
        "--primitive",
        nargs="+",
        default=None,
        metavar="FILE",
        help="primitive files (the form of manipulation/primitives.yaml); every primitive "
        "in them runs",
    )
    p.add_argument(
        "--compare",
        default=None,
        metavar="BASELINE",
        help="baseline primitive (a name; added if not already given): paired differences",
    )
    p.add_argument(
        "--vary",
        nargs="+",
        default=None,
        metavar="FIELD=LO:HI:N",
        help="parameter study of the one primitive given: one or two fields over evenly "
        "spaced values, e.g. pitch_rad=0:0.6:7",
    )
    options.add_names(p, "--foods", "foods")
    options.add_names(p, "--scenes", "scenes")
    p.add_argument("--seeds", type=int, default=3, help="seeds per food and scene (default 3)")
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    options.add_skewer(p)
    options.add_workers(p, what="processes")
    options.add_value(p, "--ray", "ADDRESS", "run on this Ray cluster")
    options.add_flag(p, "--no-replays", "skip the Meshcat replays")
    options.add_flag(p, "--force", "allow more than 20000 trials")
    p.add_argument("--out", default="out/sweep", help="output directory (default out/sweep)")
    p.set_defaults(func=run, output_dirs=("out",))


def resolve_primitives(actions, files, baseline):
    """The primitives named or in files, in the order given, the baseline added last if
    it is not among them."""
    from manipulation.errors import ConfigError
    from manipulation.primitives import get_primitive, load_primitives

    prims = [get_primitive(a) for a in actions or []]
    for f in files or []:
        prims += load_primitives(f)
    if baseline is not None and baseline not in [p.name for p in prims]:
        prims.append(get_primitive(baseline))
    if not prims:
        prims = [get_primitive("VS-90")]
    names = [p.name for p in prims]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError("--action/--primitive", dupes[0], "primitives with distinct names")
    return prims


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import ConfigError
    from manipulation.foods import food_names
    from manipulation.scene_spec import load_scene, scene_names
    from manipulation.sweep import SweepConfig, Variation, run_sweep
    from manipulation.sweep_report import write_report
    from manipulation.user_input import check_names

    prims = resolve_primitives(args.action, args.primitive, args.compare)
    foods = check_names("--foods", args.foods or food_names(), food_names(), "food")
    scenes = args.scenes or scene_names()
    if len(set(scenes)) != len(scenes):
        raise ConfigError("--scenes", " ".join(scenes), "names without repeats")
    for s in scenes:
        load_scene(s)
    if not 1 <= args.seeds <= 1000:
        raise ConfigError("--seeds", args.seeds, "an integer in [1, 1000]")
    if not 0 <= args.first_seed < 2**63 - 1000:
        raise ConfigError("--first-seed", args.first_seed, "an integer in [0, 2^63 - 1000)")
    vary = tuple(Variation.parse(v) for v in args.vary or ())
    if vary and len(prims) != 1:
        raise ConfigError("--vary", [p.name for p in prims], "exactly one primitive to vary")
    config = SweepConfig(
        primitives=tuple(prims),
        foods=tuple(foods),
        scenes=tuple(scenes),
        seeds=args.seeds,
        first_seed=args.first_seed,
        baseline=args.compare,
        vary=vary,
        workers=args.workers,
        ray_address=args.ray,
        skewer=options.skewer_config(args),
    )
    from manipulation.user_input import MAX_TRIALS_UNFORCED, check_run_size

    check_run_size("trials (primitives x foods x scenes x --seeds)", len(config.specs()),
                   MAX_TRIALS_UNFORCED, args.force)  # fmt: skip
    out = Path(args.out)
    result = run_sweep(config, out)
    writer = None
    if not args.no_replays:
        from manipulation.replay import record_sweep_replay as writer
    paths = write_report(result, out, writer)
    for name in ("compare.md", "study.md", "summary.md"):
        if (out / name).is_file():
            print((out / name).read_text())
            break
    print(f"{result.ran} trials run, {result.reused} reused from {out / 'trials.jsonl'}")
    print(f"report: {out / 'report.html'} ({len(paths)} files written)")
    return 0
