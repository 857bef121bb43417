"""``docs/paper_comparison.md``: the report ``bitesim paper`` writes from its runs (the
claims, the evidence for each default reading, every reading's claims, the tables beside the
paper's numbers, the Pareto plots), with the CSVs and PNGs beside it."""

from __future__ import annotations

import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from learning import experiment, experiment_report
from learning.bandits.registry import kind_of
from learning.paper import (
    MAIN_W_TASK,
    METHOD_TITLES,
    WITHIN_KEY,
    WITHIN_READING,
    DatasetRun,
    PaperConfig,
    by_dataset,
    claims_on_given_grids,
    claims_table,
    holds_count,
    paper_numbers,
    run_paper,
    side_by_side,
    tuning_table,
)
from learning.paper_claims import CHECKS, Claim
from learning.readings import ALL_READINGS, CL_SCALE_TITLES, DEFAULT_READING, Reading
from learning.scoring import METRIC_KINDS


def _num(x, spec=".3f") -> str:
    return "–" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def _mark(count: int, n: int) -> str:
    if count == n:
        return "reproduced" if n == 1 else f"reproduced ({n}/{n} seeds)"
    if count == 0:
        return "not reproduced"
    return f"in {count} of {n} seeds"


def readings_markdown(runs: list[DatasetRun]) -> list[str]:
    """Readings x claims on one dataset (seeds in which each holds), with the first seed's
    main-table numbers."""
    first, n = runs[0], len(runs)
    head = "| reading | " + " | ".join(f"{i + 1}" for i in range(len(CHECKS)))
    head += " | QG f_q | QG r_CL | M_wt QG / ED / LinUCB (0.7, main) | tunes alpha |"
    lines = [head, "|---" * (len(CHECKS) + 5) + "|"]
    for reading in ALL_READINGS:
        tables = first.tables[reading]
        t = tables[("main", "M_wt")]
        t = t[t["w_task"] == MAIN_W_TASK].set_index("method")
        marks = " | ".join(f"{k}/{n}" for k in holds_count(runs, reading))
        name = f"**{reading.label}** (default)" if reading == DEFAULT_READING else reading.label
        m = " / ".join(f"{t.loc[k, 'M_wt_mean']:.3f}" for k in ("LinUCB-QG", "Exp-Decay", "LinUCB"))
        alphas = ", ".join(f"{run.tuned[reading]:g}" for run in runs)
        lines.append(
            f"| {name} | {marks} | {t.loc['LinUCB-QG', 'f_q_mean']:.3f} | "
            f"{t.loc['LinUCB-QG', 'r_cl_mean']:.3f} | {m} | {alphas} |"
        )
    return lines


