"""``bitesim paper``: the paper's evaluation side by side with its published numbers."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from manipulation.errors import BitesimError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "paper",
        help="reproduce the paper's tables and claims side by side (docs/paper_comparison.md)",
        description="Run the bandit evaluation on the real robot's success table (synthetic "
        "linear contexts) and on the shipped simulated dataset, score it under every reading "
        "of what the paper leaves open, check the paper's claims and write "
        "docs/paper_comparison.md with CSV tables and Pareto plots.",
    )
    p.add_argument(
        "--doc",
        type=Path,
        default=Path("docs/paper_comparison.md"),
        metavar="FILE",
        help="the Markdown report (default docs/paper_comparison.md)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("docs/paper"),
        metavar="DIR",
        help="CSV tables and PNG plots (default docs/paper)",
    )
    p.add_argument(
        "--original",
        type=Path,
        help="also the original public format (.npy/.csv rows [features, action, loss, "
        "food, scene])",
    )
    p.add_argument("--no-shipped", action="store_true", help="skip the shipped simulated dataset")
    p.add_argument(
        "--real-dim",
        type=int,
        default=2048,
        metavar="D",
        help="context dimension of the real table's synthetic contexts (2048)",
    )
    p.add_argument(
        "--real-seeds",
        type=int,
        default=5,
        metavar="N",
        help="seeds of the real table: new synthetic contexts and master seed each "
        "(default 5); the claims are counted over them",
    )
    p.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel worker processes (default: all cores)",
    )
    p.add_argument("--quick", action="store_true", help="a small grid for smoke runs")
    p.set_defaults(func=run, output_dirs=("out",), output_files=("doc",))


def run(args: argparse.Namespace) -> int:
    from learning import experiment, paper, paper_report

    if args.workers < 1:
        raise BitesimError(f"--workers must be >= 1, got {args.workers}")
    for flag, value in (("--real-dim", args.real_dim), ("--real-seeds", args.real_seeds)):
        if value < 1:
            raise BitesimError(f"{flag} must be >= 1, got {value}")
    if args.original is not None and not args.original.is_file():
        raise BitesimError(f"--original: no such file: {args.original}")
    grid = experiment.ExperimentConfig(master_seed=args.seed)
    if args.quick:
        grid = grid.quick()
    config = paper.PaperConfig(
        experiment=grid,
        workers=args.workers,
        real_dim=args.real_dim,
        real_seeds=args.real_seeds,
        shipped=not args.no_shipped,
        original=args.original,
    )
    files = paper_report.run_and_write(config, args.out, args.doc)
    print(f"wrote {args.doc} and {len(files) - 1} files to {args.out}/")
    return 0
