"""``bitesim demo``: the main job on the shipped defaults.

The paper's main comparison (LinUCB vs Exp-Decay vs LinUCB-QG at w_task = 0.7, both metrics)
on the shipped dataset, a short online episode with live Drake trials and the oracle expert,
a Meshcat replay of one acquisition, the Pareto plot and the success-rate heatmap.

1. The paper's main comparison - LinUCB vs Exp-Decay vs LinUCB-QG at w_task = 0.7, both
   weighted metrics (M_wt, M_wc), both workload models - from the full ``bitesim
   experiment`` grid on the contexts of the shipped trial dataset (``data/dataset``); its
   tables and Pareto plots go to ``OUT/experiment/``. The contexts come from the
   SPANet-style network trained on that dataset: 187 MB of weights are not shipped, so the
   first run trains it (deterministic, ~1 min on 2 cores) into ``data/bandit`` and later
   runs reuse it (:mod:`learning.shipped`).
2. A short online episode (``bitesim online``): live Drake trials, the network's contexts,
   the oracle expert of the shipped success table, LinUCB-QG with the comparison's chosen
   defaults (its tuned alpha and LinUCB-QG's best w by M_wt at w_task 0.7, main workload,
   under the default reading), pretrained like the comparison. Its items are D_v foods, new
   to the pretrained model, on the plate (the isolated scene); each step prints the query gap
   against w * c_CL(t). Then LinUCB alone runs on the same items and seeds
   (:func:`learning.online_baseline.linucb_alongside`) and the two are printed side by side.
3. A Meshcat replay of one acquisition of that episode, the Pareto plot and the success-rate
   heatmap of the shipped dataset; then where everything is.

Without ``data/dataset`` (a partial checkout) a mini dataset of ``MINI_GRID`` is simulated
into ``OUT/mini_dataset`` (about a minute; reused next time) and the network is trained on
it into ``OUT/mini_bandit``; the demo says so.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

from learning import shipped
from learning.cli import options

W_TASK = 0.7
ONLINE_ITEMS, ONLINE_ATTEMPTS = 4, 3
ONLINE_SCENES = ("isolated",)  # the food alone on the plate
MINI_GRID = dict(foods=("banana", "carrot", "strawberry"), scenes=("isolated",), trials=2)


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_path(p, "--out", "out/demo", "output directory")
    options.add_seed(p)
    options.add_workers(p, default=2, what="processes for the comparison")
    p.set_defaults(func=run, output_dirs=("out",))


def _say(text: str = "") -> None:
    print(text, flush=True)


# --------------------------------------------------------------------- 0. data
def trial_dataset(out: Path, seed: int) -> tuple[Path, Path, str]:
    """(trial dataset, its bandit-data folder, a note): the shipped ones, or a mini dataset
    simulated now (with its bandit data beside it) when ``data/dataset`` is missing."""
    if shipped.has_trial_dataset():
        return shipped.DATASET_DIR, shipped.BANDIT_DIR, f"shipped {shipped.DATASET_DIR}"
    from manipulation.dataset.generate import generate_dataset
    from manipulation.dataset.grid import DatasetGrid

    mini = out / "mini_dataset"
    grid = DatasetGrid(**MINI_GRID, master_seed=seed)
    _say(f"  MISSING {shipped.DATASET_DIR} (the shipped trial dataset)")
    _say(
        f"  -> simulating a mini dataset instead: {len(grid.foods)} foods x "
        f"{len(grid.scenes)} scene x 6 actions x {grid.trials} trials = {grid.size} trials "
        f"into {mini}"
    )
    t0 = time.perf_counter()
    result = generate_dataset(mini, grid, workers=2, progress=False)
    seconds = time.perf_counter() - t0
    _say(f"     {result.ran} simulated now, {result.already_done} reused, {seconds:.0f} s")
    return mini, out / "mini_bandit", f"mini {mini} (fallback)"


# --------------------------------------------------------------------- 1. comparison
def comparison(out: Path, seed: int, workers: int, bandit: Path):
    """Run the experiment on ``bandit``'s contexts; print the w_task = 0.7 rows."""
    from learning import bandit_data, experiment, experiment_report

    data = bandit_data.load_trials(bandit / shipped.TRIALS.name, bandit / shipped.CONTEXTS.name)
    description = f"contexts {bandit / shipped.CONTEXTS.name}: {data.describe()}"
    _say(f"  dataset: {description}")
    config = experiment.ExperimentConfig(master_seed=seed)
    result = experiment.run_experiment(data, config, workers=workers)
    experiment_report.write_outputs(result, out, description)
    _say(f"  tuned alpha = {result.alpha:g}; {result.seconds:.0f} s")
    for (workload, metric), table in result.tables.items():
        rows = table[table["w_task"] == W_TASK]
        _say(f"\n  {metric}, workload {experiment_report.workload_title(workload)}:")
        text = experiment_report.table_markdown(rows, metric, config.reading)
        for line in text.split("\n\n")[0].splitlines():
            _say("  " + line)
        best = rows.loc[rows[f"{metric}_mean"].idxmax(), "method"]
        _say(f"  -> best by {metric}: {best}")
    _say(f"\n  (reading: {config.reading.describe()}; mean ± std over {config.seeds} seeds)")
    return result


