"""A dataset grid made by this tree and by a reference revision, paired, on 2 workers.

Each round runs ``bitesim dataset`` on the same grid into a fresh directory, once with the
reference's code (a git worktree of ``--reference``) and once with this tree's, one after
the other, rounds alternating the order; it reports the wall times, and checks that the
two datasets are the same bit for bit: every column of ``trials.parquet`` but the wall
clocks (the plan's timings too) and every image array. The machine must be otherwise idle.

    .venv/bin/python bench/bench_grid_paired.py --reference REV [--foods apple banana grape]
        [--trials 1] [--rounds 2] [--workers 2] [--this-first] [--keep DIR]
        [--compare-with data/dataset]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine_info import describe

ROOT = Path(__file__).resolve().parents[1]


def make_grid(code: Path, out: Path, args) -> float:
    """Wall time of ``bitesim dataset`` run with the code of the tree ``code``."""
    env = dict(os.environ, PYTHONPATH=str(code), DRAKE_ALLOW_NETWORK="none")
    cmd = [sys.executable, "-m", "learning.cli", "dataset", "--out", str(out), "--quiet",
           "--trials", str(args.trials), "--workers", str(args.workers)]  # fmt: skip
    if args.foods:
        cmd += ["--foods", *args.foods]
    tic = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=code, check=True)
    return time.perf_counter() - tic


def _same(u, v) -> bool:
    """Equal values, arrays element by element, NaN equal to NaN."""
    if isinstance(u, np.ndarray | list) or isinstance(v, np.ndarray | list):
        return np.array_equal(np.asarray(u), np.asarray(v), equal_nan=True)
    if isinstance(u, float) and isinstance(v, float) and np.isnan(u) and np.isnan(v):
        return True
    return u == v


def differences(a: Path, b: Path) -> list[str]:
    """What differs between two datasets of the same grid, wall clocks aside."""
    from manipulation.dataset import load_dataset
    from manipulation.dataset.store import WALL_CLOCK_COLUMNS, strip_wall_clock

    da, db = load_dataset(a), load_dataset(b)
    ta = da.trials.sort_values("trial_id").reset_index(drop=True)
    tb = db.trials.sort_values("trial_id").reset_index(drop=True)
    if list(ta.trial_id) != list(tb.trial_id):
        return ["the grids hold different trials"]

    def plan_without_clocks(text: str) -> str:
        return json.dumps(strip_wall_clock({"plan": json.loads(text)})["plan"])

    out = []
    for column in ta.columns:
        if column in WALL_CLOCK_COLUMNS:
            continue
        x, y = ta[column], tb[column]
        if column == "plan":
            x, y = x.map(plan_without_clocks), y.map(plan_without_clocks)
        unequal = sum(not _same(u, v) for u, v in zip(x, y, strict=True))
        if unequal:
            out.append(f"{column}: {unequal} trials")
    for name in da.manifest.get("image_shards", ()):
        (ra, za), (rb, zb) = da.shard(name), db.shard(name)
        ia = ta.loc[ta.image_shard == name, "image_row"].to_numpy()
        ib = tb.loc[tb.image_shard == name, "image_row"].to_numpy()
        if not (np.array_equal(ra[ia], rb[ib]) and np.array_equal(za[ia], zb[ib])):
            out.append(f"images of {name}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", required=True, help="git revision to compare with")
    ap.add_argument("--foods", nargs="+", default=["apple", "banana", "grape"])
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--this-first", action="store_true",
                    help="run this tree first in odd rounds (default: the reference)")  # fmt: skip
    ap.add_argument("--keep", type=Path, help="make the datasets in this (new) directory, "
                    "and keep them (default: a temporary one)")  # fmt: skip
    ap.add_argument("--compare-with", type=Path, help="also compare this tree's datasets "
                    "with this one (e.g. data/dataset, for the full default grid)")  # fmt: skip
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    rows = []
    if args.keep is not None:
        args.keep.mkdir(parents=True, exist_ok=False)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp) if args.keep is None else args.keep.resolve()
        ref = tmp / "reference"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(ref), args.reference],
                       cwd=ROOT, check=True)  # fmt: skip
        try:
            for r in range(1, args.rounds + 1):
                ways = [("reference", ref), ("this tree", ROOT)]
                walls = {}
                for name, code in ways if (r % 2 == 1) != args.this_first else ways[::-1]:
                    walls[name] = make_grid(code, tmp / f"{name}_{r}".replace(" ", "_"), args)
                diff = differences(tmp / f"reference_{r}", tmp / f"this_tree_{r}")
                if args.compare_with is not None:
                    other = differences(args.compare_with, tmp / f"this_tree_{r}")
                    diff.append(f"this tree against {args.compare_with}: "
                                f"{'; '.join(other) or 'nothing differs'}")  # fmt: skip
                rows.append((r, walls["reference"], walls["this tree"], diff))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(ref)], cwd=ROOT,
                           check=False)  # fmt: skip
    n = len(args.foods) * 3 * 6 * args.trials
    print(f"Machine: {describe(('drake',))}; reference {args.reference}; {n} trials a grid "
          f"({' '.join(args.foods)} x 3 scenes x 6 actions x {args.trials}), "
          f"{args.workers} workers.\n")  # fmt: skip
    print("| round | reference (s) | this tree (s) | this / reference | datasets differ in |")
    print("|---|---|---|---|---|")
    for r, a, b, diff in rows:
        print(f"| {r} | {a:.1f} | {b:.1f} | {b / a:.3f} | {'; '.join(diff) or 'nothing'} |")


if __name__ == "__main__":
    main()
