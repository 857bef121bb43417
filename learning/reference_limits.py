"""What the real robot's table itself allows a simulator to match.

Two limits, both computed from the reference (``models/reference/real_robot_success.csv``)
and, for the first, from the simulated cells' trial counts:

- **Sampling.** A simulator whose every pooled rate equals the real one still reads a
  pooled Spearman below 1, because each simulated cell is a sample of its trials:
  :func:`sampling_ceiling` redraws Binomial(sim trials, real rate) / sim trials.
- **Replicates.** In the labels' data collection (``DataCollector::collect`` in
  personalrobotics/ada_demos at 2d7a35a, "[WIP] isrr data collection") TV and TA asked the
  experimenter to "Rotate the food N degrees" and then ran ``skewer(0, ...)``: the fork's
  motion was the same for roll 0 and roll 90, only the piece was turned by hand. VS turned
  the fork instead. For a piece without a major axis (the catalogue's ``has_major_axis:
  false``, method.md's rotation-free foods) the two rolls of a pitch are then the same
  experiment, and a simulator that honours the piece's symmetry gives them one rate.
  :func:`replicate_pairs` tests each such real pair for a difference beyond binomial noise
  (Fisher's exact test); :func:`symmetric_ceiling` is the fit of the best symmetric
  simulator, the real table with each such pair replaced by its pooled rate.

Each ceiling also counts, in every redraw, the calibration foods whose best pitch the ideal
table gets right, a tie not counted (the report's rule, :class:`calibration.PitchAgreement`):
how often a simulator equal to the real table would meet the best-pitch target at these trial
counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from learning.bandit_data import PITCHES
from learning.calibration import (
    POOLED,
    TARGET_BEST_PITCH_AGREEMENT,
    best_actions,
    check_resampling,
    rate_matrix,
    spearman,
)
from manipulation.errors import BitesimError

REPLICATE_ALPHA = 0.01  # a pair whose Fisher exact p is below this differs beyond noise


@dataclass(frozen=True)
class PitchCeiling:
    """Of ``foods`` calibration foods, how many an ideal table's redraws give the real best
    pitch alone (a tie not counted): median and 95% range over the redraws, and the share of
    redraws that reach ``target``."""

    foods: int
    median: float
    low: float
    high: float
    at_target: float
    target: int


@dataclass(frozen=True)
class Ceiling:
    """A fit the real table allows: the pooled Spearman and MAE of an ideal table against the
    real one, exactly (``spearman``, ``mae``) and as sampled (median and 95% range over
    ``resamples`` binomial redraws of the ideal table at the simulated trial counts), and the
    best-pitch agreement of the same redraws (``best_pitch``)."""

    spearman: float
    mae: float
    sampled_median: float
    sampled_low: float
    sampled_high: float
    sampled_mae: float
    resamples: int
    seed: int
    best_pitch: PitchCeiling


def _pooled(reference: pd.DataFrame) -> pd.DataFrame:
    pooled = reference[reference["scene"] == POOLED]
    if len(pooled) < 2:
        raise BitesimError("the reference has fewer than two pooled cells")
    return pooled.reset_index(drop=True)


def _redraws(ideal, trials, resamples: int, seed: int) -> np.ndarray:
    """``resamples`` x cells binomial redraws of the ideal rates at the trial counts."""
    check_resampling(resamples, seed)
    n = np.asarray(trials, dtype=float)
    if np.any(~np.isfinite(n)) or np.any(n < 1):
        raise BitesimError("every cell needs a trial count >= 1 to be redrawn")
    rng = np.random.default_rng(seed)
    return rng.binomial(n.astype(int), np.clip(ideal, 0.0, 1.0), size=(resamples, len(n))) / n


def _sampled(draws: np.ndarray, real) -> tuple[float, ...]:
    values = np.array([spearman(d, real) for d in draws])
    values = values[np.isfinite(values)]
    if len(values) == 0:
        raise BitesimError("the redrawn rates never vary: no Spearman to sample")
    mae = float(np.median(np.mean(np.abs(draws - real), axis=1)))
    low, median, high = np.quantile(values, [0.025, 0.5, 0.975])
    return float(median), float(low), float(high), mae


def pitch_agreements(draws: np.ndarray, pooled: pd.DataFrame) -> np.ndarray:
    """Per redraw (a row of ``draws``, one rate per row of ``pooled``), the foods whose
    highest redrawn rate belongs to the real best pitch (``calibration.best_actions`` of the
    real pooled rates) and to no other pitch."""
    real_best = best_actions(rate_matrix(pooled)).set_index("food")["best_pitch"]
    pitch = pooled["action"].str.split("-").str[0].to_numpy()
    foods = pooled["food"].to_numpy()
    agree = np.zeros(len(draws), dtype=int)
    for food, real_pitch in real_best.items():
        cells = foods == food
        rates = draws[:, cells]
        at_max = rates == rates.max(axis=1, keepdims=True)
        own = pitch[cells] == real_pitch
        agree += (at_max & own).any(axis=1) & ~(at_max & ~own).any(axis=1)
    return agree


def _pitch_ceiling(draws: np.ndarray, pooled: pd.DataFrame) -> PitchCeiling:
    agree = pitch_agreements(draws, pooled)
    low, median, high = np.quantile(agree, [0.025, 0.5, 0.975], method="inverted_cdf")
    target = TARGET_BEST_PITCH_AGREEMENT
    foods = pooled["food"].nunique()
    at_target = float(np.mean(agree >= target))
    return PitchCeiling(foods, float(median), float(low), float(high), at_target, target)


def _ceiling(ideal, pooled: pd.DataFrame, trials, resamples: int, seed: int) -> Ceiling:
    real = pooled["rate"].to_numpy(dtype=float)
    ideal = np.asarray(ideal, dtype=float)
    draws = _redraws(ideal, trials, resamples, seed)
    return Ceiling(
        spearman(ideal, real),
        float(np.mean(np.abs(ideal - real))),
        *_sampled(draws, real),
        resamples,
        seed,
        _pitch_ceiling(draws, pooled),
    )


def sampling_ceiling(
    reference: pd.DataFrame, sim_trials=None, resamples: int = 1000, seed: int = 0
) -> Ceiling:
    """The fit of a simulator whose pooled rates are the real ones, sampled at
    ``sim_trials`` per cell ({(food, action): trials}, default 30 for every cell)."""
    pooled = _pooled(reference)
    return _ceiling(pooled["rate"], pooled, _trials(pooled, sim_trials), resamples, seed)


def _trials(pooled: pd.DataFrame, sim_trials) -> list[float]:
    if sim_trials is None:
        return [30.0] * len(pooled)
    keys = list(zip(pooled["food"], pooled["action"], strict=True))
    missing = [k for k in keys if k not in sim_trials]
    if missing:
        raise BitesimError(f"no simulated trial count for {missing[0][0]} {missing[0][1]}")
    return [float(sim_trials[k]) for k in keys]


def replicate_pairs(reference: pd.DataFrame, rotation_free) -> pd.DataFrame:
    """The real pooled roll-0 / roll-90 pairs of each pitch of the ``rotation_free`` foods
    that have both: food, pitch, successes and trials of each roll, Fisher's exact two-sided
    p of equal rates, and ``differs`` (p < :data:`REPLICATE_ALPHA`)."""
    from scipy.stats import fisher_exact

    pooled = _pooled(reference)
    free = set(rotation_free)
    rows = []
    for food in sorted(set(pooled["food"]) & free):
        cells = pooled[pooled["food"] == food].set_index("action")
        for pitch in PITCHES:
            a, b = f"{pitch}-0", f"{pitch}-90"
            if a not in cells.index or b not in cells.index:
                continue
            (k0, n0), (k90, n90) = (_counts(cells.loc[x]) for x in (a, b))
            p = float(fisher_exact([[k0, n0 - k0], [k90, n90 - k90]]).pvalue)
            rows.append((food, pitch, k0, n0, k90, n90, p, p < REPLICATE_ALPHA))
    columns = ["food", "pitch", "successes_0", "trials_0", "successes_90", "trials_90", "p"]
    return pd.DataFrame(rows, columns=[*columns, "differs"])


def _counts(cell) -> tuple[int, int]:
    n = int(round(float(cell["trials"])))
    return int(round(float(cell["rate"]) * n)), n


def symmetric_ceiling(
    reference: pd.DataFrame, rotation_free, sim_trials=None, resamples: int = 1000, seed: int = 0
) -> Ceiling:
    """The fit of the best simulator that gives a rotation-free food's two rolls of a pitch
    one rate: the real table with each such pair replaced by its pooled rate (successes
    over trials of both), sampled at ``sim_trials`` as in :func:`sampling_ceiling`."""
    pairs = replicate_pairs(reference, rotation_free)
    return _symmetric(_pooled(reference), pairs, sim_trials, resamples, seed)


def _symmetric(pooled: pd.DataFrame, pairs: pd.DataFrame, sim_trials, resamples, seed) -> Ceiling:
    ideal = pooled["rate"].to_numpy(dtype=float).copy()
    for r in pairs.itertuples():
        rate = (r.successes_0 + r.successes_90) / (r.trials_0 + r.trials_90)
        both = (pooled["food"] == r.food) & pooled["action"].isin([f"{r.pitch}-0", f"{r.pitch}-90"])
        ideal[both.to_numpy()] = rate
    return _ceiling(ideal, pooled, _trials(pooled, sim_trials), resamples, seed)


def rotation_free_foods(names) -> list[str]:
    """Those of ``names`` the catalogue gives no major axis (method.md's rotation-free
    foods); a name the catalogue does not know is left out."""
    from manipulation.foods import food_names, get_food

    known = set(food_names())
    return [n for n in names if n in known and not get_food(n).has_major_axis]


@dataclass(frozen=True)
class ReferenceLimits:
    """The two limits over the pooled cells a comparison read (:func:`limits_of`)."""

    sampling: Ceiling
    symmetric: Ceiling
    pairs: pd.DataFrame  # replicate_pairs()

    def lines(self, with_target: bool = True) -> list[str]:
        """The report's lines; ``with_target``: also how often the redraws reach the
        calibration set's best-pitch target (left out against another reference)."""
        s, y = self.sampling, self.symmetric
        differ = self.pairs[self.pairs["differs"]]
        named = "; ".join(
            f"{r.food} {r.pitch} {r.successes_0}/{r.trials_0} vs {r.successes_90}/{r.trials_90}"
            f" (p {r.p:.4f})"
            for r in differ.itertuples()
        )
        return [
            "what the real table allows (learning.reference_limits):",
            f"  the real rates, sampled at these trials: pooled Spearman {s.sampled_median:.3f} "
            f"[{s.sampled_low:.3f}, {s.sampled_high:.3f}], MAE {s.sampled_mae:.3f} "
            f"({s.resamples} redraws, seed {s.seed})",
            "  roll-0 / roll-90 pairs of the foods without a major axis (one experiment on a "
            "round piece: the data collection turned the piece by hand for TV and TA, the "
            f"fork for VS): "
            f"{len(differ)} of {len(self.pairs)} differ beyond binomial noise (Fisher p < "
            f"{REPLICATE_ALPHA:g})" + (f": {named}" if named else ""),
            f"  the best simulator giving each such pair one rate: pooled Spearman "
            f"{y.spearman:.3f}, MAE {y.mae:.3f}; sampled {y.sampled_median:.3f} "
            f"[{y.sampled_low:.3f}, {y.sampled_high:.3f}], MAE {y.sampled_mae:.3f}",
            "  best pitch, a tie not counted, in the same redraws: the real rates agree for "
            + _pitch_text(s.best_pitch, with_target)
            + "; the symmetric simulator for "
            + _pitch_text(y.best_pitch, with_target),
        ]


