"""How far a paired re-simulation's projection of the calibration can be trusted.

``bench/resimulate_shipped.py`` re-runs the first k trials of each cell with changed code, on
the stored seeds, and projects each pooled cell's rate as its stored rate plus the mean label
change of its re-simulated trials. At k < 10 a handful of trials carries each cell's change,
and the projected pooled Spearman moves with which trials they were: on 2026-12-24 the same
probe projected 0.771 at k = 3 and 0.728 at k = 10 (docs/benchmarks.md).

What a probe predicts is the regeneration: the same seeds, every trial re-simulated. Every
stored label is known, so only the trials not re-simulated are uncertain, and each can only
flip: a stored success down, a stored failure up. This module draws them. A cell's chance of
flipping a success down (a failure up) is Beta-distributed on its re-simulated trials' flips,
with a prior of ``prior_trials`` pseudo-trials at the share of flips over every cell (a cell
that changed nothing in 6 trials may still change one in 30), and each trial not re-simulated
flips with a chance drawn from it. A cell the run did not select (an action or a food left
out) keeps its stored rate. Only the trials the real protocol records count
(:func:`learning.report.recorded_trials`), in either run. The interval is of the regenerated
table's pooled Spearman and MAE; at k = 10 nothing is left to draw and it closes on the
regeneration itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from learning.calibration import check_resampling, require_columns, spearman
from learning.report import recorded_trials
from manipulation.errors import BitesimError

CELL_COLUMNS = ("food", "action", "sim_rate", "real_rate")
PAIR_COLUMNS = ("food", "action", "old", "new")
RATE_DECIMALS = 9  # projected rates are rounded to this before they are ranked


@dataclass(frozen=True)
class PairedProjection:
    """The pooled fit as stored, as projected, and the regeneration's 95% interval."""

    stored_spearman: float
    stored_mae: float
    spearman: float  # the projection: each cell moved by its re-simulated trials' mean change
    mae: float
    regenerated_spearman: float  # the median of the drawn regenerations
    spearman_low: float
    spearman_high: float
    regenerated_mae: float
    mae_low: float
    mae_high: float
    share_above_stored: float  # draws whose regenerated Spearman exceeds the stored one
    n_pairs: int  # re-simulated trials of compared cells recorded in both runs
    n_changed: int
    n_drawn: int  # recorded trials of selected cells not re-simulated, whose flips are drawn
    prior_trials: float
    resamples: int
    seed: int

    def lines(self) -> list[str]:
        return [
            f"the regeneration, drawn: pooled Spearman {self.regenerated_spearman:.3f}, 95% "
            f"[{self.spearman_low:.3f}, {self.spearman_high:.3f}], above the stored "
            f"{self.stored_spearman:.3f} in {100 * self.share_above_stored:.0f}% of the draws; "
            f"MAE {self.regenerated_mae:.3f}, 95% [{self.mae_low:.3f}, {self.mae_high:.3f}] "
            f"(stored {self.stored_mae:.3f})",
            f"  {self.resamples} draws (seed {self.seed}) of the {self.n_drawn} recorded trials "
            f"not re-simulated, each cell's flip chances from its re-simulated ones "
            f"({self.n_changed} of {self.n_pairs} flipped) and a prior of {self.prior_trials:g} "
            "trials at the flip share over all cells (learning.paired_projection)",
        ]


