"""The dataset report (``bitesim report``): what a simulated trial dataset says.

From a dataset (docs/dataset.md; :func:`manipulation.dataset.load_dataset`):

- the success rate per food x action, per scene and pooled over the scenes, with counts and
  Wilson 95% confidence intervals (:func:`success_table`, long format, the same layout as the
  real-robot reference of :mod:`learning.calibration`);
- the best action per food (highest pooled rate, ties to the first in canonical order:
  :func:`learning.calibration.best_actions`, the rule of ``BanditDataset.best_actions``);
- the D_p / D_v split, computed by :meth:`learning.bandit_data.BanditDataset.split` itself;
- failure-reason counts per food x action (pooled over the scenes);
- the comparison with the real robot (:func:`learning.calibration.compare_to_reference`),
  over the trials the real protocol would have recorded (:func:`calibration_table`), with
  the pooled Spearman's sampling spread, what the real table itself allows
  (:mod:`learning.reference_limits`) and what each scene does against isolation, simulated
  and real (:mod:`learning.scene_effects`).

:func:`write_report` writes CSV and Markdown tables, two heatmaps and a scatter of the scene
effects; :func:`pooled_rates`
is the ``--json`` content, ``{food: {action: rate}}``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from learning import calibration
from learning.calibration import POOLED, best_actions, rate_matrix, scene_order
from learning.fit_leverage import Leverage, leverage_of
from learning.reference_limits import ReferenceLimits, limits_of
from learning.scene_effects import SceneEffect, effect_cells, summarize_effects
from learning.shipped import DATASET_DIR
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS

# The dataset `bitesim report` reads by default: `bitesim dataset --out data/dataset`, run
# at the repository root. Resolved from the package location, not the working directory.
SHIPPED_DATASET = DATASET_DIR  # learning.shipped
Z95 = 1.959963984540054  # the 97.5% standard-normal quantile
REQUIRED_COLUMNS = ("food", "scene", "action", "success", "reason")


def wilson_interval(successes, trials, z: float = Z95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of a binomial proportion (``scipy.stats.binomtest``'s
    ``proportion_ci(method="wilson")``; default 95%, two-sided at quantile ``z``); NaN where
    trials = 0."""
    from scipy import stats

    k = np.atleast_1d(np.asarray(successes, dtype=float))
    n = np.atleast_1d(np.asarray(trials, dtype=float))
    k, n = np.broadcast_arrays(k, n)
    level = 2 * stats.norm.cdf(z) - 1
    low, high = np.full(k.shape, np.nan), np.full(k.shape, np.nan)
    for i in np.ndindex(k.shape):
        if n[i] > 0:
            ci = stats.binomtest(int(k[i]), int(n[i])).proportion_ci(level, method="wilson")
            low[i], high[i] = ci.low, ci.high
    if np.ndim(successes) == 0 and np.ndim(trials) == 0:
        return low[0], high[0]
    return low, high


def check_trials(trials: pd.DataFrame) -> pd.DataFrame:
    """The trial table's columns this report needs, validated."""
    missing = [c for c in REQUIRED_COLUMNS if c not in trials.columns]
    if missing:
        raise BitesimError(f"trial table lacks column(s): {', '.join(missing)}")
    if len(trials) == 0:
        raise BitesimError("the dataset has no trials")
    bad = sorted(set(map(str, trials["action"])) - set(ACTIONS))
    if bad:
        raise BitesimError(f"unknown action(s) in the trial table: {bad}; valid: {ACTIONS}")
    success = trials["success"].to_numpy()
    if success.dtype != bool and not np.all(np.isin(success, (0, 1))):
        raise BitesimError("the success column must be boolean (or 0/1)")
    out = trials[list(REQUIRED_COLUMNS)].copy()
    for c in ("food", "scene", "action", "reason"):
        out[c] = out[c].astype(str)
    out["success"] = out["success"].astype(bool)
    return out


