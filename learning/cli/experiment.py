"""``bitesim experiment``: run the bandit evaluation (LinUCB tuning, Exp-Decay, LinUCB-QG,
tables, plots).

LinUCB alpha tuning, then LinUCB vs Exp-Decay vs LinUCB-QG under both workload models and
every w_task; writes Markdown/CSV tables and Pareto plots.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from learning.cli import options
from manipulation.errors import BitesimError

# The dataset used when no --contexts/--trials/--original/--synthetic is given: the shipped
# trial dataset's contexts (learning.shipped builds them on first use).
DEFAULT_SOURCE = "shipped"


def add_arguments(p: argparse.ArgumentParser) -> None:
    src = p.add_argument_group(f"dataset (default: {DEFAULT_SOURCE})")
    src.add_argument("--contexts", type=Path, help=".npy array of contexts (N x d)")
    src.add_argument(
        "--trials",
        type=Path,
        help="trial table (.parquet/.csv) aligned with "
        "--contexts: columns food, scene, action, success",
    )
    src.add_argument(
        "--original",
        type=Path,
        help="original public format (.npy/.csv rows [features, action, loss, food, scene])",
    )
    src.add_argument(
        "--synthetic", action="store_true", help="a synthetic dataset with known linear structure"
    )
    options.add_count(src, "--synthetic-dim", 2048, "context dimension of --synthetic", "D")
    options.add_path(p, "--out", "results/experiment", "output folder")
    options.add_count(p, "--seeds", 5, "data seeds")
    options.add_count(p, "--policy-seeds", 5, "Exp-Decay policy seeds")
    options.add_seed(p)
    options.add_workers(p)
    options.add_number(p, "--alpha", "use this alpha for the evaluation instead of the tuned one")
    add_alpha_choice(p)
    add_reading_arguments(p)
    p.add_argument(
        "--order",
        choices=("blocks", "interleaved"),
        default="blocks",
        help="items' attempts in consecutive blocks (default), or interleaved at random "
        "(each item's attempts in order)",
    )
    options.add_quick(p)
    p.set_defaults(func=run, output_dirs=("out",))


def add_alpha_choice(p: argparse.ArgumentParser) -> None:
    """--alpha-choice (learning.experiment.choose_alpha)."""
    from learning.experiment import ALPHA_CHOICE_RULES, ALPHA_CHOICES

    rules = "; ".join(f"{name}: {text}" for name, text in ALPHA_CHOICE_RULES.items())
    p.add_argument(
        "--alpha-choice",
        choices=ALPHA_CHOICES,
        default=ALPHA_CHOICES[0],
        help=f"how the tuning chooses alpha (default {ALPHA_CHOICES[0]}). {rules}",
    )


def add_reading_arguments(p: argparse.ArgumentParser) -> None:
    """--cl-scale, --selection and --kappa-ties (defaults: learning.readings.DEFAULT_READING)."""
    from learning.readings import CL_SCALES, DEFAULT_READING, KAPPA_RULES, KAPPA_TIES, SELECTIONS

    g = p.add_argument_group("readings of what the paper leaves open (docs/paper_comparison.md)")
    g.add_argument(
        "--cl-scale",
        choices=CL_SCALES,
        default=DEFAULT_READING.cl_scale,
        help=f"r_CL inside M_wt/M_wc: per-step mean, per-item total averaged over items, or "
        f"episode total (default {DEFAULT_READING.cl_scale})",
    )
    g.add_argument(
        "--selection",
        choices=SELECTIONS,
        default=DEFAULT_READING.selection,
        help="re-pick each method's best setting per w_task, or hold the one chosen at "
        f"w_task 0.7 (default {DEFAULT_READING.selection})",
    )
    g.add_argument(
        "--kappa-rule",
        choices=KAPPA_RULES,
        default=DEFAULT_READING.kappa_rule,
        help="kappa: the policy has settled on a best action by the 10th trial (last), or a "
        "best action was tried within the first 10 (within) "
        f"(default {DEFAULT_READING.kappa_rule})",
    )
    g.add_argument(
        "--kappa-ties",
        choices=KAPPA_TIES,
        default=DEFAULT_READING.kappa_ties,
        help="kappa counts any action tied for the best, or only the expert's a* "
        f"(default {DEFAULT_READING.kappa_ties})",
    )


def reading_from(args: argparse.Namespace):
    from learning.readings import Reading

    return Reading(
        cl_scale=args.cl_scale,
        selection=args.selection,
        kappa_rule=args.kappa_rule,
        kappa_ties=args.kappa_ties,
    )


def load_dataset(args: argparse.Namespace):
    """The dataset the options select, and a one-line description of its source."""
    from learning import bandit_data

    chosen = [n for n in ("original", "trials", "synthetic") if getattr(args, n)]
    if args.contexts is not None and args.trials is None:
        raise BitesimError("--contexts needs --trials (the aligned trial table)")
    if args.trials is not None and args.contexts is None:
        raise BitesimError("--trials needs --contexts (the aligned context array)")
    if len(chosen) > 1:
        raise BitesimError("choose one dataset: --original, --trials/--contexts or --synthetic")
    source = chosen[0] if chosen else DEFAULT_SOURCE
    if source == "original":
        return bandit_data.load_original(args.original), f"original format {args.original}"
    if source == "trials":
        return (
            bandit_data.load_trials(args.trials, args.contexts),
            f"trials {args.trials} + contexts {args.contexts}",
        )
    if source == "shipped":
        from learning import shipped

        if not shipped.has_trial_dataset():
            raise BitesimError(
                f"no shipped trial dataset at {shipped.DATASET_DIR}: pass --trials and "
                "--contexts, --original or --synthetic"
            )
        shipped.ensure_bandit_data()
        return (
            bandit_data.load_trials(shipped.TRIALS, shipped.CONTEXTS),
            f"shipped dataset {shipped.CONTEXTS.parent}",
        )
    return (
        bandit_data.synthetic_dataset(dim=args.synthetic_dim, seed=args.seed),
        f"synthetic (d={args.synthetic_dim}, seed {args.seed})",
    )


def run(args: argparse.Namespace) -> int:
    from learning import experiment, experiment_report
    from learning.environment import EnvConfig

    config = experiment.ExperimentConfig(  # validated before the data is loaded (or built)
        seeds=args.seeds,
        policy_seeds=args.policy_seeds,
        master_seed=args.seed,
        alpha=args.alpha,
        alpha_choice=args.alpha_choice,
        reading=reading_from(args),
        env=EnvConfig(order=args.order),
    )
    if args.quick:
        config = config.quick()
    data, source = load_dataset(args)
    description = f"{source}: {data.describe()}"
    print(description)
    result = experiment.run_experiment(data, config, workers=args.workers)
    experiment_report.write_outputs(result, args.out, description)
    print(experiment_report.summary_text(result))
    print(f"wrote {len(result.files)} files to {args.out}/ (tables.md, *.csv, pareto_*.png)")
    return 0
