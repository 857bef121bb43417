"""``bitesim paper``: reproduce the paper's tables and claims side by side
(docs/paper_comparison.md).

Run the bandit evaluation on the real robot's success table (synthetic linear contexts) and
on the shipped simulated dataset, score it under every reading of what the paper leaves
open, check the paper's claims and write docs/paper_comparison.md with CSV tables and Pareto
plots.
"""

from __future__ import annotations

import argparse
import os

from learning.cli import options
from learning.cli.experiment import add_alpha_choice
from manipulation.errors import BitesimError


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_path(p, "--doc", "docs/paper_comparison.md", "the Markdown report", "FILE")
    options.add_path(p, "--out", "docs/paper", "CSV tables and PNG plots")
    options.add_path(p, "--original", None, "also the original public format (.npy/.csv rows "
                     "[features, action, loss, food, scene])", "FILE")  # fmt: skip
    options.add_flag(p, "--no-shipped", "skip the shipped simulated dataset")
    options.add_count(p, "--real-dim", 2048, "context dimension of the real table's synthetic "
                      "contexts", "D")  # fmt: skip
    options.add_count(p, "--real-seeds", 5, "seeds of the real table: new synthetic contexts "
                      "and master seed each; the claims are counted over them")  # fmt: skip
    options.add_seed(p)
    options.add_workers(p)
    add_alpha_choice(p)
    options.add_quick(p)
    p.set_defaults(func=run, output_dirs=("out",), output_files=("doc",))


def run(args: argparse.Namespace) -> int:
    from learning import experiment, paper, paper_report

    if args.original is not None and not args.original.is_file():
        raise BitesimError(f"--original: no such file: {args.original}")
    grid = experiment.ExperimentConfig(master_seed=args.seed, alpha_choice=args.alpha_choice)
    if args.quick:
        grid = grid.quick()
    config = paper.PaperConfig(
        experiment=grid,
        workers=args.workers or os.cpu_count() or 1,
        real_dim=args.real_dim,
        real_seeds=args.real_seeds,
        shipped=not args.no_shipped,
        original=args.original,
    )
    files = paper_report.run_and_write(config, args.out, args.doc)
    print(f"wrote {args.doc} and {len(files) - 1} files to {args.out}/")
    return 0