def paired_pairs(chosen: pd.DataFrame, new_success, new_reason) -> pd.DataFrame:
    """The re-simulated trials as columns food, action, old, new: 1 or 0 for a success or a
    failure the real protocol records (:func:`learning.report.recorded_trials`), NaN for a
    run it would not have recorded. ``chosen``: stored trials (columns food, action, success,
    reason); ``new_success``, ``new_reason``: their re-simulated labels, in the same order."""
    if len(new_success) != len(chosen) or len(new_reason) != len(chosen):
        raise BitesimError(
            f"{len(chosen)} trials but {len(new_success)} new labels and {len(new_reason)} "
            "new reasons: each re-simulated trial needs one of each"
        )
    again = chosen.reset_index(drop=True).assign(
        new_success=list(new_success), new_reason=list(new_reason)
    )
    kept_before = again.index.isin(recorded_trials(again).index)
    kept_after = again.index.isin(recorded_trials(again.assign(reason=again["new_reason"])).index)
    return pd.DataFrame(
        {
            "food": again["food"].to_numpy(),
            "action": again["action"].to_numpy(),
            "old": np.where(kept_before, again["success"].astype(float), np.nan),
            "new": np.where(kept_after, again["new_success"].astype(float), np.nan),
        }
    )


@dataclass(frozen=True)
class _CellCounts:
    """Per compared cell (arrays in the cells' order)."""

    succ: np.ndarray  # re-simulated stored successes, recorded in both runs
    down: np.ndarray  # of them, failures in the new run
    fail: np.ndarray  # re-simulated stored failures, recorded in both runs
    up: np.ndarray  # of them, successes in the new run
    # The regeneration's recorded trials whose labels are known, and their successes: the
    # re-simulated ones of a selected cell, every stored one of a cell the run left out.
    known_successes: np.ndarray
    known_trials: np.ndarray
    succ_left: np.ndarray  # stored successes of selected cells not re-simulated
    fail_left: np.ndarray


def _cell_counts(cells: pd.DataFrame, pairs: pd.DataFrame) -> _CellCounts:
    index = {key: i for i, key in enumerate(zip(cells["food"], cells["action"], strict=True))}
    n = len(cells)
    succ, down, fail, up = (np.zeros(n) for _ in range(4))
    old_trials, old_succ, new_trials, new_succ = (np.zeros(n) for _ in range(4))
    for food, action, old, new in zip(
        pairs["food"], pairs["action"], pairs["old"], pairs["new"], strict=True
    ):
        i = index.get((food, action))
        if i is None:
            continue  # a cell with no real rate, or whose stored trials are all unrecorded
        old_trials[i] += not np.isnan(old)
        old_succ[i] += old == 1
        new_trials[i] += not np.isnan(new)
        new_succ[i] += new == 1
        if np.isnan(old) or np.isnan(new):
            continue
        if old == 1:
            succ[i] += 1
            down[i] += new == 0
        else:
            fail[i] += 1
            up[i] += new == 1
    trials = cells["sim_trials"].to_numpy(dtype=float)
    successes = np.rint(cells["sim_rate"].to_numpy(dtype=float) * trials)
    selected = (old_trials + new_trials) > 0
    succ_left = np.where(selected, np.maximum(successes - old_succ, 0.0), 0.0)
    fail_left = np.where(selected, np.maximum(trials - successes - (old_trials - old_succ), 0.0), 0)
    return _CellCounts(
        succ=succ,
        down=down,
        fail=fail,
        up=up,
        known_successes=np.where(selected, new_succ, successes),
        known_trials=np.where(selected, new_trials, trials),
        succ_left=succ_left,
        fail_left=fail_left,
    )


def _flip_chances(flips, tried, prior_trials: float, rng, resamples: int) -> np.ndarray:
    """(resamples, cells) draws of each cell's flip chance: Beta on its flips of ``tried``,
    with ``prior_trials`` pseudo-trials at the share over all cells."""
    share = flips.sum() / tried.sum() if tried.sum() else 0.0
    a = np.maximum(flips + prior_trials * share, 1e-9)
    b = np.maximum(tried - flips + prior_trials * (1.0 - share), 1e-9)
    return rng.beta(a, b, size=(resamples, len(flips)))


