"""A paired re-simulation's projection and the regeneration's interval
(learning.paired_projection, used by bench/resimulate_shipped.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learning.calibration import spearman
from learning.paired_projection import paired_pairs, paired_projection
from manipulation.errors import BitesimError
from tests.bench_modules import load_bench_module

ROOT = Path(__file__).resolve().parents[1]
REAL = [0.1, 0.3, 0.5, 0.7, 0.9]
N = 10  # trials per cell


def _cells(sim_successes, real=REAL) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "food": [f"food{i}" for i in range(len(real))],
            "action": "VS-0",
            "sim_rate": np.asarray(sim_successes, dtype=float) / N,
            "sim_trials": N,
            "real_rate": real,
        }
    )


def _trials(sim_successes) -> pd.DataFrame:
    """N stored trials per cell, the first ``s`` of cell i successes."""
    rows = [
        {"food": f"food{i}", "action": "VS-0", "trial": t, "success": t < s, "reason": ""}
        for i, s in enumerate(sim_successes)
        for t in range(N)
    ]
    trials = pd.DataFrame(rows)
    trials.loc[~trials.success, "reason"] = "tore_off"
    return trials


def test_no_label_changed_closes_the_interval_on_the_stored_fit():
    stored = [2, 3, 6, 5, 9]  # food2 and food3 out of the real order
    trials = _trials(stored)
    chosen = trials[trials.trial < 3]
    pairs = paired_pairs(chosen, chosen.success, chosen.reason)
    p = paired_projection(_cells(stored), pairs)
    base = spearman(np.array(stored) / N, REAL)
    assert p.stored_spearman == pytest.approx(base) and p.spearman == pytest.approx(base)
    assert p.spearman_low == pytest.approx(base) and p.spearman_high == pytest.approx(base)
    assert p.share_above_stored == 0.0 and p.n_changed == 0
    assert p.n_pairs == 15 and p.n_drawn == 35


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=N, max_size=N), min_size=5, max_size=5))
def test_every_trial_resimulated_gives_the_regeneration_exactly(new_labels):
    """With every trial re-simulated nothing is drawn: the interval is the regenerated
    table's own Spearman and MAE, whatever the flips."""
    stored = [2, 3, 6, 5, 9]
    trials = _trials(stored)
    new = np.concatenate(new_labels)
    regenerated = trials.assign(success=new).groupby("food").success.mean().to_numpy()
    if np.all(regenerated == regenerated[0]):
        return  # no Spearman: a degenerate regeneration
    p = paired_projection(_cells(stored), paired_pairs(trials, new, ["x"] * len(new)))
    assert p.n_drawn == 0 and p.n_pairs == 5 * N
    exact = spearman(regenerated, REAL)
    assert p.spearman_low == pytest.approx(exact) and p.spearman_high == pytest.approx(exact)
    assert p.regenerated_spearman == pytest.approx(exact)
    assert p.spearman == pytest.approx(exact)  # no unrecorded trial: the projection agrees
    assert p.regenerated_mae == pytest.approx(np.abs(regenerated - REAL).mean())


def test_a_cell_moving_towards_its_real_rank_raises_the_fit_and_others_stay():
    stored = [2, 3, 6, 5, 9]  # food2 (real 0.5) above food3 (real 0.7)
    trials = _trials(stored)
    chosen = trials[(trials.trial < 4) & (trials.food == "food2")]
    new = chosen.success.copy()
    new.iloc[0] = False  # one of its four re-simulated successes now fails: 0.6 -> 0.35
    p = paired_projection(_cells(stored), paired_pairs(chosen, new, chosen.reason))
    assert p.spearman == pytest.approx(1.0) and p.stored_spearman < 1.0
    assert p.share_above_stored > 0.9
    # Only food2 was re-simulated: only its 6 other trials are drawn.
    assert p.n_drawn == N - 4 and p.n_pairs == 4 and p.n_changed == 1


ORDER = [0, 9, 1, 8, 2, 7, 3, 6, 4, 5]  # re-simulated first: a success and a failure in turn


def _mixed_flips(trials: pd.DataFrame, k: int) -> tuple[pd.DataFrame, pd.Series]:
    """The first ``k`` trials of each cell in ORDER, every other one of them flipped (which
    one first alternates with the cell, so both flips are seen and neither always)."""
    chosen = trials[trials.trial.isin(ORDER[:k])]
    place = chosen.trial.map({t: i for i, t in enumerate(ORDER)})
    cell = chosen.food.str.removeprefix("food").astype(int)
    return chosen, chosen.success ^ ((place + cell) % 2 == 0)


def test_the_interval_narrows_as_more_trials_are_resimulated():
    stored = [2, 3, 6, 5, 9]
    trials = _trials(stored)
    widths = []
    for k in (2, 4, 8):
        chosen, new = _mixed_flips(trials, k)
        p = paired_projection(_cells(stored), paired_pairs(chosen, new, chosen.reason))
        widths.append(p.mae_high - p.mae_low)
    assert widths[0] > widths[1] > widths[2] > 0