def side_by_side_markdown(frame: pd.DataFrame, workload: str, metric: str) -> list[str]:
    sub = frame[(frame["workload"] == workload) & (frame["metric"] == metric)]
    reward = METRIC_KINDS[metric]
    lines = [
        f"| w_task | method | setting | {reward} (paper) | r_CL (paper) | f_q (paper) "
        f"| {metric} (paper) |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in sub.iterrows():
        here = r["w_task"] == MAIN_W_TASK
        paper_r = r["paper_reward"] if here or r["paper_M_source"] == "derived" else None
        paper_c = r["paper_r_cl"] if here or r["paper_M_source"] == "derived" else None
        paper_f = r["paper_f_q"] if here or r["paper_M_source"] == "derived" else None
        src = " (derived)" if r["paper_M_source"] == "derived" else ""
        lines.append(
            f"| {r['w_task']:g} | {METHOD_TITLES[r['method']]} | {r['setting']} "
            f"| {r['reward_mean']:.3f} ({_num(paper_r)}) | {r['r_cl_mean']:.3f} "
            f"({_num(paper_c)}) | {r['f_q_mean']:.3f} ({_num(paper_f)}) "
            f"| {r['M_mean']:.3f} ± {r['M_std']:.3f} ({_num(r['paper_M'])}{src}) |"
        )
    return lines


def _paper_table_name(workload: str, metric: str) -> str:
    known = {("main", "M_wt"): "Table 1 (w_task 0.7) and Table 4 (0.4-0.6)"}
    name = known.get((workload, metric))
    if name:
        return f"the paper's {name}"
    if workload == "delayed":
        return "the paper's time-delayed tables (6-9; cells not in this repository)"
    return "the paper's main-workload M_wc tables (cells not in this repository)"


def evidence_markdown(real: list[DatasetRun], within: DatasetRun | None = None) -> list[str]:
    """The arithmetic that chooses each default, from the real table's runs (and the first
    seed tuned under ``WITHIN_READING``)."""
    n = len(real)
    lines = ["- **kappa: converged by the 10th trial (`last`), only a* counting (`first`).**"]
    for rule in ("within", "last"):
        for ties in ("any", "first"):
            reading = Reading(kappa_rule=rule, kappa_ties=ties)
            parts, edges, at01, spread = [], 0, [], []
            for run in real:
                curve = experiment.alpha_curve(run.result.tuning, reading.kappa_column)
                top = run.tuned[reading]
                edges += experiment.alpha_edge(curve["alpha"], top) != ""
                parts.append(f"{top:g}")
                v = curve[np.isclose(curve["alpha"], 0.1)]["r_kappa"]
                at01 += [float(v.iloc[0])] if len(v) else []
                spread.append(float(curve["r_kappa"].max() - curve["r_kappa"].min()))
            conv = f"{np.mean(at01):.3f}" if at01 else "–"
            lines.append(
                f"  - `{rule}/{ties}`: tuned alpha per seed {', '.join(parts)} (on the grid's "
                f"edge in {edges} of {n}; the curve spans {np.mean(spread):.3f} in mean "
                f"convergence); LinUCB convergence at alpha 0.1 {conv} (mean over seeds; "
                "paper: a peak inside its grid, at 0.1, and convergence 0.40)."
            )
    lines.append(
        "  - Counting any hit within 10 trials rewards exploring: a large alpha tries every "
        "action within 10 trials, so that curve climbs toward the grid's top. Counting only "
        "the action the policy has settled on by the 10th trial is what gives a peak inside "
        "the grid; that curve is flat, though: the best mean moves from seed to seed by less "
        "than its noise, and a seed that tuned a small alpha by it barely asked. So the alpha "
        "is the best mean only where the tuning tells it from the others (`paired_se`, "
        "above); where it cannot, it is the paper's 0.1."
    )
    if within is not None:
        claims = within.claims[WITHIN_READING]
        notes = "; ".join(within.result.tuning_notes) or "no extension"
        tables = within.tables[WITHIN_READING]
        t = tables[("main", "M_wt")]
        qg = t[(t["w_task"] == MAIN_W_TASK) & (t["method"] == "LinUCB-QG")].iloc[0]
        lines.append(
            f"  - Tuned under its own rule (seed {within.seed}), `within/any` picks alpha "
            f"{within.result.alpha:g} ({notes}); LinUCB-QG's best setting ({qg['setting']}) "
            f"then asks f_q {qg['f_q_mean']:.3f} (paper: 0.391); the claims that hold under "
            f"`{WITHIN_READING.label}`: "
            f"{', '.join(f'#{i + 1}' for i, c in enumerate(claims) if c.holds) or 'none'} "
            f"of #1-#{len(claims)}."
        )
    lines.append("- **r_CL scale: the per-item total.** At w_task 0.7, main workload (seed 0):")
    first = real[0]
    for scale in ("mean", "item", "total"):
        reading = replace(DEFAULT_READING, cl_scale=scale)
        tables = first.tables[reading]
        t = tables[("main", "M_wt")]
        t = t[t["w_task"] == MAIN_W_TASK].set_index("method")
        counts = holds_count(real, reading)
        lines.append(
            f"  - `{scale}` ({CL_SCALE_TITLES[scale]}): LinUCB-QG {t.loc['LinUCB-QG', 'setting']} "
            f"asks f_q {t.loc['LinUCB-QG', 'f_q_mean']:.3f} at r_CL "
            f"{t.loc['LinUCB-QG', 'r_cl_mean']:.3f}; Exp-Decay r_CL "
            f"{t.loc['Exp-Decay', 'r_cl_mean']:.4f}; claims held (seeds of {n}): "
            f"{', '.join(str(k) for k in counts)} (paper: f_q 0.391 at r_CL -0.139; "
            "Exp-Query -0.026)."
        )
    lines += [
        "  - The three scales differ only by constant factors: the per-item total is the "
        "episode total divided by the number of items, the per-step mean is it divided by the "
        "number of steps (10x less again with 10 attempts per item). Against the same task "
        "reward, the episode total makes asking expensive and the per-step mean makes it "
        "nearly free; the per-item total is the reading whose r_CL and f_q come nearest the "
        "paper's.",
        "  - Under the main workload a query costs lambda_q v_t <= gamma_q / (1 - gamma) = 0.02, "
        "so an item of 10 attempts with 3.9 queries (f_q 0.391) costs at most 0.078: the "
        "paper's -0.139 is out of reach of every reading here with 10 attempts per item.",
        "- **Selection: the setting chosen at w_task 0.7 is held.** The paper's Tables 4, 5, 8 "
        "and 9 repeat each method's Table 1 r_task and r_CL at every w_task, so it held the "
        "setting; re-picking lets LinUCB-QG fall back to never asking, so it can at worst tie "
        "LinUCB and the flip at 0.4 cannot appear (claim 4 under `per_w_task` below).",
    ]
    return lines


def write_outputs(runs: list[DatasetRun], out: Path, doc: Path, seconds: float) -> list[Path]:
    """CSVs and plots into ``out``, the Markdown report to ``doc``. Tables and plots show
    each dataset's first seed; the claims count every seed."""
    out.mkdir(parents=True, exist_ok=True)
    doc.parent.mkdir(parents=True, exist_ok=True)
    numbers = paper_numbers()
    groups = by_dataset(runs)
    within = groups.pop(WITHIN_KEY, [None])[0]
    files = []

    def save(frame: pd.DataFrame, name: str) -> None:
        frame.to_csv(out / name, index=False, float_format="%.6g")
        files.append(out / name)

    save(claims_table(runs), "claims.csv")
    sides = {}
    for key, group in groups.items():
        first = group[0]
        sides[key] = side_by_side(first, numbers)
        save(sides[key], f"tables_{key}.csv")
        save(pd.concat([tuning_table(run).assign(seed=run.seed) for run in group]),
             f"tuning_{key}.csv")  # fmt: skip
        for workload in first.result.config.workloads:
            for kind in ("task", "kappa"):
                path = out / f"pareto_{key}_{workload}_{kind}.png"
                experiment_report.pareto_plot(first.result, workload, kind, path)
                files.append(path)
    rel = _relative(out, doc.parent)
    cfg = runs[0].result.config
    seeds = ", ".join(f"{key} {len(group)}" for key, group in groups.items())
    lines = [
        "# Bitesim vs the paper: when asking pays",
        "",
        'Written by `bitesim paper` (do not edit by hand). The paper: "To Ask or Not To Ask" '
        "(Banerjee, Dean, Bhattacharjee, CoRL 2023 OOD workshop). Its numbers in this "
        "repository are those quoted in `shared/docs/method.md` and issue #16 "
        "(`models/reference/paper_results.csv`); cells marked – are not in this repository, "
        "and *derived* cells follow from quoted ones.",
        "",
        f"Grid: {cfg.seeds} data seeds, {cfg.policy_seeds} Exp-Decay policy seeds, "
        f"alphas {', '.join(f'{a:g}' for a in cfg.alphas)} (extended past an edge up to "
        f"{cfg.alpha_extensions} times), c {', '.join(f'{c:g}' for c in cfg.c_values)}, "
        f"w {', '.join(f'{w:g}' for w in cfg.w_values)} (each extended past an edge on which "
        f"a chosen setting lies, up to {cfg.setting_extensions} times per edge: the grids run "
        f"are given per seed below); {cfg.env.trials_per_item} "
        f"attempts per item, items in {cfg.env.order}. Master seeds per dataset: {seeds} "
        "(a real-table seed also draws new synthetic contexts). "
        f"Alpha: {experiment.ALPHA_CHOICE_RULES[cfg.alpha_choice]} "
        f"(`--alpha-choice {cfg.alpha_choice}`). "
        f"Whole run: {seconds:.0f} s on {os.cpu_count()} cores.",
        "",
        f"**Default reading:** {DEFAULT_READING.describe()} (`{DEFAULT_READING.label}`).",
        "",
        "## The claims",
        "",
        "| # | claim | " + " | ".join(groups) + " |",
        "|---|---|" + "---|" * len(groups),
    ]
    counts = {key: holds_count(group, DEFAULT_READING) for key, group in groups.items()}
    for i in range(len(CHECKS)):
        text = groups[next(iter(groups))][0].claims[DEFAULT_READING][i].text
        cells = " | ".join(_mark(counts[k][i], len(g)) for k, g in groups.items())
        lines.append(f"| {i + 1} | {text} | {cells} |")
    lines += _given_grid_lines(groups, counts)
    lines += ["", "Under the default reading, the numbers that decide each claim:", ""]
    for key, group in groups.items():
        for run in group:
            claims = run.claims[DEFAULT_READING]
            lines.append(
                f"- **{key}, seed {run.seed}** (tuned alpha {run.result.alpha:g}; "
                f"{_grids_run(run)})"
            )
            lines += [f"  - {i + 1}. {c.detail}" for i, c in enumerate(claims)]
            lines += [
                f"  - claim {i + 1} not reproduced: {_why_not(c, run)}"
                for i, c in enumerate(claims)
                if not c.holds
            ]
    lines += ["", "## Which reading", ""]
    if "real" in groups:
        lines += [
            "Each default is the reading that reproduces the paper's published numbers and "
            f"claims from the real robot's success table ({len(groups['real'])} seeds):",
            "",
            *evidence_markdown(groups["real"], within),
            "",
        ]
    for group in groups.values():
        lines += [
            f"### Every reading on {group[0].title}",
            "",
            f"{group[0].description}. Claims numbered as above, counted over the "
            f"{len(group)} seed(s); the numbers are seed {group[0].seed}'s; *tunes alpha*: "
            "the alpha that reading's kappa would choose, per seed (the tables use the "
            "default reading's).",
            "",
            *readings_markdown(group),
            "",
        ]
    for key, group in groups.items():
        run = group[0]
        lines += [f"## Tables on {run.title} (seed {run.seed})", "", f"{run.description}.", ""]
        lines += _tuning_lines(run)
        for (workload, metric), _ in run.result.tables.items():
            lines += [
                f"### {metric}, {experiment_report.workload_title(workload)}: "
                f"{_paper_table_name(workload, metric)}",
                "",
                "Bitesim (paper) per cell.",
                "",
                *side_by_side_markdown(sides[key], workload, metric),
                "",
            ]
        lines += [
            "Pareto plots (one point per setting; filled: each method's best):",
            "",
            *[
                f"![{key} {w} {k}]({rel}/pareto_{key}_{w}_{k}.png)"
                for w in run.result.config.workloads
                for k in ("task", "kappa")
            ],
            "",
        ]
    doc.write_text("\n".join(lines) + "\n", encoding="utf-8")
    files.append(doc)
    return files


def _tuning_lines(run: DatasetRun) -> list[str]:
    kappa = DEFAULT_READING.kappa_column
    lines = [
        f"LinUCB tuning (default kappa reading; chosen alpha {run.result.alpha:g}):",
        "",
        experiment_report.tuning_markdown(
            run.result.tuning, run.result.alpha, run.result.config.pretrain_settings, kappa
        ),
        "",
    ]
    lines += [f"- {note}" for note in run.result.tuning_notes]
    lines += [f"- {note}" for note in run.result.setting_notes]
    notes = run.result.tuning_notes or run.result.setting_notes
    return [*lines, ""] if notes else lines


def _given_grid_lines(groups: dict, counts: dict) -> list[str]:
    """What the settings' grid extensions changed in the claims (counts from the same
    episodes without the added settings), or that they changed nothing."""
    runs = [run for group in groups.values() for run in group]
    if not any(run.result.added_settings(m) for run in runs for m in run.result.grids):
        return []
    changed = []
    for key, group in groups.items():
        given = [claims_on_given_grids(run) for run in group]
        for i in range(len(CHECKS)):
            n = sum(claims[i].holds for claims in given)
            if n != counts[key][i]:
                changed.append(
                    f"claim {i + 1} on {key} {_mark(n, len(group))} on the grids as given "
                    f"({_mark(counts[key][i], len(group))} with the extensions)"
                )
    if not changed:
        return ["", "On the grids as given (no extension of c or w) every claim counts the same."]
    return ["", "On the grids as given (no extension of c or w): " + "; ".join(changed) + "."]


def _grids_run(run: DatasetRun) -> str:
    """The settings' grids the run swept, e.g. ``c 0.05-1 (2 extensions), w 2-200``."""
    parts = []
    for method, values in run.result.grids.items():
        added = len(run.result.added_settings(method))
        span = f"{kind_of(method).param} {min(values):g}-{max(values):g}"
        parts.append(f"{span} ({added} extension{'s' if added != 1 else ''})" if added else span)
    return ", ".join(parts) if parts else "no swept settings"


def _why_not(claim: Claim, run: DatasetRun) -> str:
    """Why a claim fails on a run, from its numbers where they say it."""
    tables = run.tables[DEFAULT_READING]
    if claim.key == "linucb_wins_at_0.4":
        t = tables[("main", "M_wt")]
        t = t[t["w_task"] == 0.4].set_index("method")
        lin, qg = t.loc["LinUCB", "M_wt_mean"], t.loc["LinUCB-QG", "r_task_mean"]
        if lin > t.loc["LinUCB-QG", "M_wt_mean"]:
            return f"LinUCB leads at 0.4 but LinUCB-QG does not lead at 0.6 ({claim.detail})"
        needed = (lin - 0.4 * qg) / 0.6
        return (
            f"for LinUCB to win at w_task 0.4, LinUCB-QG's held setting would need r_CL < "
            f"{needed:.3f}; it has {t.loc['LinUCB-QG', 'r_cl_mean']:.3f} (its r_task gain "
            "outweighs what its queries cost at that scale)"
        )
    if claim.key == "delayed_hurts_exp_decay" and run.result.config.env.order == "blocks":
        return (
            "Exp-Decay asks only on an item's first attempt and items come in blocks of "
            f"{run.result.config.env.trials_per_item} attempts, so its queries are isolated, "
            "and the time-delayed model charges an isolated query lambda_q v_(t-1), next to "
            "nothing after the quiet steps before it"
        )
    return f"{claim.key}: {claim.detail}"


def _relative(path: Path, start: Path) -> str:
    return os.path.relpath(path.resolve(), start.resolve())


def run_and_write(config: PaperConfig, out: Path, doc: Path, say=print) -> list[Path]:
    """Run every dataset and write the report; returns the files written."""
    t0 = time.perf_counter()
    runs = run_paper(config, say)
    return write_outputs(runs, Path(out), Path(doc), time.perf_counter() - t0)