def _pitch_text(p: PitchCeiling, with_target: bool = True) -> str:
    text = f"{p.median:g} of {p.foods} [{p.low:g}, {p.high:g}]"
    if with_target:
        text += f", >= {p.target} in {100 * p.at_target:.0f}% of redraws"
    return text


def limits_of(cells: pd.DataFrame, resamples: int = 1000, seed: int = 0) -> ReferenceLimits:
    """The limits over ``cells`` (the pooled cells a comparison read: columns food, action,
    real_rate, real_trials, sim_trials; :attr:`CalibrationResult.compared_pooled_cells`)."""
    reference = pd.DataFrame(
        {
            "food": cells["food"].to_numpy(),
            "scene": POOLED,
            "action": cells["action"].to_numpy(),
            "rate": cells["real_rate"].to_numpy(dtype=float),
            "trials": cells["real_trials"].to_numpy(dtype=float),
        }
    )
    keys = zip(cells["food"], cells["action"], strict=True)
    trials = dict(zip(keys, cells["sim_trials"], strict=True))
    pairs = replicate_pairs(reference, rotation_free_foods(sorted(set(reference["food"]))))
    return ReferenceLimits(
        sampling=sampling_ceiling(reference, trials, resamples, seed),
        symmetric=_symmetric(_pooled(reference), pairs, trials, resamples, seed),
        pairs=pairs,
    )
