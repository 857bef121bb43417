"""On-disk layout of a dataset (docs/dataset.md): write trials as they finish, consolidate,
load.

While a run is in progress each finished trial is one file ``parts/<id-hash>.npz`` (its
record as JSON plus its observation), written to a temporary name and renamed into place,
so a killed run leaves only whole trials. ``consolidate`` merges the parts with any
earlier consolidated trials into ``trials.parquet`` and one image shard per scene and food
(``images/<scene>__<food>.npz``), writes ``manifest.json`` last and only then deletes the
parts: whenever it is interrupted, rerunning it gives the same dataset.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from manipulation.atomic import atomic_write
from manipulation.errors import BitesimError
from manipulation.foods import food_names, get_food
from manipulation.primitives import ACTIONS
from manipulation.scene_spec import scene_names
from manipulation.user_input import DECODE_ERRORS, read_json, read_table

SCHEMA_VERSION = 1
DEPTH_SCALE_M = 1e-4  # depth is stored as uint16 in units of 0.1 mm; 0 = no return
TRIALS_FILE = "trials.parquet"
MANIFEST_FILE = "manifest.json"
PARTS_DIR = "parts"
IMAGES_DIR = "images"
# Record fields measured with a wall clock: they differ between runs of the same seed.
WALL_CLOCK_COLUMNS = (
    "wall_time_s",
    "wall_build_s",
    "wall_plan_s",
    "wall_sim_s",
    "wall_advance_s",
    "wall_skewer_s",
)
_PLAN_WALL_CLOCK_KEYS = ("timing_s", "ik_solve_time_s", "plan_time_s")
# Nested record fields, stored as JSON text columns.
JSON_COLUMNS = ("food_params", "plan", "events")


def code_version() -> str:
    """The package version plus the git commit (and ``-dirty``) when run from a checkout."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        base = version("bitesim")
    except PackageNotFoundError:  # pragma: no cover - always installed in practice
        base = "unknown"
    root = Path(__file__).resolve().parents[2]

    def git(*args: str) -> str:
        run = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                             check=True, timeout=10)  # fmt: skip
        return run.stdout.strip()

    try:
        commit = git("rev-parse", "--short=12", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return base
    return f"{base}+g{commit}{'-dirty' if dirty else ''}"


def strip_wall_clock(record: dict) -> dict:
    """The record without its wall-clock measurements: equal for equal seeds, bit for bit."""
    out = {k: v for k, v in record.items() if k not in WALL_CLOCK_COLUMNS}
    if isinstance(out.get("plan"), dict):
        out["plan"] = {k: v for k, v in out["plan"].items() if k not in _PLAN_WALL_CLOCK_KEYS}
    return out


def _part_name(trial_id: str) -> str:
    return hashlib.sha256(trial_id.encode()).hexdigest()[:24] + ".npz"


def encode_depth(depth_m: np.ndarray) -> np.ndarray:
    """float32 metres (inf/nan = no return) -> uint16 in units of DEPTH_SCALE_M, 0 = none."""
    d = np.asarray(depth_m, dtype=np.float64)
    valid = np.isfinite(d) & (d > 0) & (d < 65535 * DEPTH_SCALE_M)
    return np.where(valid, np.rint(np.where(valid, d, 0) / DEPTH_SCALE_M), 0).astype(np.uint16)


def decode_depth(depth_u16: np.ndarray) -> np.ndarray:
    """uint16 -> float32 metres, NaN where there was no return."""
    d = np.asarray(depth_u16).astype(np.float32) * np.float32(DEPTH_SCALE_M)
    d[np.asarray(depth_u16) == 0] = np.nan
    return d


def write_part(root: Path, trial_id: str, record: dict, rgb: np.ndarray, depth_m: np.ndarray):
    """Store one finished trial atomically (the record must be JSON-serialisable)."""
    payload = json.dumps({"trial_id": trial_id, **record}, sort_keys=True)

    def write(f):
        np.savez_compressed(
            f,
            record=np.array(payload),
            rgb=np.asarray(rgb, dtype=np.uint8),
            depth=encode_depth(depth_m),
        )

    atomic_write(Path(root) / PARTS_DIR / _part_name(trial_id), write)


def _read_part(path: Path) -> tuple[dict, np.ndarray, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            return json.loads(str(z["record"])), z["rgb"], z["depth"]
    except (OSError, ValueError, KeyError, EOFError) as err:  # only whole files are renamed in
        raise BitesimError(f"{path}: unreadable trial part ({err}); delete it to rerun it") from err


def part_paths(root: Path) -> list[Path]:
    d = Path(root) / PARTS_DIR
    return sorted(d.glob("[0-9a-f]*.npz")) if d.is_dir() else []


def done_trial_ids(root: Path) -> set[str]:
    """Trials already stored (consolidated or as parts)."""
    root = Path(root)
    done: set[str] = set()
    if (root / TRIALS_FILE).is_file():
        import pyarrow.parquet as pq

        done.update(pq.read_table(root / TRIALS_FILE, columns=["trial_id"])["trial_id"].to_pylist())
    for p in part_paths(root):
        with np.load(p, allow_pickle=False) as z:
            done.add(json.loads(str(z["record"]))["trial_id"])
    return done


def _flat_row(record: dict) -> dict:
    row = {}
    for k, v in record.items():
        row[k] = json.dumps(v, sort_keys=True) if k in JSON_COLUMNS else v
    for k in ("t_puncture_s", "t_release_s"):
        row[k] = float("nan") if row.get(k) is None else float(row[k])
    return row


def _sort_key(row, order: dict) -> tuple:
    return (
        order["food"].get(row["food"], 1e9),
        row["food"],
        order["scene"].get(row["scene"], 1e9),
        row["scene"],
        order["action"].get(row["action"], 1e9),
        row["action"],
        row["trial"],
    )


def consolidate(root: Path, manifest: dict) -> Path:
    """Merge parts and earlier consolidated trials into the Parquet table and image shards."""
    import pandas as pd

    root = Path(root)
    rows: dict[str, dict] = {}
    images: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if (root / TRIALS_FILE).is_file():
        old = load_dataset(root)
        for row in old.trials.to_dict("records"):
            rows[row["trial_id"]] = row
        for shard, idx in old.trials.groupby("image_shard").groups.items():
            rgb, depth = old.shard(shard)
            for i in idx:
                r = int(old.trials.at[i, "image_row"])
                images[old.trials.at[i, "trial_id"]] = (rgb[r], depth[r])
    parts = part_paths(root)
    for p in parts:
        record, rgb, depth = _read_part(p)
        row = _flat_row(record)
        row["food_index"] = get_food(row["food"]).index
        row["scene_index"] = scene_names().index(row["scene"])
        row["action_index"] = ACTIONS.index(row["action"])
        rows[row["trial_id"]] = row
        images[row["trial_id"]] = (rgb, depth)
    order = {
        "food": {f: i for i, f in enumerate(food_names())},
        "scene": {s: i for i, s in enumerate(scene_names())},
        "action": {a: i for i, a in enumerate(ACTIONS)},
    }
    ordered = sorted(rows.values(), key=lambda r: _sort_key(r, order))
    shards: dict[str, list[str]] = {}
    for row in ordered:
        shard = f"{row['scene']}__{row['food']}"
        row["image_shard"] = shard
        row["image_row"] = len(shards.setdefault(shard, []))
        shards[shard].append(row["trial_id"])
    for shard, ids in shards.items():

        def write(f, ids=ids):
            np.savez_compressed(
                f,
                trial_id=np.array(ids),
                rgb=np.stack([images[i][0] for i in ids]),
                depth=np.stack([images[i][1] for i in ids]),
            )

        atomic_write(root / IMAGES_DIR / f"{shard}.npz", write)
    table = pd.DataFrame(ordered)
    columns = ["trial_id"] + [c for c in table.columns if c != "trial_id"]
    atomic_write(root / TRIALS_FILE, lambda f: table[columns].to_parquet(f, index=False))
    manifest = {
        **manifest,
        "schema_version": SCHEMA_VERSION,
        "n_trials": len(table),
        "n_success": int(table["success"].sum()) if len(table) else 0,
        "depth_scale_m": DEPTH_SCALE_M,
        "image_shards": sorted(shards),
    }
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    atomic_write(root / MANIFEST_FILE, lambda f: f.write(text.encode()))
    for p in parts:  # only now: the consolidated files hold everything the parts held
        p.unlink()
    return root / TRIALS_FILE


@dataclass
class Dataset:
    """An opened dataset: the trial table (pandas) and access to the observations."""

    root: Path
    manifest: dict
    trials: object  # pandas.DataFrame, one row per trial

    def shard(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """All images of one shard: rgb (n, H, W, 3) uint8 and depth (n, H, W) uint16."""
        path = self.root / IMAGES_DIR / f"{name}.npz"
        if not path.is_file():
            raise BitesimError(f"{path}: image shard missing (regenerate the dataset)")
        try:
            with np.load(path, allow_pickle=False) as z:
                return z["rgb"], z["depth"]
        except DECODE_ERRORS as err:
            raise BitesimError(
                f"{path}: image shard unreadable ({type(err).__name__}; regenerate the dataset)"
            ) from None

    def verify(self) -> None:
        """Check the dataset against its manifest: the row count, and every image shard
        present, readable and holding the rows the table points to (a BitesimError names
        the first problem)."""
        n = self.manifest.get("n_trials")
        if n is not None and n != len(self.trials):
            raise BitesimError(f"{self.root}: {len(self.trials)} trials, the manifest says {n}")
        table = self.trials
        for name in self.manifest.get("image_shards", ()):
            rgb, depth = self.shard(name)
            rows = table["image_row"][table["image_shard"] == name]
            if len(rgb) != len(depth) or (len(rows) and int(rows.max()) >= len(rgb)):
                raise BitesimError(
                    f"{self.root / IMAGES_DIR / name}.npz: {len(rgb)} images, the table "
                    f"needs {int(rows.max()) + 1 if len(rows) else 0} (regenerate the dataset)"
                )

    def observations(self, rows=None) -> tuple[np.ndarray, np.ndarray]:
        """RGB (N, H, W, 3) uint8 and depth (N, H, W) float32 m (NaN: no return) for the
        given trial-table row positions (default: all), in that order."""
        table = self.trials
        rows = np.arange(len(table)) if rows is None else np.asarray(rows, dtype=int)
        shards = table["image_shard"].to_numpy()[rows]
        image_rows = table["image_row"].to_numpy()[rows]
        rgb = depth = None
        for name in dict.fromkeys(shards):
            s_rgb, s_depth = self.shard(name)
            if rgb is None:
                rgb = np.empty((len(rows), *s_rgb.shape[1:]), dtype=np.uint8)
                depth = np.empty((len(rows), *s_depth.shape[1:]), dtype=np.float32)
            sel = shards == name
            rgb[sel] = s_rgb[image_rows[sel]]
            depth[sel] = decode_depth(s_depth[image_rows[sel]])
        if rgb is None:
            raise BitesimError("no rows selected")
        return rgb, depth

    def records(self) -> list[dict]:
        """The trial records as dicts, nested fields decoded from JSON."""
        out = []
        for row in self.trials.to_dict("records"):
            for k in JSON_COLUMNS:
                row[k] = json.loads(row[k])
            out.append(row)
        return out


def load_dataset(root: str | Path) -> Dataset:
    """Open a consolidated dataset directory (``trials.parquet`` + ``manifest.json``)."""

    root = Path(root)
    manifest_path = root / MANIFEST_FILE
    if not manifest_path.is_file() or not (root / TRIALS_FILE).is_file():
        hint = (
            " (a run in progress? rerun `bitesim dataset` to finish it)" if part_paths(root) else ""
        )
        raise BitesimError(f"{root}: not a dataset: no {MANIFEST_FILE} and {TRIALS_FILE}{hint}")
    manifest = read_json(manifest_path, "dataset manifest", "the JSON manifest bitesim wrote")
    if not isinstance(manifest, dict) or manifest.get("schema_version") != SCHEMA_VERSION:
        manifest = manifest if isinstance(manifest, dict) else {}
        raise BitesimError(
            f"{root}: dataset schema version {manifest.get('schema_version')}, this code reads "
            f"version {SCHEMA_VERSION}; regenerate it with `bitesim dataset`"
        )
    table = read_table(root / TRIALS_FILE, "dataset trials", "the Parquet table bitesim wrote")
    return Dataset(root, manifest, table)