def success_table(trials: pd.DataFrame) -> pd.DataFrame:
    """Long format, one row per (food, scene, action) with trials, then per (food, action)
    with scene ``pooled``: trials, successes, rate, ci_low, ci_high (Wilson 95%)."""
    t = check_trials(trials)
    per_scene = (
        t.groupby(["food", "scene", "action"])["success"]
        .agg(trials="size", successes="sum")
        .reset_index()
    )
    pooled = per_scene.groupby(["food", "action"])[["trials", "successes"]].sum().reset_index()
    pooled.insert(1, "scene", POOLED)
    table = pd.concat([per_scene, pooled], ignore_index=True)
    table["trials"] = table["trials"].astype(int)
    table["successes"] = table["successes"].astype(int)
    table["rate"] = table["successes"] / table["trials"]
    table["ci_low"], table["ci_high"] = wilson_interval(table["successes"], table["trials"])
    order = {s: i for i, s in enumerate(scene_order(table["scene"]))}
    table = table.assign(
        _s=table["scene"].map(order), _a=table["action"].map(ACTIONS.index)
    ).sort_values(["food", "_s", "_a"])
    return table.drop(columns=["_s", "_a"]).reset_index(drop=True)


# Trial outcomes the real data collection did not record, so the comparison with its labels
# leaves them out: a trial its planner could not plan was removed by the collector itself,
# and one in which no tine touched the piece (a system error) was deleted by the
# experimenter (personalrobotics/ada_demos, DataCollector.cpp at 2d7a35a: "(3) delete";
# Gordon et al. 2020, Sec. IV-B: attempts with fewer than 2 tines touching by a system
# error were discarded; docs/calibration_notes.md). A fork the rim or plate stopped before
# it reached the piece (``blocked``) is no system error: that failure was recorded.
UNRECORDED_REASONS = ("planning_failed", "missed")


def recorded_trials(trials: pd.DataFrame) -> pd.DataFrame:
    """The trials the real protocol would have recorded (reason not in UNRECORDED_REASONS)."""
    return trials[~trials["reason"].astype(str).isin(UNRECORDED_REASONS)]


def calibration_table(trials: pd.DataFrame) -> pd.DataFrame:
    """:func:`success_table` of :func:`recorded_trials`: what the comparison with the real
    robot's labels reads."""
    kept = recorded_trials(trials)
    if len(kept) == 0:
        ended = " or ".join(UNRECORDED_REASONS)
        raise BitesimError(f"every trial ended {ended}: nothing to compare with the robot")
    return success_table(kept)


def failure_table(trials: pd.DataFrame) -> pd.DataFrame:
    """Per (food, action), pooled over scenes: trials, failures and one count column per
    failure reason (``manipulation.execute.REASONS`` order, then any other reason found).

    Where the trials carry their skewer ``events`` (the dataset's JSON lists), the column
    ``tore_off_split`` counts the ``tore_off`` trials in which the piece split as a tine
    entered it (a ``split`` event: its edge or the tine row, docs/physics.md), as against
    a tine later cutting its way out across the tissue."""
    from manipulation.execute import REASONS

    t = check_trials(trials)
    if "events" in trials.columns:
        t["split"] = [_has_split(e) for e in trials["events"]]
    fails = t[~t["success"]]
    found = set(fails["reason"])
    reasons = [r for r in REASONS if r != "success"] + sorted(found - set(REASONS))
    base = t.groupby(["food", "action"])["success"].agg(trials="size", successes="sum")
    base["failures"] = base["trials"] - base["successes"]
    counts = pd.DataFrame(0, index=base.index, columns=reasons)
    if len(fails):
        found_counts = fails.groupby(["food", "action", "reason"]).size().unstack("reason")
        counts = found_counts.reindex(index=base.index, columns=reasons).fillna(0)
    table = pd.concat([base.drop(columns="successes"), counts], axis=1)
    if "split" in t.columns:
        torn = t[(t["reason"] == "tore_off") & t["split"]].groupby(["food", "action"]).size()
        table.insert(table.columns.get_loc("tore_off") + 1, "tore_off_split", torn)
        reasons = [*reasons, "tore_off_split"]
        table["tore_off_split"] = table["tore_off_split"].fillna(0)
    table = table.reset_index()
    for c in ["trials", "failures", *reasons]:
        table[c] = table[c].astype(int)
    table["_a"] = table["action"].map(ACTIONS.index)
    return table.sort_values(["food", "_a"]).drop(columns="_a").reset_index(drop=True)


