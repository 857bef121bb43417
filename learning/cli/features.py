"""``bitesim features``: train the SPANet-style network and write the bandit contexts.

Train the SPANet-style success network on the dataset's per-trial labels (by default on the
D_p foods only) or load it with --weights, then write the contexts (N x d float32, rows
aligned with trials.parquet), the weights with their metadata, the training curve and a
report (MAE against the per-food mean baseline, ridge R^2 of contexts against pixels).
"""

from __future__ import annotations

import argparse

from learning.cli import options
from learning.shipped import BANDIT_DIR, DATASET_DIR

DEFAULT_DATASET = DATASET_DIR
DEFAULT_OUT = BANDIT_DIR
TRAINING_OPTIONS = ("train_foods", "epochs", "dim", "seed", "rgb_only")


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_path(p, "--dataset", str(DEFAULT_DATASET), "trial dataset")
    options.add_path(p, "--out", str(DEFAULT_OUT), "output folder, where `bitesim experiment` "
                     "looks")  # fmt: skip
    options.add_path(p, "--weights", None, "load these weights (.pt with its .json metadata "
                     "beside) instead of training", "FILE")  # fmt: skip
    p.add_argument(
        "--train-foods",
        nargs="+",
        default=None,
        metavar="FOOD",
        help="foods to train on, or 'all' (default: D_p, the foods whose best pitch is TA/TV; "
        "every food when D_p is empty)",
    )
    p.add_argument("--epochs", type=int, default=None, help="training epochs (default 8)")
    p.add_argument("--dim", type=int, default=None, help="context dimension d (default 2048)")
    options.add_seed(p, "training seed", default=None)
    p.add_argument("--rgb-only", action="store_true", default=None, help="ignore the depth")
    p.add_argument("--threads", type=options.COUNT, default=2, help="torch threads (default 2)")
    p.set_defaults(func=run, output_dirs=("out",))


def config_from_args(args: argparse.Namespace):
    from learning.features.network import FeatureConfig

    given = {
        "epochs": args.epochs,
        "dim": args.dim,
        "seed": args.seed,
        "use_depth": None if args.rgb_only is None else not args.rgb_only,
        "threads": args.threads,
    }
    return FeatureConfig(**{k: v for k, v in given.items() if v is not None})


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import BitesimError

    if args.train_foods is not None and len(set(args.train_foods)) != len(args.train_foods):
        # (each name is checked against the dataset's foods, or "all", when it is read)
        raise BitesimError(f"--train-foods: got {' '.join(args.train_foods)!r}; valid: names "
                           "without repeats")  # fmt: skip
    if args.weights is not None:
        clash = [o for o in TRAINING_OPTIONS if getattr(args, o) is not None]
        if clash:
            names = ", ".join("--" + o.replace("_", "-") for o in clash)
            raise BitesimError(f"{names}: training options, not allowed with --weights")
        if not args.weights.is_file():
            raise BitesimError(f"no such file: {args.weights}")
        config = None
    else:
        config = config_from_args(args)  # validated before the dataset is read
    if not (args.dataset / "manifest.json").is_file():
        from manipulation.dataset import load_dataset

        load_dataset(args.dataset)  # raises the dataset's own one-line explanation

    from learning.features.pipeline import compute_features, write_outputs

    def progress(epoch, rec):
        held = f", held-out {rec['holdout_loss']:.4f}" if "holdout_loss" in rec else ""
        print(f"epoch {epoch}: loss {rec['loss']:.4f}{held} ({rec['seconds']:.1f} s)", flush=True)

    feature_run = compute_features(
        args.dataset, config, train_foods=args.train_foods, weights=args.weights,
        progress=progress, threads=args.threads,
    )  # fmt: skip
    paths = write_outputs(feature_run, args.out)
    print(paths[-1].read_text())
    print("written: " + ", ".join(str(p) for p in paths))
    return 0
