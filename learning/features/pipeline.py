"""From a trial dataset to contexts: choose the training foods, train (or load) the network,
extract the contexts of every trial, run the checks and write everything out."""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from learning.features import checks
from learning.features.extract import extract, load_weights, save_weights
from learning.features.network import FeatureConfig, SPANet, preprocess
from learning.features.training import Inputs, holdout_mask, train_network
from manipulation.atomic import atomic_write
from manipulation.errors import BitesimError, ConfigError

CONTEXTS_FILE = "contexts.npy"
PROBABILITIES_FILE = "success_probabilities.npy"
TRIALS_FILE = "trials.parquet"
WEIGHTS_FILE = "spanet.pt"
CURVE_FILE = "training_curve.png"
REPORT_FILE = "features_report.md"
CHECKS_FILE = "features_checks.json"


@dataclass
class FeatureRun:
    """Everything one ``bitesim features`` run produced (rows align with ``trials``)."""

    dataset_root: Path
    trials: object  # pandas.DataFrame, the dataset's trial table
    manifest_sha256: str
    config: FeatureConfig
    model: SPANet
    train_foods: tuple[str, ...]
    train_foods_rule: str  # why these foods (D_p, every food when D_p is empty, given)
    train_rows: np.ndarray  # training foods, not held out
    holdout_rows: np.ndarray  # training foods, held out
    new_rows: np.ndarray  # the other foods (D_v by default)
    contexts: np.ndarray  # (N, d) float32
    probabilities: np.ndarray  # (N, 6) float32
    curve: list[dict]
    train_seconds: float | None  # None when the weights were loaded
    extract_seconds: float
    weights_path: Path | None = None
    weights_meta: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)


def manifest_sha256(root: Path) -> str:
    return hashlib.sha256((Path(root) / "manifest.json").read_bytes()).hexdigest()


EMPTY_DP_RULE = (
    "every food: D_p is empty on this dataset (no food has TA or TV as its best pitch, "
    "ties go to VS), so the network trains on all foods and is scored on their held-out trials"
)


def default_train_foods(table) -> tuple[tuple[str, ...], str]:
    """D_p, the foods whose best pitch (by the dataset's success table) is TA or TV, and the
    rule that chose them; every food when D_p is empty (:data:`EMPTY_DP_RULE`)."""
    from learning.bandit_data import from_trials

    data = from_trials(table, np.zeros((len(table), 1)))
    pretrain = data.foods_with_best_pitch(("TA", "TV"))
    if not pretrain:
        return tuple(sorted(set(map(str, table["food"])))), EMPTY_DP_RULE
    rule = "D_p: the foods whose best pitch is TA or TV"
    return tuple(data.food_names[f] for f in pretrain), rule


def resolve_train_foods(table, train_foods) -> tuple[tuple[str, ...], str]:
    """The training foods and the rule that chose them: D_p by default (every food if D_p is
    empty), ``("all",)`` for every food, else the names given (each must be in the dataset)."""
    present = sorted(set(map(str, table["food"])))
    if not train_foods:
        return default_train_foods(table)
    if tuple(train_foods) == ("all",):
        return tuple(present), "every food (--train-foods all)"
    for f in train_foods:
        if f not in present:
            raise ConfigError("--train-foods", f, ["all", *present])
    return tuple(sorted(set(train_foods), key=present.index)), "the foods given"


def load_inputs(dataset, config: FeatureConfig) -> Inputs:
    """Every trial's observation, preprocessed, with its scene, action and label."""
    table = dataset.trials
    for col in ("scene_index", "action_index", "success", "trial_id"):
        if col not in table.columns:
            raise BitesimError(f"{dataset.root}: trial table lacks column {col!r}")
    scene = table["scene_index"].to_numpy().astype(np.int64)
    if scene.min() < 0 or scene.max() >= config.n_scenes:
        raise BitesimError(f"scene_index out of range 0..{config.n_scenes - 1}")
    rgb, depth = dataset.observations()
    if rgb.shape[1] != config.image_size:
        raise BitesimError(
            f"{dataset.root}: observations are {rgb.shape[1]} px, the network takes "
            f"{config.image_size} px"
        )
    rgb_t, depth_t = preprocess(rgb, depth if config.use_depth else None, config)
    del rgb, depth
    return Inputs(
        rgb=rgb_t,
        depth=depth_t,
        scene=torch.from_numpy(scene),
        action=torch.from_numpy(table["action_index"].to_numpy().astype(np.int64)),
        success=torch.from_numpy(table["success"].to_numpy().astype(np.float32)),
    )