def _has_split(events) -> bool:
    """Whether a trial's skewer events (a JSON list, or a list of dicts) hold a split."""
    if isinstance(events, str):
        events = json.loads(events) if events else []
    if not isinstance(events, list | tuple):
        return False  # no events recorded
    return any(e.get("kind") == "split" for e in events)


@dataclass(frozen=True)
class Split:
    """The D_p / D_v food split of ``BanditDataset.split`` (``error``: why there is none)."""

    pretrain: tuple[str, ...]  # D_p: best pitch TA or TV
    validation: tuple[str, ...]  # D_v: best pitch VS, a tie with VS included
    error: str | None = None
    tied: dict[str, str] = field(default_factory=dict)  # food -> "VS/TV" etc., ties only


def split_foods(trials: pd.DataFrame) -> Split:
    """The D_p / D_v split, computed by learning.bandit_data on this trial table."""
    from learning.bandit_data import from_trials

    t = check_trials(trials)
    try:
        data = from_trials(t, np.zeros((len(t), 1)))  # contexts play no part in the split
        dp, dv = data.split()
    except BitesimError as err:
        return Split((), (), str(err))
    names = data.food_names
    tied = {names[f]: "/".join(ps) for f, ps in enumerate(data.pitches_at_best()) if len(ps) > 1}
    return Split(tuple(names[f] for f in dp), tuple(names[f] for f in dv), tied=tied)


@dataclass(frozen=True)
class Report:
    """Everything ``bitesim report`` shows and writes."""

    source: str
    manifest: dict
    table: pd.DataFrame  # success_table()
    best: pd.DataFrame  # best_actions() of the pooled rates
    split: Split
    failures: pd.DataFrame  # failure_table()
    calibration: calibration.CalibrationResult
    spread: calibration.SpearmanSpread | None  # pooled Spearman's sampling spread, if any
    n_unrecorded: int = 0  # trials left out of the calibration (UNRECORDED_REASONS)
    limits: ReferenceLimits | None = None  # what the real table allows, if computable
    leverage: Leverage | None = None  # the cells the pooled fit hangs on, if computable
    scene_effects: tuple[SceneEffect, ...] = ()  # each scene against isolation, if computable
    scene_effect_cells: pd.DataFrame | None = None  # their per-cell effects (effect_cells)

    @property
    def n_trials(self) -> int:
        return int(self.table.loc[self.table["scene"] == POOLED, "trials"].sum())

    @property
    def n_success(self) -> int:
        return int(self.table.loc[self.table["scene"] == POOLED, "successes"].sum())


# The pooled Spearman's sampling spread in the report: binomial redraws of each simulated
# cell (learning.calibration.spearman_spread), seeded so the report is the same every run.
SPREAD_RESAMPLES = 1000
SPREAD_SEED = 0


def build_report(
    dataset,
    reference: pd.DataFrame | None = None,
    recorded_only: bool = True,
    reference_source: str | None = None,
) -> Report:
    """The report of a :class:`manipulation.dataset.store.Dataset` (or anything with
    ``trials``, ``manifest`` and ``root``) against the real-robot reference (default: the
    shipped one), over the trials the real protocol records (``recorded_only``, the default;
    :func:`calibration_table`) or over every trial. ``reference_source`` names another
    reference (e.g. its file): the comparison then says so and leaves the calibration
    set's targets unchecked."""
    trials = dataset.trials
    table = success_table(trials)
    compared = calibration_table(trials) if recorded_only else table
    result = calibration.compare_to_reference(compared, reference)
    if reference_source is not None:
        result = replace(result, reference_source=reference_source, targets_apply=False)
    effect_table, effects = _scene_effects(result)
    return Report(
        source=str(getattr(dataset, "root", "")),
        manifest=dict(getattr(dataset, "manifest", {}) or {}),
        table=table,
        best=best_actions(rate_matrix(table)),
        split=split_foods(trials),
        failures=failure_table(trials),
        calibration=result,
        spread=_spread(result),
        limits=_limits(result),
        leverage=_leverage(result),
        scene_effects=effects,
        scene_effect_cells=effect_table,
        n_unrecorded=len(trials) - len(recorded_trials(trials)) if recorded_only else 0,
    )


