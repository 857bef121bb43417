"""The experiment's outputs: Markdown tables, the tuning curve, Pareto plots in the paper's
style, CSVs and a JSON manifest (:func:`write_outputs`), and the terminal summary."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from learning.experiment import ExperimentResult, tuning_once
from learning.readings import CL_SCALE_TITLES, Reading
from learning.scoring import METHODS, METRIC_KINDS
from learning.workload import MODELS


def _pm(mean: float, std: float) -> str:
    std = 0.0 if not np.isfinite(std) else std
    return f"{mean:.4f} ± {std:.4f}"


def tuning_summary(tuning: pd.DataFrame) -> pd.DataFrame:
    """Mean and std over seeds of r_kappa (both tie rules) and r_task per (pretraining
    setting, alpha)."""
    once = tuning_once(tuning)
    cols = [c for c in tuning.columns if c.startswith("r_kappa")] + ["r_task"]
    g = once.groupby(["pretrain", "alpha"])[cols].agg(["mean", "std"])
    g.columns = [f"{a}_{b}" for a, b in g.columns]
    return g.reset_index()


def tuning_markdown(
    tuning: pd.DataFrame, alpha: float, settings: tuple[str, ...], kappa: str = "r_kappa"
) -> str:
    """alpha x pretraining table of mean convergence (± std over seeds): the whole curve."""
    summary = tuning_summary(tuning)
    lines = [
        "| alpha | " + " | ".join(f"r_kappa ({s})" for s in settings) + " | mean |",
        "|---" * (len(settings) + 2) + "|",
    ]
    for a in sorted(summary["alpha"].unique()):
        cells = []
        for s in settings:
            row = summary[(summary["alpha"] == a) & (summary["pretrain"] == s)].iloc[0]
            cells.append(_pm(row[f"{kappa}_mean"], row[f"{kappa}_std"]))
        mean = summary[summary["alpha"] == a][f"{kappa}_mean"].mean()
        mark = " **(chosen)**" if a == alpha else ""
        lines.append(f"| {a:g}{mark} | " + " | ".join(cells) + f" | {mean:.4f} |")
    return "\n".join(lines)


def table_markdown(table: pd.DataFrame, metric: str, reading: Reading) -> str:
    """One results table in the paper's layout: per w_task, the best setting per method."""
    reward = METRIC_KINDS[metric]
    head = (
        f"| w_task | Method | Setting | {reward} | r_CL ({CL_SCALE_TITLES[reading.cl_scale]}) "
        f"| f_q | {metric} |"
    )
    lines = [head, "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['w_task']:g} | {r['method']} | {r['setting']} "
            f"| {_pm(r[f'{reward}_mean'], r[f'{reward}_std'])} "
            f"| {_pm(r['r_cl_mean'], r['r_cl_std'])} "
            f"| {_pm(r['f_q_mean'], r['f_q_std'])} "
            f"| {_pm(r[f'{metric}_mean'], r[f'{metric}_std'])} |"
        )
    return "\n".join(lines) + f"\n\nReading: {reading.describe()}. Mean ± std over seeds."


def workload_title(name: str) -> str:
    m = MODELS[name]
    kind = "time-delayed" if m.delayed else "rebounding"
    return f"{name} ({kind}; λ_q={m.lambda_q:g}, γ={m.gamma:g}, γ_q={m.gamma_q:g})"


