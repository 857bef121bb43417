"""Calibration of the simulator against the real robot (shared/docs/calibration.md).

The reference is ``models/reference/real_robot_success.csv`` (the public SPANet trials of
Feng et al. 2019, labels published in the public bandit code of Gordon et al. 2020; see
``models/reference/README.md``): success rates of 10 calibration foods per scene and pooled
over the three scenes. Both it and a simulated success table are in the same long format,
one row per cell: ``food, scene, action, rate, trials`` with ``scene`` one of the dataset's
scenes or ``pooled``.

:func:`compare_to_reference` measures, over the cells with real data:

- Spearman rank correlation and mean absolute error between simulated and real rates, over
  the per-scene cells (food, scene, action) and over the pooled cells (food, action);
- per calibration food, whether the simulated best pitch equals the real one (a tie for
  the simulated maximum that includes the real pitch is a tie, not an agreement);
- how many pooled cells are saturated (simulated rate >= 0.97: a cell the bandit cannot
  learn anything from);
- the targets (module constants below: the fidelity round's, issue #17, and issue #5's
  "every pitch is best somewhere"), each passed or failed.

**Best action and best pitch.** The best action of a food is the action with the highest
pooled rate; on a tie, the first one in the canonical order VS-0, VS-90, TV-0, TV-90, TA-0,
TA-90 (the rule of :meth:`learning.bandit_data.BanditDataset.best_actions`, so the report's
best actions and the D_p/D_v split agree with it). The best pitch is that action's pitch.
Pitches that share the maximum are reported as ``tied``; a calibration food whose real
pitch is among the tied ones counts as a tie, never as an agreement. For the per-food
agreement, the simulated best is taken over the actions the real
robot tried on that food (banana, lettuce and spinach: roll 0 only), so both sides choose
from the same actions; the "every pitch is best somewhere" target uses every simulated
food and every action it has trials of, like the split.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from learning.bandit_data import ACTION_PITCH, ORIGINAL_SCENES, PITCHES
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS

POOLED = "pooled"
REFERENCE_SOURCE = "Feng et al. 2019 SPANet trials, labels from Gordon et al. 2020's bandit code"


def _reference_csv() -> Path:
    import models

    return Path(models.__file__).resolve().parent / "reference" / "real_robot_success.csv"


REFERENCE_CSV = _reference_csv()

# Targets of the fidelity round (issue #17) and issue #5's pitch target.
TARGET_POOLED_SPEARMAN = 0.80  # Spearman of pooled (food, action) rates, simulated vs real
TARGET_POOLED_MAE = 0.15  # mean absolute error of the pooled rates
TARGET_BEST_PITCH_AGREEMENT = 8  # calibration foods (of 10) whose best pitch agrees, no tie
SATURATED_RATE = 0.97  # a pooled cell at or above this rate is saturated
TARGET_MAX_SATURATED = 3  # pooled calibration cells (of 51) at or above SATURATED_RATE
TARGET_PITCHES_BEST = PITCHES  # each is the best pitch of at least one simulated food

_COLUMNS = ("food", "scene", "action", "rate", "trials")


def scene_order(scenes) -> list[str]:
    """The original dataset's scene order (isolated, wall, lettuce), then any other scene
    alphabetically, then ``pooled``."""
    scenes = set(scenes)
    known = [s for s in ORIGINAL_SCENES if s in scenes]
    rest = sorted(s for s in scenes - set(ORIGINAL_SCENES) if s != POOLED)
    return known + rest + ([POOLED] if POOLED in scenes else [])


# --------------------------------------------------------------------- reference
def load_reference(path: str | Path | None = None) -> pd.DataFrame:
    """The real-robot success table (long format, columns food, scene, action, rate,
    trials), validated. ``path`` defaults to the shipped ``REFERENCE_CSV``."""
    path = Path(path) if path is not None else REFERENCE_CSV
    if not path.is_file():
        raise BitesimError(f"{path}: reference success table missing")
    try:
        table = pd.read_csv(path, dtype={"food": str, "scene": str, "action": str})
    except (OSError, ValueError) as err:
        raise BitesimError(f"{path}: unreadable reference table ({err})") from err
    return check_rate_table(table, str(path))


def check_rate_table(table: pd.DataFrame, what: str = "success table") -> pd.DataFrame:
    """Validate a long-format rate table; returns it with ``rate``/``trials`` as floats."""
    missing = [c for c in _COLUMNS if c not in table.columns]
    if missing:
        raise BitesimError(f"{what}: missing column(s) {', '.join(missing)}")
    bad = sorted(set(table["action"]) - set(ACTIONS))
    if bad:
        raise BitesimError(f"{what}: unknown action(s) {bad}; valid: {', '.join(ACTIONS)}")
    table = table.copy()
    for col in ("rate", "trials"):
        table[col] = pd.to_numeric(table[col], errors="coerce").astype(float)
    rate = table["rate"].to_numpy()
    if np.any(~np.isfinite(rate)) or np.any((rate < 0) | (rate > 1)):
        raise BitesimError(f"{what}: every rate must be a number in [0, 1]")
    trials = table["trials"].to_numpy()
    given = np.isfinite(trials)
    if np.any(trials[given] < 1) or np.any(trials[given] != np.round(trials[given])):
        raise BitesimError(f"{what}: trials must be positive integers (or empty)")
    if table.duplicated(["food", "scene", "action"]).any():
        raise BitesimError(f"{what}: duplicate (food, scene, action) rows")
    return table.reset_index(drop=True)


# --------------------------------------------------------------------- statistics
def spearman(x, y) -> float:
    """Spearman rank correlation (``scipy.stats.spearmanr``: average ranks for ties); NaN
    for fewer than 2 pairs or when either side is constant."""
    from scipy import stats

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"spearman needs two 1-d arrays of equal length, got {x.shape}, {y.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("spearman: values must be finite")
    if x.size < 2 or np.all(x == x[0]) or np.all(y == y[0]):
        return float("nan")
    return float(stats.spearmanr(x, y).statistic)


# --------------------------------------------------------------------- best actions
def rate_matrix(table: pd.DataFrame, scene: str = POOLED) -> pd.DataFrame:
    """Rates of one scene (default pooled) as foods (sorted) x ACTIONS; NaN: no trials."""
    rows = table[(table["scene"] == scene) & ~(table["trials"] == 0)]
    matrix = rows.pivot(index="food", columns="action", values="rate")
    return matrix.reindex(columns=list(ACTIONS)).sort_index().astype(float)


def best_actions(matrix: pd.DataFrame, actions=None) -> pd.DataFrame:
    """Per food (row of a foods x ACTIONS rate matrix): ``best_action`` (highest rate; ties
    to the first in canonical order), ``best_pitch``, ``rate`` and ``tied`` (the pitches
    sharing the maximum, "/"-joined, empty when one pitch holds it). ``actions`` limits the
    choice per food: a dict food -> allowed actions. Foods without any rate are left out."""
    out = []
    for food, row in matrix.iterrows():
        values = row.reindex(list(ACTIONS)).to_numpy(dtype=float)
        if actions is not None:
            allowed = set(actions.get(food, ()))
            values = np.where([a in allowed for a in ACTIONS], values, np.nan)
        if np.all(np.isnan(values)):
            continue
        best = int(np.nanargmax(values))  # the first maximum: lowest canonical index
        at_max = np.flatnonzero(values == values[best])
        pitches = [PITCHES[p] for p in dict.fromkeys(ACTION_PITCH[at_max])]
        out.append(
            {
                "food": food,
                "best_action": ACTIONS[best],
                "best_pitch": PITCHES[ACTION_PITCH[best]],
                "rate": float(values[best]),
                "tied": "/".join(pitches) if len(pitches) > 1 else "",
            }
        )
    return pd.DataFrame(out, columns=["food", "best_action", "best_pitch", "rate", "tied"])


# --------------------------------------------------------------------- comparison
@dataclass(frozen=True)
class FitStats:
    """Agreement of simulated with real rates over a set of cells."""

    n_cells: int  # cells with real data and simulated trials
    n_missing: int  # cells with real data but no simulated trials (left out)
    spearman: float
    mae: float


@dataclass(frozen=True)
class PitchAgreement:
    """Best pitch of one calibration food, real vs simulated (None: no simulated trials)."""

    food: str
    real_action: str
    real_pitch: str
    sim_action: str | None
    sim_pitch: str | None
    sim_tied: str  # pitches sharing the simulated maximum, "/"-joined; "" if none

    @property
    def outcome(self) -> str:
        """``agree`` (the simulated best pitch alone is the real one), ``tie`` (the real
        pitch shares the simulated maximum with another) or ``differ``."""
        if self.sim_tied and self.real_pitch in self.sim_tied.split("/"):
            return "tie"
        return "agree" if self.sim_pitch == self.real_pitch else "differ"

    @property
    def agree(self) -> bool:
        return self.outcome == "agree"


@dataclass(frozen=True)
class TargetCheck:
    """One calibration target: what it requires, the measured value and the verdict."""

    name: str
    requirement: str
    value: float
    threshold: float
    passed: bool
    detail: str = ""

    def line(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        detail = f" ({self.detail})" if self.detail else ""
        return f"[{verdict}] {self.requirement}: {self.value:g}{detail}"


@dataclass(frozen=True)
class CalibrationResult:
    """The simulated dataset against the real robot."""

    cells: pd.DataFrame  # food, scene, action, real_rate, real_trials, sim_rate, sim_trials
    per_scene: FitStats
    pooled: FitStats
    best_pitch: tuple[PitchAgreement, ...]  # one per calibration food
    pitch_foods: dict[str, tuple[str, ...]]  # pitch -> simulated foods whose best pitch it is
    targets: tuple[TargetCheck, ...]
    # Where the real rates came from; the targets are the calibration set's and are printed
    # only against the shipped reference (``targets_apply``).
    reference_source: str = REFERENCE_SOURCE
    targets_apply: bool = True

    @property
    def passed(self) -> bool:
        return all(t.passed for t in self.targets)

    @property
    def n_agree(self) -> int:
        return sum(p.agree for p in self.best_pitch)

    @property
    def n_tied(self) -> int:
        """Calibration foods whose real pitch ties for the simulated maximum."""
        return sum(p.outcome == "tie" for p in self.best_pitch)

    @property
    def compared_pooled_cells(self) -> pd.DataFrame:
        """Pooled cells with real data and simulated trials (those the pooled fit reads)."""
        return self.cells[(self.cells["scene"] == POOLED) & self.cells["sim_rate"].notna()]

    @property
    def saturated_cells(self) -> pd.DataFrame:
        """Pooled cells with real data whose simulated rate is >= SATURATED_RATE."""
        pooled = self.compared_pooled_cells
        return pooled[pooled["sim_rate"] >= SATURATED_RATE]

    def pooled_spearman_spread(self, resamples: int = 1000, seed: int = 0) -> SpearmanSpread:
        """The pooled Spearman's sampling spread: each simulated pooled cell redrawn as
        Binomial(its trials, its rate) / its trials ``resamples`` times (a parametric
        bootstrap of its trials; the real rates held fixed), seeded by ``seed``."""
        return spearman_spread(self.compared_pooled_cells, resamples, seed)

    def summary_lines(self) -> list[str]:
        n_foods = len(self.best_pitch)
        source = self.reference_source
        lines = [f"calibration against the real robot ({source}; {n_foods} foods):"]
        for label, s in (("per-scene cells", self.per_scene), ("pooled cells", self.pooled)):
            lines.append(
                f"  {label + ':':17s}Spearman {s.spearman:.3f}, MAE {s.mae:.3f} over "
                f"{s.n_cells} cells ({s.n_missing} with real data but no simulated trials)"
            )
        ties = f", {self.n_tied} tied (not counted)" if self.n_tied else ""
        lines.append(f"  best pitch, real vs simulated ({self.n_agree}/{n_foods} agree{ties}):")
        for p in self.best_pitch:
            sim = f"{p.sim_pitch} ({p.sim_action})" if p.sim_action else "no trials"
            tie = f", tied {p.sim_tied}" if p.sim_tied else ""
            mark = {"agree": "agree", "tie": "TIE", "differ": "DIFFER"}[p.outcome]
            lines.append(
                f"    {p.food:14s} real {p.real_pitch} ({p.real_action}), sim {sim}{tie}: {mark}"
            )
        if self.targets_apply:
            lines.extend("  " + t.line() for t in self.targets)
        else:
            lines.append(
                "  targets: not checked (they are the calibration set's, against the shipped "
                "reference models/reference/real_robot_success.csv)"
            )
        return lines


@dataclass(frozen=True)
class SpearmanSpread:
    """How much a Spearman of simulated against real rates moves with the simulated
    cells' sampling: the standard deviation and the 2.5-97.5% quantiles over resamples."""

    sd: float
    low: float
    high: float
    resamples: int
    seed: int

    def line(self) -> str:
        return (
            f"pooled Spearman's sampling spread: sd {self.sd:.3f}, 95% [{self.low:.3f}, "
            f"{self.high:.3f}] ({self.resamples} binomial redraws of each simulated cell, "
            f"seed {self.seed})"
        )