def _calibration_lines(report: Report) -> list[str]:
    """The comparison's summary lines, then the pooled Spearman's spread, what the real
    table allows and the cells the fit hangs on, where there are."""
    spread = ["  " + report.spread.line()] if report.spread else []
    with_target = report.calibration.targets_apply
    limits = ["  " + line for line in report.limits.lines(with_target)] if report.limits else []
    leverage = ["  " + line for line in report.leverage.lines()] if report.leverage else []
    effects = []
    if report.scene_effects:
        effects = [
            "  scene effects (a scene's rate minus isolation's, per food and action; "
            "learning.scene_effects):",
            *("    " + e.line() for e in report.scene_effects),
        ]
    return [*report.calibration.summary_lines(), *spread, *limits, *leverage, *effects]


def _unrecorded_line(report: Report) -> str:
    if report.n_unrecorded == 0:
        return "every trial compared with the real robot"
    return (
        f"{report.n_unrecorded} of {report.n_trials} trials left out of the comparison: they "
        f"ended {' or '.join(UNRECORDED_REASONS)}, which the real data collection did not "
        "record"
    )


def _limits(result: calibration.CalibrationResult) -> ReferenceLimits | None:
    """What the real table allows over the pooled cells compared (seeded like the spread),
    or None where the comparison read fewer than two of them."""
    try:
        return limits_of(result.compared_pooled_cells, SPREAD_RESAMPLES, SPREAD_SEED)
    except BitesimError:
        return None


def _leverage(result: calibration.CalibrationResult) -> Leverage | None:
    """The compared pooled cells' leverage, or None where there is no pooled Spearman."""
    try:
        return leverage_of(result.compared_pooled_cells)
    except BitesimError:
        return None


def _scene_effects(result: calibration.CalibrationResult):
    """(per-cell effects, each scene's summary) against isolation, seeded like the spread;
    (None, ()) where the comparison has no isolated cells or no other scene."""
    try:
        table = effect_cells(result.cells)
        return table, summarize_effects(table, SPREAD_RESAMPLES, SPREAD_SEED)
    except BitesimError:  # also a reference without trial counts: no ceiling to redraw
        return None, ()


def _effect_table(report: Report) -> pd.DataFrame | None:
    """The per-cell scene effects, simulated and real, or None where there are none."""
    cells = report.scene_effect_cells
    return (
        None if cells is None else cells[["scene", "food", "action", "sim_effect", "real_effect"]]
    )


def _spread(result: calibration.CalibrationResult) -> calibration.SpearmanSpread | None:
    """The pooled Spearman's spread, or None where it has no meaning (fewer than two
    pooled cells, or rates that never vary: a partial grid)."""
    try:
        return result.pooled_spearman_spread(SPREAD_RESAMPLES, SPREAD_SEED)
    except BitesimError:
        return None


def pooled_rates(report: Report) -> dict[str, dict[str, float]]:
    """``{food: {action: pooled rate}}``, actions in canonical order, only those tried."""
    matrix = rate_matrix(report.table)
    return {
        food: {a: float(row[a]) for a in ACTIONS if pd.notna(row[a])}
        for food, row in matrix.iterrows()
    }


