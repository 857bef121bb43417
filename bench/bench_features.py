"""Feature-network benchmarks (issue #7): training time of the SPANet-style network on a
dataset (its default training foods, D_p, unless --train-foods) and context extraction
throughput in images per second at the dataset's crop size, on --threads torch threads.

    .venv/bin/python bench/bench_features.py [--dataset DIR] [--write FILE]

Prints a Markdown snippet (for docs/benchmarks.md) with the machine description. Training
time per epoch is also projected to the default 2880-trial grid (80 % of the training foods'
trials are trained on).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from machine_info import describe, publish

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DEFAULT_GRID_TRIALS = 2880


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", type=Path, default=ROOT / "data" / "dataset")
    ap.add_argument("--train-foods", nargs="+", default=None, help="default: D_p; or 'all'")
    ap.add_argument("--epochs", type=int, default=None, help="default: the config's")
    ap.add_argument("--dim", type=int, default=None, help="default: the config's (2048)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--extract-repeats", type=int, default=3, help="best of N (default 3)")
    ap.add_argument("--write", type=Path, help="also write the Markdown report here")
    args = ap.parse_args()

    import numpy as np
    import torch

    from learning.features.extract import extract
    from learning.features.network import FeatureConfig, preprocess
    from learning.features.pipeline import load_inputs, resolve_train_foods
    from learning.features.training import holdout_mask, train_network
    from manipulation.dataset import load_dataset

    torch.set_num_threads(args.threads)
    overrides = {"threads": args.threads}
    if args.epochs is not None:
        overrides["epochs"] = args.epochs
    if args.dim is not None:
        overrides["dim"] = args.dim
    dataset = load_dataset(args.dataset)
    table = dataset.trials
    side = int(dataset.observations([0])[0].shape[1])
    config = FeatureConfig(**{**overrides, "image_size": side})

    t0 = time.perf_counter()
    rgb, depth = dataset.observations()
    t_read = time.perf_counter() - t0
    t0 = time.perf_counter()
    preprocess(rgb, depth, config)
    t_pre = time.perf_counter() - t0
    data = load_inputs(dataset, config)
    foods = resolve_train_foods(table, args.train_foods)
    in_train = np.isin(table["food"].astype(str).to_numpy(), foods)
    held = holdout_mask(table["trial_id"].tolist(), config.holdout_fraction, config.holdout_seed)
    train_rows = np.flatnonzero(in_train & ~held)
    result = train_network(
        data.subset(train_rows), config, data.subset(np.flatnonzero(in_train & held))
    )
    train_s = result.seconds
    per_epoch = [r["seconds"] for r in result.curve]

    extract(result.model, data.subset(np.arange(min(64, len(data)))))  # warm up
    best = np.inf
    for _ in range(args.extract_repeats):
        t0 = time.perf_counter()
        extract(result.model, data)
        best = min(best, time.perf_counter() - t0)
    n = len(data)
    ips = n / best
    ips_with_read = n / (best + (t_read + t_pre))

    n_full = DEFAULT_GRID_TRIALS * (1 - config.holdout_fraction)
    share = len(foods) / table["food"].nunique()
    s_per_image_epoch = float(np.median(per_epoch)) / max(train_rows.size, 1)
    proj_dp = s_per_image_epoch * n_full * share * config.epochs
    proj_all = s_per_image_epoch * n_full * config.epochs
    lines = [
        "### SPANet-style feature network (issue #7)",
        "",
        f"Machine: {describe(('torch', 'numpy'))}; torch threads {args.threads}.",
        f"Dataset `{args.dataset}`: {n} trials, {side} px RGB-D crops; network d = "
        f"{config.dim}, trunk {list(config.channels)}, batch {config.batch_size}.",
        "",
        "| measurement | value |",
        "|---|---|",
        f"| training foods | {len(foods)} of {table['food'].nunique()} |",
        f"| training trials (80 % of theirs) | {train_rows.size} |",
        f"| training, {config.epochs} epochs | {train_s:.1f} s "
        f"({float(np.median(per_epoch)):.2f} s/epoch median, includes the held-out "
        f"evaluation) |",
        f"| training throughput | {train_rows.size / np.median(per_epoch):.0f} images/s |",
        f"| projected training on the {DEFAULT_GRID_TRIALS}-trial grid, same food share "
        f"| {proj_dp:.0f} s (target <= 300 s) |",
        f"| projected training on the {DEFAULT_GRID_TRIALS}-trial grid, all foods "
        f"| {proj_all:.0f} s |",
        f"| context extraction (preprocessed inputs, batch 256, best of "
        f"{args.extract_repeats}) | **{ips:.0f} images/s** (target >= 200) |",
        f"| context extraction incl. reading the npz shards and preprocessing | "
        f"{ips_with_read:.0f} images/s |",
        f"| reading {n} observations / preprocessing | {t_read:.2f} s / {t_pre:.2f} s |",
    ]
    publish(lines, args.write)
    return 0


if __name__ == "__main__":
    sys.exit(main())
