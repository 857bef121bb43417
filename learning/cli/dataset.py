"""``bitesim dataset``: generate the labelled dataset (trials + observations), resumable, in
parallel.

Run the grid foods x scenes x actions x trials (default: the original dataset's 16 x 3 x 6 x
10) and store each trial's record and pre-acquisition RGB-D observation as it finishes
(docs/dataset.md). Interrupt at any time; rerunning the same command continues where it
stopped.
"""

from __future__ import annotations

import argparse

from learning.cli import options


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="dataset directory")
    for flag in ("--foods", "--scenes", "--actions"):
        options.add_names(p, flag, flag[2:])
    p.add_argument(
        "--trials", type=int, default=10, help="trials per food, scene and action (default 10)"
    )
    options.add_seed(p)
    options.add_skewer(p)
    p.add_argument("--primitive", default=None, metavar="FILE",
                   help="a primitives YAML file defining every action run (default: the six "
                        "canonical ones)")  # fmt: skip
    options.add_workers(p, what="local processes")
    options.add_value(p, "--ray", "ADDRESS", "run as Ray tasks on an existing cluster (`auto`: "
                      "the one this machine is in)")  # fmt: skip
    options.add_flag(p, "--quiet", "no progress bar")
    options.add_flag(p, "--force", "allow a grid of more than 20000 trials")
    p.set_defaults(func=run, output_dirs=("out",))


def run(args: argparse.Namespace) -> int:
    from manipulation.dataset.generate import TrialModel, generate_dataset
    from manipulation.dataset.grid import DatasetGrid
    from manipulation.errors import ConfigError

    kwargs = {
        name: tuple(value)
        for name, value in (
            ("foods", args.foods),
            ("scenes", args.scenes),
            ("actions", args.actions),
        )
        if value is not None
    }
    grid = DatasetGrid(**kwargs, trials=args.trials, master_seed=args.seed)
    from manipulation.user_input import MAX_TRIALS_UNFORCED, check_run_size

    check_run_size("trials (foods x scenes x actions x --trials)", grid.size,
                   MAX_TRIALS_UNFORCED, args.force)  # fmt: skip
    if args.ray is not None and args.workers is not None:
        raise ConfigError("--workers", args.workers, "not given with --ray (Ray schedules)")
    model = TrialModel(options.skewer_config(args), args.primitive)
    result = generate_dataset(
        args.out, grid, args.workers, args.ray, progress=not args.quiet, model=model
    )
    from manipulation.dataset.store import load_dataset

    data = load_dataset(args.out)
    table = data.trials
    print(
        f"{args.out}: {len(table)} trials ({int(table['success'].sum())} successes); "
        f"ran {result.ran} now, {result.already_done} were already stored; "
        f"{result.wall_time_s:.1f} s"
    )
    print(f"  table: {result.trials_path}\n  manifest: {data.root / 'manifest.json'}")
    return 0
