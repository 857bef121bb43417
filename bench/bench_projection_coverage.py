"""Does a paired re-simulation's interval cover the regeneration it predicts?

Takes the output of a full paired re-simulation (``bench/resimulate_shipped.py --k 10 --out
FILE``: every trial of the selected cells re-simulated, so the regeneration's pooled Spearman
is known exactly) and asks what smaller runs of the same probe would have said: for each k,
``--subsets`` random draws of k trials from each (food, scene, action) cell, and the first k
(what ``--k`` runs), each projected with ``learning.paired_projection``. It prints, per k, how
often the 95% interval covers the full run's Spearman, the interval's mean width, and the
error of the projection's point (the stored rate plus the mean change) and of the drawn
regenerations' median against it.

Run: ``.venv/bin/python bench/bench_projection_coverage.py FILE [--k 2 3 5] [--subsets 40]
[--seed 0] [--dataset data/dataset]``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, os.getcwd())

from learning.calibration import compare_to_reference  # noqa: E402
from learning.paired_projection import paired_pairs, paired_projection  # noqa: E402
from learning.report import calibration_table  # noqa: E402

CELL = ["food", "scene", "action"]


def _project(cells, run: pd.DataFrame, seed: int, resamples: int):
    return paired_projection(
        cells, paired_pairs(run, run.new_success, run.new_reason), resamples, seed
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a resimulate_shipped.py --k 10 --out Parquet")
    ap.add_argument("--k", type=int, nargs="+", default=[2, 3, 5])
    ap.add_argument("--subsets", type=int, default=40)
    ap.add_argument("--resamples", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dataset", type=Path, default=Path("data/dataset"))
    args = ap.parse_args()
    full = pd.read_parquet(args.run)
    per_cell = full.groupby(CELL).size()
    if per_cell.min() < max(args.k):
        sys.exit(f"error: {args.run} has {per_cell.min()} trials in some cell, fewer than k")
    stored = pd.read_parquet(args.dataset / "trials.parquet")
    cells = compare_to_reference(calibration_table(stored)).compared_pooled_cells
    truth = _project(cells, full, args.seed, 2).regenerated_spearman  # nothing left to draw
    print(f"{args.run}: {len(full)} trials, {(full.success != full.new_success).sum()} changed")
    stored_fit = _project(cells, full.head(0), 0, 2).stored_spearman
    print(f"stored pooled Spearman {stored_fit:.3f}; the full run's regeneration {truth:.3f}\n")
    print(
        "| k | subsets | covered | mean width | error of the projection: mean, sd | "
        "error of the drawn median: mean, sd | first k: projection [interval] |"
    )
    print("|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(args.seed)
    groups = [g.index.to_numpy() for _, g in full.groupby(CELL)]
    for k in args.k:
        covered, widths, errors, median_errors = 0, [], [], []
        for i in range(args.subsets):
            picked = np.sort(np.concatenate([rng.choice(g, k, replace=False) for g in groups]))
            p = _project(cells, full.loc[picked], args.seed + i, args.resamples)
            covered += p.spearman_low <= truth <= p.spearman_high
            widths.append(p.spearman_high - p.spearman_low)
            errors.append(p.spearman - truth)
            median_errors.append(p.regenerated_spearman - truth)
        first = _project(cells, full[full.trial < k], args.seed, args.resamples)
        print(
            f"| {k} | {args.subsets} | {covered} | {np.mean(widths):.3f} | "
            f"{np.mean(errors):+.3f}, {np.std(errors, ddof=1):.3f} | "
            f"{np.mean(median_errors):+.3f}, {np.std(median_errors, ddof=1):.3f} | "
            f"{first.spearman:.3f}: [{first.spearman_low:.3f}, {first.spearman_high:.3f}] |"
        )


if __name__ == "__main__":
    main()
