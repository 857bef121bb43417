"""``bitesim demo``: the main job on the shipped defaults, with no arguments.

1. The paper's main comparison - LinUCB vs Exp-Decay vs LinUCB-QG at w_task = 0.7, both
   weighted metrics (M_wt, M_wc), both workload models - from the full ``bitesim
   experiment`` grid on the shipped bandit dataset (``data/bandit/trials.parquet`` +
   ``contexts.npy``); its tables and Pareto plots go to ``OUT/experiment/``.
2. A short online episode (``bitesim online``): live Drake trials, the oracle expert of the
   shipped success table, LinUCB-QG with the comparison's tuned alpha and best w.
3. A Meshcat replay of one acquisition of that episode, the Pareto plot and the success-rate
   heatmap of the shipped dataset; then where everything is.

Whatever is not shipped yet is replaced, and the demo says so: no bandit dataset -> the
comparison runs on the synthetic 2048-d dataset; no trained network -> the online contexts
are block-averaged pixels; no trial dataset (``data/dataset``) -> a mini dataset of
``MINI_GRID`` is simulated into ``OUT/mini_dataset`` (about a minute; reused next time) for
the oracle's table, the pixel pretraining data and the heatmap.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

from learning.cli.online import SHIPPED_DATASET_DIR, SHIPPED_WEIGHTS, shipped

W_TASK = 0.7
ONLINE_ITEMS, ONLINE_ATTEMPTS = 4, 3
MINI_GRID = dict(foods=("banana", "carrot", "strawberry"), scenes=("isolated",), trials=2)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the main job on the shipped defaults",
        description="The paper's main comparison (LinUCB vs Exp-Decay vs LinUCB-QG at w_task "
        "= 0.7, both metrics) on the shipped dataset, a short online episode with live Drake "
        "trials and the oracle expert, a Meshcat replay of one acquisition, the Pareto plot "
        "and the success-rate heatmap.",
    )
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory")
    p.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    p.add_argument("--workers", type=int, default=2, help="processes for the comparison")
    p.set_defaults(func=run)


def _say(text: str = "") -> None:
    print(text, flush=True)


# --------------------------------------------------------------------- 1. comparison
def comparison(out: Path, seed: int, workers: int):
    """Run the experiment; print the w_task = 0.7 rows; return (result, shipped?)."""
    from learning import bandit_data, experiment
    from learning.cli.experiment import SHIPPED_CONTEXTS, SHIPPED_TRIALS

    trials, contexts = shipped(SHIPPED_TRIALS), shipped(SHIPPED_CONTEXTS)
    missing = [str(p) for p in (trials, contexts) if not p.is_file()]
    if missing:
        _say(f"  MISSING {', '.join(missing)} (the shipped bandit dataset: `bitesim features`)")
        _say("  -> the comparison runs on the synthetic 2048-d dataset instead")
        data = bandit_data.synthetic_dataset(dim=2048, seed=seed)
        source = f"synthetic (d=2048, seed {seed})"
    else:
        data = bandit_data.load_trials(trials, contexts)
        source = f"shipped {contexts}"
    description = f"{source}: {data.describe()}"
    _say(f"  dataset: {description}")
    config = experiment.ExperimentConfig(master_seed=seed)
    result = experiment.run_experiment(data, config, workers=workers)
    experiment.write_outputs(result, out, description)
    _say(f"  tuned alpha = {result.alpha:g}; {result.seconds:.0f} s")
    for (workload, metric), table in result.tables.items():
        rows = table[table["w_task"] == W_TASK]
        _say(f"\n  {metric}, workload {experiment._workload_title(workload)}:")
        text = experiment.table_markdown(rows, metric, config.cl_scale)
        for line in text.split("\n\n")[0].splitlines():
            _say("  " + line)
        best = rows.loc[rows[f"{metric}_mean"].idxmax(), "method"]
        _say(f"  -> best by {metric}: {best}")
    _say(f"\n  (M_wt and M_wc use the episode total of r_CL; mean ± std over {config.seeds} seeds)")
    return result, not missing


# --------------------------------------------------------------------- 2. online
def trial_dataset(out: Path, seed: int) -> tuple[Path, str]:
    """The shipped trial dataset, or the mini one (simulated now if needed)."""
    root = shipped(SHIPPED_DATASET_DIR)
    if (root / "manifest.json").is_file():
        return root, f"shipped {root}"
    from manipulation.dataset.generate import generate_dataset
    from manipulation.dataset.grid import DatasetGrid

    mini = out / "mini_dataset"
    grid = DatasetGrid(**MINI_GRID, master_seed=seed)
    _say(f"  MISSING {root} (the shipped trial dataset: `bitesim dataset --out data/dataset`)")
    _say(
        f"  -> simulating a mini dataset instead: {len(grid.foods)} foods x "
        f"{len(grid.scenes)} scene x 6 actions x {grid.trials} trials = {grid.size} trials "
        f"into {mini}"
    )
    t0 = time.perf_counter()
    result = generate_dataset(mini, grid, workers=2, progress=False)
    seconds = time.perf_counter() - t0
    _say(f"     {result.ran} simulated now, {result.already_done} reused, {seconds:.0f} s")
    return mini, f"mini {mini} (fallback)"


def online_episode(out: Path, seed: int, dataset: Path, result, tuned: bool) -> Path:
    """Run `bitesim online` with the oracle; returns its output directory."""
    from learning.cli import online as online_cli

    weights = shipped(SHIPPED_WEIGHTS)
    if not weights.is_file():
        _say(f"  MISSING {weights} (the trained network: `bitesim features`)")
        _say("  -> online contexts are block-averaged pixels instead")
    alpha = w = None
    if tuned:
        best = result.tables[("main", "M_wt")]
        row = best[(best["w_task"] == W_TASK) & (best["method"] == "LinUCB-QG")]
        alpha, w = result.alpha, float(row["param"].iloc[0])
        _say(f"  LinUCB-QG with the comparison's alpha = {alpha:g} and best w = {w:g}")
    from learning.experts import load_success_table

    table = load_success_table(dataset)
    foods = None  # D_v of the table ...
    if not table.validation_foods():
        foods = list(table.foods)  # ... unless no food has VS as its best pitch
        _say(f"  no food of {dataset} has VS as its best pitch: items from all its foods")
    ns = argparse.Namespace(
        method="LinUCB-QG", param=w, alpha=alpha, w_task=W_TASK, workload="main",
        pretrain=None, foods=foods, scenes=None, items=ONLINE_ITEMS, attempts=ONLINE_ATTEMPTS,
        seed=seed, expert="oracle", preview="auto", success_table=dataset, context="auto",
        weights=None, bandit_trials=None, bandit_contexts=None, dataset=dataset,
        out=out / "online", replay=None, resume=False, overwrite=True, max_steps=None,
    )  # fmt: skip
    code = online_cli.run(ns)
    if code:
        raise SystemExit(code)
    return ns.out


# --------------------------------------------------------------------- 3. pictures
def replay_one(out: Path, online_dir: Path) -> Path:
    """A Meshcat replay of the episode's first successful acquisition (else its first)."""
    from manipulation.replay import record_trial_html

    with open(online_dir / "steps.csv") as f:
        steps = list(csv.DictReader(f))
    step = next((s for s in steps if s["success"] == "True"), steps[0])
    path = out / f"replay_{step['food']}_{step['scene']}_{step['action']}.html"
    record, path = record_trial_html(
        path, step["scene"], step["food"], step["action"], int(step["seed"])
    )
    same = str(record.success) == step["success"] and record.reason == step["reason"]
    verdict = "success" if record.success else f"failure ({record.reason})"
    _say(
        f"  replay of step {int(step['t']) + 1} ({step['food']}, {step['scene']}, "
        f"{step['action']}: {verdict}{'' if same else ' - differs from the episode!'})"
    )
    return path