def compute_features(
    dataset_dir: Path,
    config: FeatureConfig | None = None,
    train_foods=None,
    weights: Path | None = None,
    progress=None,
    threads: int | None = None,
) -> FeatureRun:
    """Train on the training foods' non-held-out trials (or load ``weights``), extract the
    contexts of all trials and run the checks. ``progress(epoch, record)`` as in training;
    ``threads`` overrides the config's thread count for the extraction."""
    from manipulation.dataset import load_dataset

    dataset = load_dataset(dataset_dir)
    table = dataset.trials
    if len(table) < 2:
        raise BitesimError(f"{dataset_dir}: the dataset has {len(table)} trial(s)")
    sha = manifest_sha256(dataset.root)
    meta: dict = {}
    model = None
    if weights is not None:
        model, meta = load_weights(weights)
        config = model.config
        train_foods = tuple(meta.get("train_foods") or ())
        missing = [f for f in train_foods if f not in set(map(str, table["food"]))]
        if missing:
            raise BitesimError(f"{weights}: trained on foods not in this dataset: {missing}")
    config = config or FeatureConfig()
    image_side = dataset.observations([0])[0].shape[1]
    if image_side != config.image_size:
        if model is not None:
            raise BitesimError(
                f"{weights}: takes {config.image_size} px crops, the dataset has {image_side} px"
            )
        config = FeatureConfig.from_dict({**config.to_dict(), "image_size": image_side})
    if weights is not None:
        rule = meta.get("train_foods_rule", "as the weights were trained")
    else:
        train_foods, rule = resolve_train_foods(table, train_foods)
    data = load_inputs(dataset, config)
    in_train = np.isin(table["food"].astype(str).to_numpy(), train_foods)
    held = holdout_mask(table["trial_id"].tolist(), config.holdout_fraction, config.holdout_seed)
    train_rows = np.flatnonzero(in_train & ~held)
    holdout_rows = np.flatnonzero(in_train & held)
    new_rows = np.flatnonzero(~in_train)
    train_seconds = None
    curve = list(meta.get("curve", []))
    if model is None:
        result = train_network(
            data.subset(train_rows), config, data.subset(holdout_rows), progress=progress
        )
        model, curve, train_seconds = result.model, result.curve, result.seconds
    t0 = time.perf_counter()
    contexts, probs = extract(model, data, threads=threads)
    extract_seconds = time.perf_counter() - t0
    run = FeatureRun(
        dataset_root=dataset.root,
        trials=table,
        manifest_sha256=sha,
        config=config,
        model=model,
        train_foods=train_foods,
        train_foods_rule=rule,
        train_rows=train_rows,
        holdout_rows=holdout_rows,
        new_rows=new_rows,
        contexts=contexts,
        probabilities=probs,
        curve=curve,
        train_seconds=train_seconds,
        extract_seconds=extract_seconds,
        weights_path=Path(weights) if weights is not None else None,
        weights_meta=meta,
    )
    run.checks = run_checks(run, checks.pixel_features(data))
    return run


