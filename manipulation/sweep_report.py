"""Write a sweep's report: CSV and Markdown tables, PNG plots, Meshcat replays, report.html.

Everything goes into one directory next to the sweep's journal:

- ``summary.csv`` / ``summary.md``: success per primitive, food and scene (Wilson 95%
  intervals), failures, planning failures by stage/constraint, costs;
- ``compare.csv`` / ``compare.md`` (with a baseline): paired differences per food and scene;
- ``study.csv`` and ``study_*.png`` (with ``vary``): success and costs against the values;
- ``replays/*.html``: one self-contained Meshcat replay of a failure and of a success per
  primitive and food, each written once (a file already there is kept);
- ``report.html``: all of it on one page, the plots embedded, the replays linked.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

from manipulation.atomic import atomic_write_text
from manipulation.sweep import (
    SweepResult,
    compare,
    replay_choices,
    replay_name,
    study,
    summarise,
)

SUMMARY_COLUMNS = [
    "action", "food", "scene", "trials", "success_rate", "ci_low", "ci_high",
    "planning_failed", "failures", "planning_failures", "peak_force_n", "duration_s",
    "peak_limit_fraction",
]  # fmt: skip
COST_PLOTS = (
    ("peak_force_n", "median peak tine force (N)"),
    ("duration_s", "median plan duration (s)"),
    ("peak_limit_fraction", "peak fraction of the arm's limits"),
)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def markdown_table(table, columns: list[str]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in table[columns].itertuples(index=False):
        lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
    return "\n".join(lines)


def _write_table(table, columns, out: Path, stem: str, title: str) -> list[Path]:
    csv, md = out / f"{stem}.csv", out / f"{stem}.md"
    atomic_write_text(csv, table[columns].to_csv(index=False))
    atomic_write_text(md, f"# {title}\n\n" + markdown_table(table, columns) + "\n")
    return [csv, md]


def plot_study(table, variations, out: Path) -> list[Path]:
    """Success (with Wilson intervals and the planning-failure band) and each cost against
    the first varied field, one line per food; one figure per value of a second field."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = variations[0].field
    second = variations[1].field if len(variations) > 1 else None
    groups = table.groupby(second) if second else [(None, table)]
    paths = []
    for value, part in groups:
        suffix = f"_{second}={value:g}" if second else ""
        fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), dpi=100)
        ax = axes[0][0]
        for food, rows in part.groupby("food"):
            rows = rows.sort_values(x)
            line = ax.plot(rows[x], rows["success_rate"], marker="o", ms=3, label=food)[0]
            ax.fill_between(
                rows[x], rows["ci_low"], rows["ci_high"], color=line.get_color(), alpha=0.12, lw=0
            )
        band = part.groupby(x)["planning_failed"].mean().sort_index()
        ax.fill_between(
            band.index, 0, band.values, color="k", alpha=0.25, step="mid",
            label="planning failed (mean over foods)",
        )  # fmt: skip
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("success rate (95% Wilson)")
        ax.set_xlabel(x)
        ax.legend(fontsize=6, ncol=2)
        for axis, (column, label) in zip(axes.flat[1:], COST_PLOTS, strict=True):
            for _food, rows in part.groupby("food"):
                rows = rows.sort_values(x)
                axis.plot(rows[x], rows[column], marker="o", ms=3)
            axis.set_ylabel(label)
            axis.set_xlabel(x)
        fig.suptitle(f"parameter study: {x}" + (f" at {second} = {value:g}" if second else ""))
        fig.tight_layout()
        path = out / f"study_{x}{suffix}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def plot_compare(table, out: Path) -> Path:
    """Paired difference per food (pooled over scenes) with both intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pooled = table[table.scene == "pooled"]
    actions = list(dict.fromkeys(pooled.action))
    fig, ax = plt.subplots(figsize=(9, 0.35 * len(pooled) + 1.5), dpi=100)
    labels = []
    for i, row in enumerate(pooled.itertuples()):
        y = len(pooled) - i
        ax.plot(
            [row.independent_ci_low, row.independent_ci_high],
            [y - 0.15] * 2,
            color="0.6",
            lw=3,
            solid_capstyle="butt",
            label="independent rates" if i == 0 else None,
        )
        ax.plot(
            [row.ci_low, row.ci_high],
            [y + 0.15] * 2,
            color=f"C{actions.index(row.action)}",
            lw=3,
            solid_capstyle="butt",
            label="paired" if i == 0 else None,
        )
        ax.plot(row.difference, y, "ko", ms=4)
        labels.append((y, f"{row.action} - {row.baseline}: {row.food}"))
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks([y for y, _ in labels], [t for _, t in labels], fontsize=7)
    ax.set_xlabel("success-rate difference, new - baseline (95% intervals)")
    ax.set_xlim(-1.02, 1.02)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = out / "compare.png"
    fig.savefig(path)
    plt.close(fig)
    return path  # fmt: skip


def write_replays(
    records: list[dict], out: Path, write_replay, progress: bool = True
) -> dict[tuple, Path]:
    """A replay of one failure and one success per primitive and food (written once).
    ``write_replay(path, record)`` records one trial as a self-contained HTML file
    (:func:`manipulation.replay.record_sweep_replay`; the replay is a leaf the core does
    not import, so its caller hands it in)."""
    from tqdm import tqdm

    replays = out / "replays"
    replays.mkdir(parents=True, exist_ok=True)
    chosen = replay_choices(records)
    links = {}
    for r in tqdm(chosen, desc="replays", unit="replay", disable=not progress):
        path = replays / replay_name(r)
        if not path.is_file():
            write_replay(path, r)
        links[(r["action"], r["food"], bool(r["success"]))] = path
    return links


def _html_table(table, columns) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(v))}</td>" for v in row) + "</tr>"
        for row in table[columns].itertuples(index=False)
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _img(path: Path) -> str:
    import base64

    data = base64.b64encode(path.read_bytes()).decode()
    return f'<p><img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}"></p>'


STYLE = """body{font-family:sans-serif;margin:2em;max-width:1200px}
table{border-collapse:collapse;font-size:12px;margin:1em 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}th{background:#f0f0f0}
img{max-width:100%}"""


def write_report(result: SweepResult, out: Path, write_replay=None) -> list[Path]:
    """Write every table, plot, replay (with ``write_replay``, see :func:`write_replays`;
    None: no replays) and report.html; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    records = result.records
    config = result.config
    summary = summarise(records)
    paths = _write_table(
        summary, SUMMARY_COLUMNS, out, "summary", "Sweep: success per primitive, food and scene"
    )
    sections = [("Success per primitive, food and scene", _html_table(summary, SUMMARY_COLUMNS))]
    baseline = config.baseline or (
        config.primitives[0].name if len(config.primitives) > 1 else None
    )
    if baseline and not config.vary:
        table = compare(records, baseline)
        columns = list(table.columns)
        paths += _write_table(
            table, columns, out, "compare", f"Paired comparison against {baseline}"
        )
        png = plot_compare(table, out)
        paths.append(png)
        sections.append(
            (f"Paired comparison against {baseline}", _img(png) + _html_table(table, columns))
        )
    if config.vary:
        table = study(records, config.vary)
        columns = [v.field for v in config.vary] + [c for c in SUMMARY_COLUMNS if c != "scene"]
        paths += _write_table(table, columns, out, "study", "Parameter study")
        pngs = plot_study(table, config.vary, out)
        paths += pngs
        sections.append(
            ("Parameter study", "".join(_img(p) for p in pngs) + _html_table(table, columns))
        )
    if write_replay is not None:
        links = write_replays(records, out, write_replay, config.progress)
        rows = "".join(
            f"<tr><td>{html.escape(a)}</td><td>{html.escape(f)}</td><td>"
            + " ".join(
                f'<a href="{html.escape(str(links[(a, f, ok)].relative_to(out)))}">{label}</a>'
                for ok, label in ((False, "failure"), (True, "success"))
                if (a, f, ok) in links
            )
            + "</td></tr>"
            for a, f in dict.fromkeys((k[0], k[1]) for k in links)
        )
        sections.append(
            (
                "Replays",
                f"<table><tr><th>primitive</th><th>food</th><th>replay</th></tr>{rows}</table>",
            )
        )
        paths += sorted(set(links.values()))
    intro = (
        f"<p>{len(records)} trials ({result.ran} run now, {result.reused} from the journal): "
        f"{len(result.primitives)} primitive(s) x {len(config.foods)} food(s) x "
        f"{len(config.scenes)} scene(s) x {config.seeds} seed(s) from {config.first_seed}. "
        "Every primitive runs on the same seeds: the same pieces, poses and perception "
        "error. Intervals are 95%: Wilson for rates, Newcombe's paired score interval for "
        "differences.</p>"
    )
    changes = records[0].get("skewer") if records else None
    if changes:  # every trial of a sweep runs with the same settings
        named = ", ".join(f"{k} = {v}" for k, v in sorted(changes.items()))
        intro += (
            f"<p>Skewer model settings changed from the shipped model's: {html.escape(named)}.</p>"
        )
    body = intro + "".join(f"<h2>{html.escape(t)}</h2>{s}" for t, s in sections)
    page = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Bitesim sweep</title>"
        f"<style>{STYLE}</style></head><body><h1>Bitesim primitive validation</h1>"
        f"{body}</body></html>"
    )
    paths.append(atomic_write_text(out / "report.html", page))
    return paths  # fmt: skip
