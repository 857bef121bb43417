"""Re-render the shipped dataset's observations with this tree's code and compare them
with the stored images, as stored (RGB uint8; depth as ``encode_depth``'s uint16).

Only the observations are rendered (no planning, no simulation): a change to how
observations are rendered can be checked on all 2880 in ~2 min on 2 processes. Prints how
many differ, by scene and food, and by how many pixels.

    .venv/bin/python bench/rerender_shipped.py [--dataset data/dataset] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _compare(args) -> list[tuple[str, str, int, int, int]]:
    """(scene, food, seed, RGB pixels, stored-depth pixels) of every observation in the
    ``rows`` of the dataset that differs from its re-render."""
    root, rows = args
    sys.path.insert(0, str(ROOT))
    from manipulation.dataset import load_dataset
    from manipulation.dataset.store import encode_depth
    from manipulation.execute import render_observation

    data = load_dataset(root)
    table = data.trials.iloc[rows]
    shards, differ = {}, []
    for scene, food, seed, shard, row in zip(
        table.scene, table.food, table.seed, table.image_shard, table.image_row, strict=True
    ):
        if shard not in shards:
            shards[shard] = data.shard(shard)
        stored_rgb, stored_depth = shards[shard][0][row], shards[shard][1][row]
        new_rgb, new_depth = render_observation(scene, food, int(seed))
        rgb_px = int((new_rgb != stored_rgb).any(axis=-1).sum())
        depth_px = int((encode_depth(new_depth) != stored_depth).sum())
        if rgb_px or depth_px:
            differ.append((scene, food, int(seed), rgb_px, depth_px))
    return differ


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default=str(ROOT / "data" / "dataset"))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from manipulation.dataset import load_dataset

    n = len(load_dataset(args.dataset).trials)
    chunks = [(args.dataset, list(range(w, n, args.workers))) for w in range(args.workers)]
    tic = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        differ = [d for part in pool.map(_compare, chunks) for d in part]
    wall = time.perf_counter() - tic
    print(f"{n} observations re-rendered in {wall:.0f} s on {args.workers} processes; "
          f"{len(differ)} differ from the stored images")  # fmt: skip
    for scene, food, seed, rgb_px, depth_px in sorted(differ):
        print(f"  {scene} {food} seed {seed}: {rgb_px} RGB px, {depth_px} stored-depth px")
    print("by scene and food:", dict(Counter((d[0], d[1]) for d in differ)))


if __name__ == "__main__":
    main()