def test_unrecorded_runs_are_left_out_of_the_pairs():
    trials = _trials([5, 5, 5, 5, 5]).head(4)
    new_reason = ["", "missed", "tore_off", "planning_failed"]
    pairs = paired_pairs(trials, [True, False, False, True], new_reason)
    assert pairs.old.tolist() == [1, 1, 1, 1]
    assert pairs.new.iloc[[0, 2]].tolist() == [1, 0]
    assert pairs.new.iloc[[1, 3]].isna().all()


def test_same_seed_same_interval_and_the_seed_is_used():
    stored = [2, 3, 6, 5, 9]
    trials = _trials(stored)
    chosen, new = _mixed_flips(trials, 4)
    pairs = paired_pairs(chosen, new, chosen.reason)
    a, b = (paired_projection(_cells(stored), pairs, seed=7) for _ in range(2))
    assert a == b
    others = {paired_projection(_cells(stored), pairs, seed=s).mae_low for s in range(8)}
    assert len(others) > 1


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"resamples": 1}, "resamples"),
        ({"seed": -1}, "seed"),
        ({"prior_trials": -1.0}, "prior_trials"),
        ({"prior_trials": True}, "prior_trials"),
        ({"prior_trials": float("nan")}, "prior_trials"),
    ],
)
def test_bad_arguments_are_named(kwargs, named):
    trials = _trials([2, 3, 6, 5, 9])
    pairs = paired_pairs(trials, trials.success, trials.reason)
    with pytest.raises(BitesimError, match=named):
        paired_projection(_cells([2, 3, 6, 5, 9]), pairs, **kwargs)


def test_bad_frames_are_named():
    trials = _trials([2, 3, 6, 5, 9])
    with pytest.raises(BitesimError, match="one of each"):
        paired_pairs(trials, trials.success[:3], trials.reason)
    pairs = paired_pairs(trials, trials.success, trials.reason)
    with pytest.raises(BitesimError, match="sim_trials"):
        paired_projection(_cells([2, 3, 6, 5, 9]).drop(columns="sim_trials"), pairs)
    with pytest.raises(BitesimError, match="new"):
        paired_projection(_cells([2, 3, 6, 5, 9]), pairs.drop(columns="new"))
    with pytest.raises(BitesimError, match="never vary"):
        paired_projection(_cells([5, 5, 5, 5, 5]), pairs)


def _bench_module():
    return load_bench_module("resimulate_shipped")


def test_the_bench_projection_of_unchanged_shipped_labels_is_the_shipped_fit():
    """bench/resimulate_shipped.py on the shipped dataset, its trials 're-simulated' to
    their own labels: the projection and its interval are the shipped calibration."""
    bench = _bench_module()
    stored, chosen = bench.shipped_trials(ROOT / "data" / "dataset", 2, bench.CALIBRATION_FOODS)
    projected = bench.projected_calibration(stored, chosen, chosen.success, chosen.reason)
    interval = bench.projection_interval(stored, chosen, chosen.success, chosen.reason)
    from learning.calibration import compare_to_reference
    from learning.report import calibration_table

    shipped = compare_to_reference(calibration_table(stored)).pooled.spearman
    assert projected.pooled.spearman == pytest.approx(shipped)
    assert interval.stored_spearman == pytest.approx(shipped)
    assert interval.spearman_low == pytest.approx(shipped) == interval.spearman_high


def test_the_exact_calibration_of_relabelled_scene_trials():
    """With ``--scenes`` the bench relabels only the re-simulated trials: their own labels give
    the shipped fit, and a scene's cell moved in full moves that cell and its pooled rate
    only."""
    from learning.calibration import compare_to_reference
    from learning.report import calibration_table

    bench = _bench_module()
    stored, chosen = bench.shipped_trials(
        ROOT / "data" / "dataset", 10, ["apple"], ["VS-0"], ["wall"]
    )
    assert len(chosen) == 10 and set(chosen.scene) == {"wall"}
    shipped = compare_to_reference(calibration_table(stored))
    same = bench.exact_calibration(stored, chosen, chosen.success, chosen.reason)
    assert same.pooled.spearman == pytest.approx(shipped.pooled.spearman)
    moved = bench.exact_calibration(stored, chosen, [True] * 10, ["success"] * 10)
    cells = moved.cells.set_index(["food", "scene", "action"])["sim_rate"]
    before = shipped.cells.set_index(["food", "scene", "action"])["sim_rate"]
    assert cells[("apple", "wall", "VS-0")] == 1.0
    others = stored[(stored.food == "apple") & (stored.action == "VS-0") & (stored.scene != "wall")]
    assert cells[("apple", "pooled", "VS-0")] == pytest.approx((others.success.sum() + 10) / 30)
    changed = cells[cells != before].index.tolist()
    assert sorted(changed) == [("apple", "pooled", "VS-0"), ("apple", "wall", "VS-0")]


def test_scenes_need_every_trial_of_their_cells():
    bench = _bench_module()
    stored, _ = bench.shipped_trials(ROOT / "data" / "dataset", 10, ["apple"])
    bench.check_whole_scenes(stored, 10)
    with pytest.raises(SystemExit, match="--scenes needs --k 10"):
        bench.check_whole_scenes(stored, 4)