def pareto_plot(result: ExperimentResult, workload: str, kind: str, path: Path) -> None:
    """r_task (kind="task") or r_kappa (kind="kappa") against r_CL, one point per setting,
    one panel per w_task; each method's best setting (by M_wt or M_wc) is filled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = result.config
    reward, metric = ("r_task", "M_wt") if kind == "task" else ("r_kappa", "M_wc")
    cl = "r_cl"
    colors = {"LinUCB": "tab:blue", "Exp-Decay": "tab:orange", "LinUCB-QG": "tab:green"}
    markers = {"LinUCB": "s", "Exp-Decay": "^", "LinUCB-QG": "o"}
    fig, axes = plt.subplots(
        1, len(cfg.w_tasks), figsize=(4 * len(cfg.w_tasks), 3.6), sharey=True, squeeze=False
    )
    best = result.tables[(workload, metric)]
    for ax, w_task in zip(axes[0], cfg.w_tasks, strict=True):
        sub = result.settings[
            (result.settings["scored_workload"] == workload) & (result.settings["w_task"] == w_task)
        ]
        chosen = best[best["w_task"] == w_task]
        for method in METHODS:
            pts = sub[sub["method"] == method]
            if pts.empty:
                continue
            win = chosen[chosen["method"] == method]["setting"].tolist()
            filled = pts["setting"].isin(win).to_numpy()
            x, y = pts[f"{cl}_mean"].to_numpy(), pts[f"{reward}_mean"].to_numpy()
            ax.scatter(
                x[~filled],
                y[~filled],
                facecolors="none",
                edgecolors=colors[method],
                marker=markers[method],
                s=40,
            )
            ax.scatter(
                x[filled],
                y[filled],
                color=colors[method],
                marker=markers[method],
                s=60,
                label=method,
            )
        ax.set_title(f"w_task = {w_task:g}")
        ax.set_xlabel(f"r_CL ({CL_SCALE_TITLES[cfg.reading.cl_scale]})")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(reward)
    axes[0][-1].legend(fontsize=8, loc="lower left")
    fig.suptitle(
        f"{reward} vs r_CL, workload {workload_title(workload)}; filled: best by {metric}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def write_outputs(result: ExperimentResult, out: str | Path, dataset: str = "") -> list[Path]:
    """Markdown + CSV tables, Pareto PNGs and a JSON manifest into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = result.config
    files: list[Path] = []

    def save_csv(frame: pd.DataFrame, name: str) -> None:
        frame.to_csv(out / name, index=False, float_format="%.10g")
        files.append(out / name)

    save_csv(result.tuning, "tuning_episodes.csv")
    save_csv(tuning_summary(result.tuning), "tuning.csv")
    save_csv(result.episodes, "episodes.csv")
    save_csv(result.settings, "settings.csv")
    md = ["# Bitesim bandit evaluation", ""]
    if dataset:
        md += [f"Dataset: {dataset}", ""]
    md += [
        f"Master seed {cfg.master_seed}; {cfg.seeds} data seeds; {cfg.policy_seeds} policy "
        f"seeds for Exp-Decay; {cfg.env.trials_per_item} trials per item. Reading: "
        f"{cfg.reading.describe()}.",
        "",
        "## LinUCB tuning (mean r_kappa on D_v)",
        "",
        tuning_markdown(
            result.tuning, result.alpha, cfg.pretrain_settings, cfg.reading.kappa_column
        ),
        "",
        f"Chosen alpha = {result.alpha:g} (lambda = {cfg.lam:g}).",
        *[f"- {note}" for note in result.tuning_notes],
        *[f"- {note}" for note in result.setting_notes],
        "",
    ]
    for (workload, metric), table in result.tables.items():
        save_csv(table, f"best_{workload}_{metric}.csv")
        md += [
            f"## {metric}, workload {workload_title(workload)}",
            "",
            table_markdown(table, metric, cfg.reading),
            "",
        ]
    (out / "tables.md").write_text("\n".join(md), encoding="utf-8")
    files.append(out / "tables.md")
    for workload in cfg.workloads:
        for kind in ("task", "kappa"):
            path = out / f"pareto_{workload}_{kind}.png"
            pareto_plot(result, workload, kind, path)
            files.append(path)
    manifest = {
        "config": asdict(cfg),
        "alpha": result.alpha,
        "dataset": dataset,
        "seconds": round(result.seconds, 2),
        "files": [p.name for p in files],
    }
    (out / "experiment.json").write_text(json.dumps(manifest, indent=2, default=str))
    files.append(out / "experiment.json")
    result.files = files
    return files


def summary_text(result: ExperimentResult) -> str:
    """A few lines for the terminal: the tuned alpha and the main-preference winners."""
    cfg = result.config
    w_main = 0.7 if 0.7 in cfg.w_tasks else cfg.w_tasks[-1]
    lines = [
        f"tuned alpha = {result.alpha:g}; "
        f"{len(result.tuning)} tuning + {len(result.episodes)} evaluation rows "
        f"in {result.seconds:.1f} s"
    ]
    for (workload, metric), table in result.tables.items():
        t = table[table["w_task"] == w_main]
        parts = [f"{r['method']} {r['setting']} {r[f'{metric}_mean']:.4f}" for _, r in t.iterrows()]
        winner = t.loc[t[f"{metric}_mean"].idxmax(), "method"] if len(t) else "-"
        lines.append(
            f"{workload:>7} {metric} (w_task={w_main:g}): "
            + "; ".join(parts)
            + f"  -> best {winner}"
        )
    return "\n".join(lines)