# --------------------------------------------------------------------- text
def _counts_matrix(table: pd.DataFrame, scene: str, column: str) -> pd.DataFrame:
    rows = table[table["scene"] == scene]
    m = rows.pivot(index="food", columns="action", values=column)
    return m.reindex(columns=list(ACTIONS)).sort_index()


def _cell(rate, k, n, ci=None) -> str:
    if pd.isna(rate):
        return "–"
    text = f"{rate:.2f} ({int(k)}/{int(n)})"
    return text if ci is None else f"{text} [{ci[0]:.2f}, {ci[1]:.2f}]"


def _rate_cells(table: pd.DataFrame, scene: str, with_ci: bool) -> pd.DataFrame:
    rate, k, n = (_counts_matrix(table, scene, c) for c in ("rate", "successes", "trials"))
    lo, hi = (_counts_matrix(table, scene, c) for c in ("ci_low", "ci_high"))
    return pd.DataFrame(
        [
            [
                _cell(
                    rate.at[f, a],
                    k.at[f, a],
                    n.at[f, a],
                    (lo.at[f, a], hi.at[f, a]) if with_ci else None,
                )
                for a in ACTIONS
            ]
            for f in rate.index
        ],
        index=rate.index,
        columns=list(ACTIONS),
    )


def _markdown(frame: pd.DataFrame, index_name: str | None = None) -> list[str]:
    cols = ([index_name] if index_name else []) + [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for idx, row in frame.iterrows():
        cells = ([str(idx)] if index_name else []) + [str(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _plain(frame: pd.DataFrame, index_name: str) -> list[str]:
    cols = [index_name] + list(frame.columns)
    rows = [[str(i)] + [str(v) for v in r] for i, r in frame.iterrows()]
    widths = [max(len(r[j]) for r in [cols, *rows]) for j in range(len(cols))]
    fmt = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()  # noqa: E731
    return [fmt(cols)] + [fmt(r) for r in rows]


def _header(report: Report) -> str:
    m = report.manifest
    scenes = [s for s in scene_order(report.table["scene"]) if s != POOLED]
    foods = report.table["food"].nunique()
    actions = report.table["action"].nunique()
    extra = []
    if "master_seed" in m:
        extra.append(f"master seed {m['master_seed']}")
    if "code_version" in m:
        extra.append(f"code {m['code_version']}")
    if m.get("skewer"):  # the skewer settings it changed from the shipped model's
        changed = ", ".join(f"{k} {v}" for k, v in sorted(m["skewer"].items()))
        extra.append(f"skewer settings changed: {changed}")
    if m.get("primitives_sha256"):  # another primitives file than the shipped one
        extra.append(f"primitives file sha256 {m['primitives_sha256'][:12]}")
    tail = f"; {', '.join(extra)}" if extra else ""
    return (
        f"dataset {report.source}: {report.n_trials} trials ({report.n_success} successes), "
        f"{foods} foods, {len(scenes)} scenes ({', '.join(scenes)}), {actions} actions{tail}"
    )


def _best_lines(report: Report) -> list[str]:
    return [
        f"  {r.food:14s} {r.best_action:6s} {r.best_pitch}  {r.rate:.2f}"
        + (f"  (tie across {r.tied}; first in canonical order)" if r.tied else "")
        for r in report.best.itertuples()
    ]


def _split_lines(report: Report) -> list[str]:
    s = report.split
    if s.error:
        return [f"  no D_p/D_v split: {s.error}"]

    def names(foods) -> str:
        return ", ".join(f + (f" ({s.tied[f]})" if f in s.tied else "") for f in foods)

    return [
        f"  D_p (best pitch TA or TV, pretraining): {names(s.pretrain) or '(none)'}",
        f"  D_v (best pitch VS, a tie with VS included, validation): {names(s.validation)}",
        "  (in brackets: the pitches that tie for a food's best rate)",
    ]


def summary_text(report: Report) -> str:
    """What ``bitesim report`` prints."""
    lines = [_header(report), "", "pooled success rate per food x action (successes/trials):"]
    lines += ["  " + line for line in _plain(_rate_cells(report.table, POOLED, False), "food")]
    lines += ["", "best action per food (pooled rate):", *_best_lines(report)]
    lines += ["", "split:", *_split_lines(report), ""]
    lines += [*_calibration_lines(report), "  " + _unrecorded_line(report)]
    return "\n".join(lines)


def markdown_text(report: Report) -> str:
    """The full report as Markdown."""
    scenes = scene_order(report.table["scene"])
    lines = ["# Dataset report", "", _header(report), ""]
    lines += [
        "Cells: rate (successes/trials) [Wilson 95% interval]; – no trials.",
        "",
        "## Success rate pooled over scenes",
        "",
        *_markdown(_rate_cells(report.table, POOLED, True), "food"),
    ]
    for scene in (s for s in scenes if s != POOLED):
        lines += ["", f"## Success rate, scene {scene}", ""]
        lines += _markdown(_rate_cells(report.table, scene, True), "food")
    best = report.best.set_index("food")
    lines += ["", "## Best action per food", "", "Highest pooled rate; ties go to the first"]
    lines += ["action in canonical order (VS-0 .. TA-90); `tied` lists tied pitches.", ""]
    lines += _markdown(best.assign(rate=best["rate"].map("{:.3f}".format)), "food")
    lines += ["", "## D_p / D_v split", "", *[s.strip() for s in _split_lines(report)]]
    fails = report.failures.set_index(["food", "action"])
    lines += ["", "## Failure reasons (pooled over scenes)", ""]
    if "tore_off_split" in fails.columns:
        lines += ["`tore_off_split`: of the `tore_off` trials, those in which the piece split"]
        lines += ["as a tine entered it (at its edge or along the tine row).", ""]
    lines += _markdown(fails.set_index(fails.index.map(" ".join)), "food action")
    cal = report.calibration
    lines += ["", "## Calibration against the real robot", "", "```", *_calibration_lines(report)]
    lines += ["```", "", _unrecorded_line(report)]
    pooled = cal.cells[cal.cells["scene"] == POOLED]
    side = pooled.assign(
        cell=[
            f"{s:.2f} / {r:.2f}" if pd.notna(s) else f"– / {r:.2f}"
            for s, r in zip(pooled["sim_rate"], pooled["real_rate"], strict=True)
        ]
    ).pivot(index="food", columns="action", values="cell")
    side = side.reindex(columns=list(ACTIONS)).fillna("–")
    lines += ["", "Pooled rates, simulated / real:", "", *_markdown(side, "food")]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------- plots
def _heatmap(ax, matrix: pd.DataFrame, title: str):
    import matplotlib

    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="#dddddd")
    values = matrix.to_numpy(dtype=float)
    image = ax.imshow(np.ma.masked_invalid(values), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        text, colour = ("–", "black") if np.isnan(v) else (f"{v:.2f}", "white" if v < 0.6 else "k")
        ax.text(j, i, text, ha="center", va="center", fontsize=8, color=colour)
    ax.set_xticks(range(matrix.shape[1]), list(matrix.columns))
    ax.set_yticks(range(matrix.shape[0]), list(matrix.index))
    ax.set_title(title)
    return image


def plot_heatmap(report: Report, path: Path) -> Path:
    """Foods x actions, pooled simulated success rates, annotated."""
    from matplotlib.figure import Figure

    matrix = rate_matrix(report.table)
    fig = Figure(figsize=(7, 0.35 * len(matrix) + 1.8), layout="tight")
    ax = fig.subplots()
    image = _heatmap(ax, matrix, f"Simulated success rate, pooled ({report.n_trials} trials)")
    fig.colorbar(image, ax=ax, label="success rate")
    fig.savefig(path, dpi=120)
    return path


def plot_calibration(report: Report, path: Path) -> Path | None:
    """Side by side: simulated vs real pooled rates of the calibration foods (None if the
    dataset has none of them)."""
    from matplotlib.figure import Figure

    cells = report.calibration.cells
    real = rate_matrix(cells.rename(columns={"real_rate": "rate", "real_trials": "trials"}))
    sim = rate_matrix(report.table)
    foods = [f for f in real.index if f in sim.index]
    if not foods:
        return None
    fig = Figure(figsize=(12, 0.35 * len(foods) + 1.8), layout="tight")
    axes = fig.subplots(1, 2, sharey=True)
    _heatmap(axes[0], sim.loc[foods], "Simulated (pooled)")
    image = _heatmap(axes[1], real.loc[foods], "Real robot (Feng et al. 2019)")
    fig.colorbar(image, ax=axes[1], label="success rate")
    fig.savefig(path, dpi=120)
    return path


def plot_scene_effects(report: Report, path: Path) -> Path | None:
    """Per scene, each cell's simulated effect (its rate there minus in isolation) against
    the real one, with the correlations (None if there are no effects)."""
    from matplotlib.figure import Figure

    table = _effect_table(report)
    if table is None:
        return None
    effects = {e.scene: e for e in report.scene_effects}
    scenes = [s for s in scene_order(table["scene"].unique()) if s in effects]
    fig = Figure(figsize=(5.2 * len(scenes), 5.0), layout="tight")
    axes = np.atleast_1d(fig.subplots(1, len(scenes), sharey=True))
    for ax, scene in zip(axes, scenes, strict=True):
        g, e = table[table["scene"] == scene], effects[scene]
        ax.axhline(0, color="0.8", lw=0.8)
        ax.axvline(0, color="0.8", lw=0.8)
        ax.plot([-1, 1], [-1, 1], color="0.6", lw=0.8, ls="--")
        ax.scatter(g["real_effect"], g["sim_effect"], s=18, alpha=0.7)
        ax.set(xlim=(-1.05, 1.05), ylim=(-1.05, 1.05), aspect="equal")
        ax.set_xlabel(f"real: rate {scene} - rate {e.baseline}")
        ax.set_title(
            f"{scene}: Spearman {e.spearman:.2f} (ceiling {e.ceiling_median:.2f})", fontsize=10
        )
    axes[0].set_ylabel("simulated: the same difference")
    fig.savefig(path, dpi=120)
    return path


# --------------------------------------------------------------------- files
def _csv(frame: pd.DataFrame, path: Path) -> Path:
    frame.to_csv(path, index=False)
    return path


def _csv_or_none(frame: pd.DataFrame | None, path: Path) -> Path | None:
    return None if frame is None else _csv(frame, path)


def _text(text: str, path: Path) -> Path:
    path.write_text(text)
    return path


def write_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write the report into ``out_dir``; returns the files written."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BitesimError(f"--out {out}: exists and is not a directory")
    files = {
        "success_rates.csv": lambda p: _csv(report.table, p),
        "best_actions.csv": lambda p: _csv(report.best, p),
        "failures.csv": lambda p: _csv(report.failures, p),
        "calibration_cells.csv": lambda p: _csv(report.calibration.cells, p),
        "scene_effects.csv": lambda p: _csv_or_none(_effect_table(report), p),
        "pooled_rates.json": lambda p: write_json(report, p),
        "report.md": lambda p: _text(markdown_text(report), p),
        "success_heatmap.png": lambda p: plot_heatmap(report, p),
        "calibration_heatmap.png": lambda p: plot_calibration(report, p),
        "scene_effects.png": lambda p: plot_scene_effects(report, p),
    }
    written = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, write in files.items():
            path = out / name
            if write(path) is None:  # nothing to plot: leave no stale file of an earlier run
                path.unlink(missing_ok=True)
            else:
                written.append(path)
    except OSError as err:
        raise BitesimError(f"{out}: cannot write the report ({err})") from err
    return written


def write_json(report: Report, path: str | Path) -> Path:
    """The pooled table as ``{food: {action: rate}}`` (JSON)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(pooled_rates(report), indent=2) + "\n")
    except OSError as err:
        raise BitesimError(f"{path}: cannot write ({err.strerror})") from err
    return path