def paired_projection(
    cells: pd.DataFrame,
    pairs: pd.DataFrame,
    resamples: int = 1000,
    seed: int = 0,
    prior_trials: float = 2.0,
) -> PairedProjection:
    """The projection of ``cells`` (the compared pooled cells: food, action, sim_rate and
    sim_trials as stored, real_rate) by the re-simulated trials ``pairs``
    (:func:`paired_pairs`), with the regeneration's interval from ``resamples`` draws seeded
    by ``seed`` (module docstring). A cell without pairs was not selected by the run: it
    keeps its stored rate in the projection and in every draw."""
    check_resampling(resamples, seed)
    if isinstance(prior_trials, bool) or not isinstance(prior_trials, (int, float)):
        raise BitesimError(f"prior_trials must be a number >= 0, got {prior_trials!r}")
    if not (np.isfinite(prior_trials) and prior_trials >= 0):
        raise BitesimError(f"prior_trials must be a number >= 0, got {prior_trials!r}")
    require_columns(cells, CELL_COLUMNS + ("sim_trials",), "a paired projection's cells")
    require_columns(pairs, PAIR_COLUMNS, "a paired projection's pairs")
    sim = cells["sim_rate"].to_numpy(dtype=float)
    real = cells["real_rate"].to_numpy(dtype=float)
    trials = cells["sim_trials"].to_numpy(dtype=float)
    if len(sim) < 2 or not np.all(np.isfinite(np.concatenate([sim, real, trials]))):
        raise BitesimError("a paired projection needs >= 2 cells, each with both rates")
    if np.any(trials < 1):
        raise BitesimError("a paired projection needs each cell's stored trial count (>= 1)")
    stored = spearman(sim, real)
    if not np.isfinite(stored):
        raise BitesimError("the stored or the real rates never vary: no Spearman to project")
    c = _cell_counts(cells, pairs)
    tried = c.succ + c.fail
    change = np.divide(c.up - c.down, tried, out=np.zeros_like(sim), where=tried > 0)
    # Every cell rounded alike (RATE_DECIMALS): a stored 0.3 less a change of 0.3 is 5.6e-17,
    # which would break a tie with 0; distinct rates of <= 30 trials differ by >= 1/900.
    projected = np.clip(np.round(sim + change, RATE_DECIMALS), 0.0, 1.0)
    rng = np.random.default_rng(seed)
    downs = rng.binomial(
        c.succ_left.astype(int), _flip_chances(c.down, c.succ, prior_trials, rng, resamples)
    )
    ups = rng.binomial(
        c.fail_left.astype(int), _flip_chances(c.up, c.fail, prior_trials, rng, resamples)
    )
    total = c.known_trials + c.succ_left + c.fail_left
    if np.any(total < 1):
        raise BitesimError("a re-simulated cell has no recorded trial left in either run")
    regenerated = (c.known_successes + c.succ_left - downs + ups) / total
    rhos = np.array([spearman(r, real) for r in regenerated])
    rhos = rhos[np.isfinite(rhos)]
    if len(rhos) < 2:
        raise BitesimError("the drawn regenerations never vary in rank: no interval")
    maes = np.abs(regenerated - real).mean(axis=1)
    s_low, s_mid, s_high = np.quantile(rhos, [0.025, 0.5, 0.975])
    m_low, m_mid, m_high = np.quantile(maes, [0.025, 0.5, 0.975])
    return PairedProjection(
        stored_spearman=float(stored),
        stored_mae=float(np.abs(sim - real).mean()),
        spearman=float(spearman(projected, real)),
        mae=float(np.abs(projected - real).mean()),
        regenerated_spearman=float(s_mid),
        spearman_low=float(s_low),
        spearman_high=float(s_high),
        regenerated_mae=float(m_mid),
        mae_low=float(m_low),
        mae_high=float(m_high),
        share_above_stored=float(np.mean(rhos > stored)),
        n_pairs=int(tried.sum()),
        n_changed=int((c.up + c.down).sum()),
        n_drawn=int((c.succ_left + c.fail_left).sum()),
        prior_trials=float(prior_trials),
        resamples=resamples,
        seed=seed,
    )