def heatmap(out: Path, dataset: Path) -> Path:
    from learning.report import build_report, plot_heatmap
    from manipulation.dataset import load_dataset

    return plot_heatmap(build_report(load_dataset(dataset)), out / "success_heatmap.png")


def run(args: argparse.Namespace) -> int:
    from manipulation.errors import ConfigError

    if args.workers < 1:
        raise ConfigError("--workers", args.workers, "an integer >= 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    _say("Bitesim demo 1/3: the paper's main comparison at w_task = 0.7 (bitesim experiment)")
    result, tuned = comparison(out / "experiment", args.seed, args.workers)
    t1 = time.perf_counter()
    _say("\nBitesim demo 2/3: an online episode with live Drake trials and the oracle expert")
    dataset, dataset_note = trial_dataset(out, args.seed)
    _say(f"  trial dataset: {dataset_note}")
    online_dir = online_episode(out, args.seed, dataset, result, tuned)
    t2 = time.perf_counter()
    _say("\nBitesim demo 3/3: a Meshcat replay, the Pareto plot and the success-rate heatmap")
    replay = replay_one(out, online_dir)
    heat = heatmap(out, dataset)
    pareto = out / "experiment" / "pareto_main_task.png"
    t3 = time.perf_counter()
    _say(
        f"\nDone in {t3 - t0:.0f} s (comparison {t1 - t0:.0f} s, online {t2 - t1:.0f} s, "
        f"pictures {t3 - t2:.0f} s). Everything is in {out}/:"
    )
    for label, path in (
        ("comparison tables", out / "experiment" / "tables.md"),
        ("Pareto plot", pareto),
        ("all Pareto plots", out / "experiment" / "pareto_*.png"),
        ("online episode", online_dir / "steps.csv"),
        ("its summary", online_dir / "summary.json"),
        ("observations", online_dir / "observations"),
        ("Meshcat replay", replay),
        ("success heatmap", heat),
    ):
        _say(f"  {label:18s} {path}")
    return 0
