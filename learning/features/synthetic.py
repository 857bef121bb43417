"""A tiny image dataset in the on-disk format of docs/dataset.md, made from numpy (no Drake),
whose images determine the outcomes, for tests and benchmarks of the feature network.

Each trial's observation is a grey disc on a grey background. The food is told only by the
disc's texture (horizontal, vertical, checkerboard or diagonal stripes of period 4 around
the background's grey), so averaging the pixels over blocks of 4k pixels erases it; the
disc's radius u in [0, 1] varies per trial. A trial succeeds iff u > threshold[food, action],
so the success is a deterministic, non-linear function of the image, and the food's mean
success rate is a worse predictor than the image. Foods of even index have their lowest
threshold (best action) on a TA/TV action, the others on a VS action, so the bandit split
puts the even foods in D_p and the odd foods in D_v.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from manipulation.foods import food_names
from manipulation.primitives import ACTIONS

SCENES = ("isolated", "lettuce", "wall")  # scene_index order, as scene_names()
TEXTURES = 4


def thresholds(n_foods: int, rng: np.random.Generator) -> np.ndarray:
    thr = rng.uniform(0.45, 0.8, size=(n_foods, len(ACTIONS)))
    for f in range(n_foods):
        best = rng.integers(2, 6) if f % 2 == 0 else rng.integers(0, 2)
        thr[f, best] = rng.uniform(0.15, 0.3)
    return thr


def _texture(kind: int, side: int) -> np.ndarray:
    y, x = np.mgrid[0:side, 0:side]
    pattern = {
        0: (y // 2) % 2,
        1: (x // 2) % 2,
        2: ((x // 2) + (y // 2)) % 2,
        3: ((x + y) // 2) % 2,
    }[kind % TEXTURES]
    return pattern.astype(np.float32) * 2 - 1  # +-1, zero mean over each 4 x 4 block


def render(food: int, u: float, scene: int, rng: np.random.Generator, side: int):
    """RGB uint8 (side, side, 3) and depth float32 metres (NaN holes) of one observation."""
    y, x = np.mgrid[0:side, 0:side]
    cy, cx = side / 2 + rng.uniform(-side / 16, side / 16, size=2)
    radius = side * (0.12 + 0.25 * u)
    disc = (y - cy) ** 2 + (x - cx) ** 2 <= radius**2
    grey = np.full((side, side), 128.0, dtype=np.float32)
    grey[disc] += 60.0 * _texture(food, side)[disc]
    grey += rng.normal(0.0, 4.0, size=grey.shape)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    rgb[..., scene % 3] += 10.0  # a scene tint (the network also gets the scene one-hot)
    depth = np.full((side, side), 0.3, dtype=np.float32) + rng.normal(0, 1e-3, (side, side))
    depth[rng.random((side, side)) < 0.02] = np.nan
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8), depth.astype(np.float32)


def write_synthetic_dataset(
    root: str | Path,
    n_foods: int = 4,
    trials: int = 4,
    image_size: int = 48,
    seed: int = 0,
) -> Path:
    """n_foods x 3 scenes x 6 actions x ``trials`` trials, consolidated at ``root``."""
    import pandas as pd

    from manipulation.dataset.store import DEPTH_SCALE_M, SCHEMA_VERSION, encode_depth

    root = Path(root)
    (root / "images").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    thr = thresholds(n_foods, rng)
    names = food_names()[:n_foods]
    rows, shards = [], []
    for f, food in enumerate(names):
        for s, scene in enumerate(SCENES):
            shard = f"{scene}__{food}"
            rgbs, depths, ids = [], [], []
            for a, action in enumerate(ACTIONS):
                for k in range(trials):
                    u = float(rng.uniform())
                    rgb, depth = render(f, u, s, rng, image_size)
                    trial_id = f"{scene}/{food}/{action}/{k}"
                    rows.append({
                        "trial_id": trial_id, "food": food, "scene": scene, "action": action,
                        "food_index": f, "scene_index": s, "action_index": a, "trial": k,
                        "seed": int(rng.integers(0, 2**62)), "success": bool(u > thr[f, a]),
                        "reason": "synthetic", "image_shard": shard, "image_row": len(ids),
                    })  # fmt: skip
                    rgbs.append(rgb)
                    depths.append(encode_depth(depth))
                    ids.append(trial_id)
            np.savez_compressed(
                root / "images" / f"{shard}.npz",
                rgb=np.stack(rgbs),
                depth=np.stack(depths),
                trial_id=np.array(ids),
            )
            shards.append(shard)
    table = pd.DataFrame(rows)
    table.to_parquet(root / "trials.parquet", index=False)
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "code_version": "synthetic",
        "master_seed": seed,
        "grid": {"foods": list(names), "scenes": list(SCENES), "trials": trials},
        "n_trials": len(table),
        "n_success": int(table["success"].sum()),
        "depth_scale_m": DEPTH_SCALE_M,
        "image_shards": sorted(shards),
    }
    (root / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return root