# --------------------------------------------------------------------- 2. online
def online_episode(out: Path, seed: int, dataset: Path, bandit: Path, result) -> Path:
    """Run `bitesim online` with the oracle, then LinUCB alone on the same items; returns
    the episode's output directory."""
    from learning import bandit_data, online
    from learning.experts import load_success_table
    from learning.online_baseline import comparison_lines, linucb_alongside
    from learning.online_run import OnlineOptions, run_online

    best = result.tables[("main", "M_wt")]
    row = best[(best["w_task"] == W_TASK) & (best["method"] == "LinUCB-QG")]
    alpha, w = result.alpha, float(row["param"].iloc[0])
    _say(
        f"  LinUCB-QG with the comparison's alpha = {alpha:g} and its best w = {w:g} "
        f"(M_wt, w_task {W_TASK:g}, main workload); items: D_v foods on the plate"
    )
    table = load_success_table(dataset)
    foods = None  # D_v of the table ...
    if not table.validation_foods():
        foods = list(table.foods)  # ... unless no food has VS as its best pitch
        _say(f"  no food of {dataset} has VS as its best pitch: items from all its foods")
    options = OnlineOptions(
        method="LinUCB-QG", param=w, alpha=alpha, w_task=W_TASK, workload="main",
        foods=foods, scenes=ONLINE_SCENES, items=ONLINE_ITEMS, attempts=ONLINE_ATTEMPTS,
        seed=seed, expert="oracle", success_table=dataset, context="network",
        weights=bandit / shipped.WEIGHTS.name, bandit_trials=bandit / shipped.TRIALS.name,
        bandit_contexts=bandit / shipped.CONTEXTS.name, dataset=dataset,
        out=out / "online", overwrite=True,
    )  # fmt: skip
    episode = run_online(options)
    pretraining = online.Pretraining(
        bandit_data.load_trials(options.bandit_trials, options.bandit_contexts),
        str(options.bandit_contexts),
    )
    _say("\n  LinUCB alone on the same items, pieces and seeds (no queries):")
    alone = linucb_alongside(episode, pretraining, table, progress=_say)
    _say(f"  ({alone['simulated']} of {len(alone['steps'])} steps needed their own simulation)")
    _say("")
    for line in comparison_lines(episode, alone):
        _say("  " + line)
    return options.out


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
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    _say("Bitesim demo 0/3: the shipped data")
    dataset, bandit, dataset_note = trial_dataset(out, args.seed)
    _say(f"  trial dataset: {dataset_note}")
    shipped.ensure_bandit_data(dataset, bandit, say=_say)
    _say(f"  network and contexts: {bandit}")
    t1 = time.perf_counter()
    _say("\nBitesim demo 1/3: the paper's main comparison at w_task = 0.7 (bitesim experiment)")
    result = comparison(out / "experiment", args.seed, args.workers, bandit)
    t2 = time.perf_counter()
    _say("\nBitesim demo 2/3: an online episode with live Drake trials and the oracle expert")
    online_dir = online_episode(out, args.seed, dataset, bandit, result)
    t3 = time.perf_counter()
    _say("\nBitesim demo 3/3: a Meshcat replay, the Pareto plot and the success-rate heatmap")
    replay = replay_one(out, online_dir)
    heat = heatmap(out, dataset)
    pareto = out / "experiment" / "pareto_main_task.png"
    t4 = time.perf_counter()
    _say(
        f"\nDone in {t4 - t0:.0f} s (data {t1 - t0:.0f} s, comparison {t2 - t1:.0f} s, online "
        f"{t3 - t2:.0f} s, pictures {t4 - t3:.0f} s). Everything is in {out}/:"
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