def require_columns(frame: pd.DataFrame, needed, what: str) -> None:
    """Raise a BitesimError naming the missing ones unless ``frame`` has every column of
    ``needed`` (``what`` names the computation that needs them)."""
    missing = set(needed) - set(frame.columns)
    if missing:
        raise BitesimError(f"{what} needs the columns {sorted(missing)}")


def check_resampling(resamples, seed) -> None:
    """Raise a BitesimError naming the bad one unless ``resamples`` is an integer >= 2 and
    ``seed`` a non-negative integer (the arguments of every binomial-redraw statistic)."""
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 2:
        raise BitesimError(f"resamples must be an integer >= 2, got {resamples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise BitesimError(f"seed must be a non-negative integer, got {seed!r}")


def spearman_spread(cells: pd.DataFrame, resamples: int = 1000, seed: int = 0) -> SpearmanSpread:
    """:class:`SpearmanSpread` of ``cells`` (columns sim_rate, sim_trials, real_rate), each
    simulated rate redrawn from Binomial(sim_trials, sim_rate) / sim_trials; a redraw with
    every rate equal (no Spearman) is left out."""
    check_resampling(resamples, seed)
    n = cells["sim_trials"].to_numpy(dtype=float)
    p = cells["sim_rate"].to_numpy(dtype=float)
    real = cells["real_rate"].to_numpy(dtype=float)
    if len(n) < 2 or np.any(~np.isfinite(n)) or np.any(n < 1):
        raise BitesimError("a Spearman spread needs >= 2 cells, each with its trial count")
    draws = np.random.default_rng(seed).binomial(n.astype(int), p, size=(resamples, len(n))) / n
    values = np.array([spearman(d, real) for d in draws])
    values = values[np.isfinite(values)]
    if len(values) < 2:
        raise BitesimError("the redrawn rates never vary: no Spearman spread")
    low, high = np.quantile(values, [0.025, 0.975])
    return SpearmanSpread(float(np.std(values, ddof=1)), float(low), float(high), resamples, seed)


def _fit(cells: pd.DataFrame) -> FitStats:
    have = cells["sim_rate"].notna()
    real, sim = cells.loc[have, "real_rate"], cells.loc[have, "sim_rate"]
    return FitStats(
        n_cells=int(have.sum()),
        n_missing=int((~have).sum()),
        spearman=spearman(sim, real) if have.sum() else float("nan"),
        mae=float(np.mean(np.abs(sim - real))) if have.sum() else float("nan"),
    )


def compare_to_reference(sim: pd.DataFrame, reference: pd.DataFrame | None = None):
    """Compare a simulated long-format success table (with per-scene and ``pooled`` rows,
    e.g. :func:`learning.report.success_table`) to the real-robot reference (default: the
    shipped one). Returns a :class:`CalibrationResult`."""
    sim = check_rate_table(sim, "simulated success table")
    if not (sim["scene"] == POOLED).any():
        raise BitesimError(f"simulated success table has no {POOLED!r} rows")
    ref = load_reference() if reference is None else check_rate_table(reference, "reference")
    sim = sim[sim["trials"] > 0]
    cells = ref.rename(columns={"rate": "real_rate", "trials": "real_trials"}).merge(
        sim[list(_COLUMNS)].rename(columns={"rate": "sim_rate", "trials": "sim_trials"}),
        on=["food", "scene", "action"],
        how="left",
    )
    for col in ("real_trials", "sim_trials"):
        cells[col] = cells[col].astype("Int64")
    pooled_cells = cells["scene"] == POOLED
    per_scene, pooled = _fit(cells[~pooled_cells]), _fit(cells[pooled_cells])

    real_matrix, sim_matrix = rate_matrix(ref), rate_matrix(sim)
    tried = {f: [a for a in ACTIONS if pd.notna(r[a])] for f, r in real_matrix.iterrows()}
    real_best = best_actions(real_matrix).set_index("food")
    sim_best = best_actions(sim_matrix, actions=tried).set_index("food")
    agreement = []
    for food, r in real_best.iterrows():
        s = sim_best.loc[food] if food in sim_best.index else None
        agreement.append(
            PitchAgreement(
                food=food,
                real_action=r["best_action"],
                real_pitch=r["best_pitch"],
                sim_action=None if s is None else s["best_action"],
                sim_pitch=None if s is None else s["best_pitch"],
                sim_tied="" if s is None else s["tied"],
            )
        )
    all_best = best_actions(sim_matrix)
    pitch_foods = {
        p: tuple(all_best.loc[all_best["best_pitch"] == p, "food"]) for p in TARGET_PITCHES_BEST
    }
    n_agree = sum(a.agree for a in agreement)
    have_pooled = cells[pooled_cells & cells["sim_rate"].notna()]
    saturated = have_pooled[have_pooled["sim_rate"] >= SATURATED_RATE]
    represented = [p for p in TARGET_PITCHES_BEST if pitch_foods[p]]
    spear = pooled.spearman
    targets = (
        TargetCheck(
            name="pooled_spearman",
            requirement=f"pooled Spearman >= {TARGET_POOLED_SPEARMAN:g}",
            value=round(spear, 3),
            threshold=TARGET_POOLED_SPEARMAN,
            passed=bool(np.isfinite(spear) and spear >= TARGET_POOLED_SPEARMAN),
            detail=f"{pooled.n_cells} cells",
        ),
        TargetCheck(
            name="pooled_mae",
            requirement=f"pooled MAE <= {TARGET_POOLED_MAE:g}",
            value=round(pooled.mae, 3),
            threshold=TARGET_POOLED_MAE,
            passed=bool(np.isfinite(pooled.mae) and pooled.mae <= TARGET_POOLED_MAE),
        ),
        TargetCheck(
            name="saturated_cells",
            requirement=(
                f"at most {TARGET_MAX_SATURATED} pooled cells with a simulated rate "
                f">= {SATURATED_RATE:g}"
            ),
            value=len(saturated),
            threshold=TARGET_MAX_SATURATED,
            passed=len(saturated) <= TARGET_MAX_SATURATED,
            detail=", ".join(f"{r.food} {r.action}" for r in saturated.itertuples()),
        ),
        TargetCheck(
            name="best_pitch_agreement",
            requirement=(
                f"best pitch agrees for >= {TARGET_BEST_PITCH_AGREEMENT} of "
                f"{len(agreement)} calibration foods, a tie not counted"
            ),
            value=n_agree,
            threshold=TARGET_BEST_PITCH_AGREEMENT,
            passed=n_agree >= TARGET_BEST_PITCH_AGREEMENT,
        ),
        TargetCheck(
            name="pitches_best",
            requirement=f"{', '.join(TARGET_PITCHES_BEST)} each the best pitch of >= 1 food",
            value=len(represented),
            threshold=len(TARGET_PITCHES_BEST),
            passed=len(represented) == len(TARGET_PITCHES_BEST),
            detail=", ".join(f"{p} {len(pitch_foods[p])}" for p in TARGET_PITCHES_BEST)
            + f" of {len(all_best)} simulated foods",
        ),
    )
    return CalibrationResult(
        cells=cells,
        per_scene=per_scene,
        pooled=pooled,
        best_pitch=tuple(agreement),
        pitch_foods=pitch_foods,
        targets=targets,
    )
