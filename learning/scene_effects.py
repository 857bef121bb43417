"""What each scene does to the outcome, simulated against real: the scene effects.

The pooled rates hide what a scene does. For a scene other than the baseline (``isolated``),
a cell's effect is its rate there minus its rate in isolation, for the same food and action.
On the real robot (shared/docs/calibration.md) the rim raises TA on firm pieces and lowers VS
and TV on round or long ones, and the lettuce bed helps the leaves. :func:`scene_effects_of`
compares the simulated effects with the real ones, cell by cell: their Spearman and Pearson
correlation and the mean effect on each side.

The real effects are noisy (each is the difference of two cells of 5-15 trials), so even a
perfect simulator would not reach a correlation of 1. Each effect carries a ceiling to read
the simulated correlation against: the Spearman between two samples of the same effects, a
simulator equal to the real rates at the simulated trial counts and the robot run again at
its own (binomial redraws of both cells of every difference, on both sides). It takes the
real rates for the truth, whose spread their own noise widens, so it errs high.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from learning.calibration import (
    POOLED,
    check_resampling,
    require_columns,
    scene_order,
    spearman,
)
from manipulation.errors import BitesimError

BASELINE_SCENE = "isolated"
_KEYS = ["food", "action"]


@dataclass(frozen=True)
class SceneEffect:
    """One scene's effects (its rate minus the baseline's, per food and action), simulated
    against real, over ``n_cells`` cells with both rates on both sides; ``ceiling_*``: the
    Spearman of a sampled simulator equal to the real rates against the robot sampled again
    (median and 95% range over ``resamples`` redraws seeded by ``seed``)."""

    scene: str
    baseline: str
    n_cells: int
    spearman: float
    pearson: float
    real_mean: float
    sim_mean: float
    ceiling_median: float
    ceiling_low: float
    ceiling_high: float
    resamples: int
    seed: int

    def line(self) -> str:
        return (
            f"{self.scene} - {self.baseline}: Spearman {self.spearman:.3f}, Pearson "
            f"{self.pearson:.3f} over {self.n_cells} cells; mean effect real "
            f"{self.real_mean:+.3f}, simulated {self.sim_mean:+.3f}; a simulator equal to the real "
            f"rates against the robot run again, both sampled: {self.ceiling_median:.3f} "
            f"[{self.ceiling_low:.3f}, {self.ceiling_high:.3f}]"
        )


def effect_cells(cells: pd.DataFrame, baseline: str = BASELINE_SCENE) -> pd.DataFrame:
    """Per scene other than ``baseline`` and per (food, action) with real and simulated rates
    in both: scene, food, action, the real and simulated effects (``real_effect``,
    ``sim_effect``), the real rates on both sides and the four trial counts (``*_trials`` in
    the scene, ``*_trials_base`` in the baseline). ``cells``: a comparison's per-scene cells
    (:attr:`learning.calibration.CalibrationResult.cells`)."""
    require_columns(
        cells,
        ["food", "scene", "action", "real_rate", "real_trials", "sim_rate", "sim_trials"],
        "calibration cells",
    )
    have = cells[(cells["scene"] != POOLED) & cells["sim_rate"].notna()]
    base = have[have["scene"] == baseline].set_index(_KEYS)
    if base.empty:
        raise BitesimError(f"no cells of the baseline scene {baseline!r} to take effects from")
    rows = []
    for scene in scene_order(set(have["scene"]) - {baseline}):
        other = have[have["scene"] == scene].set_index(_KEYS)
        both = other.merge(
            base, left_index=True, right_index=True, how="inner", suffixes=("", "_base")
        )
        rows.append(
            pd.DataFrame(
                {
                    "scene": scene,
                    "food": both.index.get_level_values("food"),
                    "action": both.index.get_level_values("action"),
                    "real_effect": (both["real_rate"] - both["real_rate_base"]).to_numpy(float),
                    "sim_effect": (both["sim_rate"] - both["sim_rate_base"]).to_numpy(float),
                    "real_rate": both["real_rate"].to_numpy(float),
                    "real_rate_base": both["real_rate_base"].to_numpy(float),
                    "sim_trials": both["sim_trials"].to_numpy(float),
                    "sim_trials_base": both["sim_trials_base"].to_numpy(float),
                    "real_trials": both["real_trials"].to_numpy(float),
                    "real_trials_base": both["real_trials_base"].to_numpy(float),
                }
            )
        )
    if not rows:
        raise BitesimError(f"no scene besides {baseline!r} to take effects of")
    return pd.concat(rows, ignore_index=True)


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 2 or np.all(x == x[0]) or np.all(y == y[0]):
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


def _redraw(rng, trials: np.ndarray, rates: np.ndarray, resamples: int) -> np.ndarray:
    return rng.binomial(trials.astype(int), rates, size=(resamples, len(rates))) / trials


def _ceiling(g: pd.DataFrame, resamples: int, seed: int) -> tuple[float, float, float]:
    """Spearman of two samples of the same effects: a simulator equal to the real rates at
    the simulated trial counts against the robot run again at its own trial counts."""
    counts = g[["sim_trials", "sim_trials_base", "real_trials", "real_trials_base"]]
    counts = counts.to_numpy(float)
    if np.any(~np.isfinite(counts)) or np.any(counts < 1):
        raise BitesimError("every cell needs trial counts >= 1 on both sides to be redrawn")
    rng = np.random.default_rng(seed)
    p1, p0 = g["real_rate"].to_numpy(float), g["real_rate_base"].to_numpy(float)
    sim = _redraw(rng, counts[:, 0], p1, resamples) - _redraw(rng, counts[:, 1], p0, resamples)
    real = _redraw(rng, counts[:, 2], p1, resamples) - _redraw(rng, counts[:, 3], p0, resamples)
    values = np.array([spearman(a, b) for a, b in zip(sim, real, strict=True)])
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return float("nan"), float("nan"), float("nan")
    low, median, high = np.quantile(values, [0.025, 0.5, 0.975])
    return float(median), float(low), float(high)


def scene_effects_of(
    cells: pd.DataFrame, resamples: int = 1000, seed: int = 0, baseline: str = BASELINE_SCENE
) -> tuple[SceneEffect, ...]:
    """Each scene's effects against ``baseline``, simulated against real
    (:class:`SceneEffect`, in :func:`learning.calibration.scene_order`), from a comparison's
    per-scene ``cells``."""
    return summarize_effects(effect_cells(cells, baseline), resamples, seed, baseline)


def summarize_effects(
    effects: pd.DataFrame, resamples: int = 1000, seed: int = 0, baseline: str = BASELINE_SCENE
) -> tuple[SceneEffect, ...]:
    """:func:`scene_effects_of` from the per-cell effects :func:`effect_cells` made."""
    check_resampling(resamples, seed)
    out = []
    for scene in scene_order(effects["scene"].unique()):
        g = effects[effects["scene"] == scene]
        real, sim = g["real_effect"].to_numpy(float), g["sim_effect"].to_numpy(float)
        median, low, high = _ceiling(g, resamples, seed)
        out.append(
            SceneEffect(
                scene=str(scene),
                baseline=baseline,
                n_cells=len(g),
                spearman=spearman(sim, real),
                pearson=_pearson(sim, real),
                real_mean=float(real.mean()),
                sim_mean=float(sim.mean()),
                ceiling_median=median,
                ceiling_low=low,
                ceiling_high=high,
                resamples=resamples,
                seed=seed,
            )
        )
    return tuple(out)