def run_checks(run: FeatureRun, pixels: np.ndarray) -> dict:
    """MAE of the network against the per-food mean baseline, and ridge R^2 of the contexts
    against that of the pixels; on the held-out trials of the training foods, and on the
    other (new) foods."""
    t = run.trials
    food = t["food"].astype(str).to_numpy()
    action = t["action_index"].to_numpy().astype(int)
    y = t["success"].to_numpy().astype(float)
    p_net = run.probabilities[np.arange(len(t)), action]
    tr, ho, nw = run.train_rows, run.holdout_rows, run.new_rows
    out: dict = {
        "n_train": int(tr.size),
        "n_holdout": int(ho.size),
        "n_new": int(nw.size),
        "pixel_dim": int(pixels.shape[1]),
    }
    if ho.size:
        base = checks.food_mean_baseline(food[tr], action[tr], y[tr], food[ho], action[ho])
        out["holdout"] = {
            "mae_network": checks.mae(p_net[ho], y[ho]),
            "mae_food_mean": checks.mae(base, y[ho]),
            "brier_network": checks.brier(p_net[ho], y[ho]),
            "brier_food_mean": checks.brier(base, y[ho]),
            "ridge_contexts": checks.ridge_realisability(
                run.contexts[tr], action[tr], y[tr], run.contexts[ho], action[ho], y[ho]
            ),
            "ridge_pixels": checks.ridge_realisability(
                pixels[tr], action[tr], y[tr], pixels[ho], action[ho], y[ho]
            ),
        }
    if nw.size:
        # Without food labels the best a baseline can do for a new food is the training
        # foods' per-action mean; the oracle uses the new foods' own per-food means
        # (in-sample, so optimistic).
        no_food = np.zeros(tr.size, dtype=int)
        action_mean = checks.food_mean_baseline(
            no_food, action[tr], y[tr], np.zeros(nw.size, dtype=int), action[nw]
        )
        oracle = checks.food_mean_baseline(food[nw], action[nw], y[nw], food[nw], action[nw])
        out["new_foods"] = {
            "foods": sorted(set(food[nw])),
            "mae_network": checks.mae(p_net[nw], y[nw]),
            "mae_action_mean": checks.mae(action_mean, y[nw]),
            "mae_oracle_food_mean": checks.mae(oracle, y[nw]),
            "brier_network": checks.brier(p_net[nw], y[nw]),
            "brier_action_mean": checks.brier(action_mean, y[nw]),
            "brier_oracle_food_mean": checks.brier(oracle, y[nw]),
            "ridge_contexts": checks.ridge_realisability(
                run.contexts[tr], action[tr], y[tr], run.contexts[nw], action[nw], y[nw]
            ),
            "ridge_pixels": checks.ridge_realisability(
                pixels[tr], action[tr], y[tr], pixels[nw], action[nw], y[nw]
            ),
        }
    return out


# --------------------------------------------------------------------- outputs


def metadata(run: FeatureRun) -> dict:
    """What the weights' metadata file records (besides the config)."""
    from manipulation.dataset.store import code_version

    return {
        "dataset": str(run.dataset_root),
        "dataset_manifest_sha256": run.manifest_sha256,
        "n_trials": len(run.trials),
        "train_foods": list(run.train_foods),
        "train_foods_rule": run.train_foods_rule,
        "n_train": int(run.train_rows.size),
        "n_holdout": int(run.holdout_rows.size),
        "curve": run.curve,
        "train_seconds": run.train_seconds,
        "code_version": code_version(),
        "torch_version": torch.__version__,
    }


def plot_curve(curve: list[dict], path: Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    epochs = [r["epoch"] for r in curve]
    ax.plot(epochs, [r["loss"] for r in curve], marker="o", label="training trials")
    if curve and "holdout_loss" in curve[0]:
        ax.plot(epochs, [r["holdout_loss"] for r in curve], marker="s", label="held-out trials")
    ax.set_xlabel("epoch")
    ax.set_ylabel("masked smooth-L1 loss")
    ax.set_title(title or "SPANet-style network: training curve")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fmt(x) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.3f}"


def report_markdown(run: FeatureRun) -> str:
    from manipulation.primitives import ACTIONS

    c, ch = run.config, run.checks
    lines = [
        "# SPANet-style contexts",
        "",
        f"Dataset `{run.dataset_root}` ({len(run.trials)} trials, manifest sha256 "
        f"`{run.manifest_sha256[:16]}`).",
        f"Network: d = {c.dim}, {'RGB-D' if c.use_depth else 'RGB'} {c.image_size} px, trunk "
        f"channels {list(c.channels)}, seed {c.seed}; targets clipped to {list(c.clip)}.",
        f"Training foods ({len(run.train_foods)}): {', '.join(run.train_foods)} "
        f"({run.train_foods_rule}).",
        f"Trials: {ch['n_train']} training, {ch['n_holdout']} held out "
        f"({c.holdout_fraction:.0%} of the training foods' trials by a hash of the trial id), "
        f"{ch['n_new']} of the other foods.",
    ]
    if run.train_seconds is None:
        lines.append(f"Weights loaded from `{run.weights_path}`.")
        trained_on = run.weights_meta.get("dataset_manifest_sha256")
        if trained_on and trained_on != run.manifest_sha256:
            lines.append(
                f"**Warning:** the weights were trained on another dataset (manifest "
                f"`{trained_on[:16]}`): the held-out trials below may have been seen."
            )
    else:
        lines.append(f"Training: {c.epochs} epochs in {run.train_seconds:.1f} s.")
    n = len(run.trials)
    lines += [
        f"Context extraction: {n} images in {run.extract_seconds:.2f} s "
        f"({n / run.extract_seconds:.0f} images/s, {c.threads} threads).",
        "",
    ]
    for key, title, base_rows in (
        (
            "holdout",
            "Held-out trials of the training foods",
            [("per-food-type mean (training trials)", "food_mean")],
        ),
        (
            "new_foods",
            "The other foods (never seen in training)",
            [
                ("per-action mean of the training foods", "action_mean"),
                ("oracle: these foods' own per-food mean (in-sample)", "oracle_food_mean"),
            ],
        ),
    ):
        if key not in ch:
            continue
        s = ch[key]
        lines += [f"## {title}", ""]
        if key == "new_foods":
            lines += [f"Foods: {', '.join(s['foods'])}.", ""]
        lines += [
            "| predictor | MAE | Brier (MSE) |",
            "|---|---|---|",
            f"| network | {_fmt(s['mae_network'])} | {_fmt(s['brier_network'])} |",
        ]
        for label, k in base_rows:
            lines.append(f"| {label} | {_fmt(s['mae_' + k])} | {_fmt(s['brier_' + k])} |")
        rc, rp = s["ridge_contexts"], s["ridge_pixels"]
        lines += [
            "",
            "Ridge regression of each action's success, fit on the training trials (lambda by "
            "5-fold CV), R² on these trials:",
            "",
            "| features | " + " | ".join(ACTIONS) + " | mean | pooled |",
            "|---|" + "---|" * (len(ACTIONS) + 2),
        ]
        for label, r in ((f"contexts (d = {c.dim})", rc),
                         (f"downsampled pixels ({ch['pixel_dim']})", rp)):  # fmt: skip
            cells = " | ".join(_fmt(v) for v in r["r2_per_action"])
            lines.append(f"| {label} | {cells} | {_fmt(r['r2_mean'])} | {_fmt(r['r2_pooled'])} |")
        lines.append("")
    return "\n".join(lines)


def write_outputs(run: FeatureRun, out_dir: Path) -> list[Path]:
    """contexts.npy (N x d float32), success_probabilities.npy (N x 6), a copy of the trial
    table (so the pair loads with ``bandit_data.load_trials``), the weights and metadata
    (when trained here), the training-curve PNG, the checks as JSON and the report."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    src_trials = run.dataset_root / TRIALS_FILE
    dst_trials = out / TRIALS_FILE
    if src_trials.resolve() != dst_trials.resolve():
        atomic_write(dst_trials, lambda f: f.write(src_trials.read_bytes()))
    paths.append(dst_trials)
    for name, arr in ((CONTEXTS_FILE, run.contexts), (PROBABILITIES_FILE, run.probabilities)):
        path = out / name
        atomic_write(path, lambda f, arr=arr: np.save(f, arr, allow_pickle=False))
        paths.append(path)
    if run.weights_path is None:
        run.weights_path = out / WEIGHTS_FILE
        paths += list(save_weights(run.weights_path, run.model, metadata(run)))
        run.weights_meta = json.loads(run.weights_path.with_suffix(".json").read_text())
    if run.curve:
        paths.append(plot_curve(run.curve, out / CURVE_FILE))
    checks_path = out / CHECKS_FILE
    checks_path.write_text(json.dumps(_jsonable(run.checks), indent=2, sort_keys=True) + "\n")
    report = out / REPORT_FILE
    report.write_text(report_markdown(run))
    return paths + [checks_path, report]


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x
