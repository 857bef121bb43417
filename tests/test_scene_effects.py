"""Scene effects (learning.scene_effects): each scene's rate minus isolation's, simulated
against real, and the ceiling a perfect simulator would read through both sides' noise."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learning.calibration import POOLED, load_reference
from learning.scene_effects import effect_cells, scene_effects_of
from manipulation.errors import BitesimError


def _cells(sim_rate=None, sim_trials=10) -> pd.DataFrame:
    """The reference's per-scene cells as a comparison's cells, with the simulated rates
    given by ``sim_rate(row)`` (default: the real rate)."""
    ref = load_reference()
    cells = ref.rename(columns={"rate": "real_rate", "trials": "real_trials"}).copy()
    cells["sim_rate"] = [
        r.real_rate if sim_rate is None else sim_rate(r) for r in cells.itertuples()
    ]
    cells["sim_trials"] = sim_trials
    return cells


def test_a_simulator_equal_to_the_robot_reproduces_every_scene_effect():
    effects = scene_effects_of(_cells(), resamples=200)
    assert [e.scene for e in effects] == ["wall", "lettuce"]
    for e in effects:
        assert e.n_cells == 51 and e.baseline == "isolated"
        assert e.spearman == pytest.approx(1.0) and e.pearson == pytest.approx(1.0)
        assert e.sim_mean == pytest.approx(e.real_mean)
        assert -1.0 <= e.ceiling_low <= e.ceiling_median <= e.ceiling_high <= 1.0


def test_the_pooled_cells_are_not_a_scene():
    cells = effect_cells(_cells())
    assert POOLED not in set(cells["scene"]) and "isolated" not in set(cells["scene"])


def test_a_simulator_without_scene_effects_has_no_correlation_and_no_mean_effect():
    iso = _cells().query("scene == 'isolated'").set_index(["food", "action"])["real_rate"]
    flat = _cells(lambda r: iso[(r.food, r.action)])
    for e in scene_effects_of(flat, resamples=50):
        assert np.isnan(e.spearman) and np.isnan(e.pearson) and e.sim_mean == 0.0


def test_reversed_effects_correlate_negatively():
    ref = _cells().set_index(["food", "scene", "action"])["real_rate"]

    def reversed_effect(r):
        if r.scene in ("isolated", POOLED):
            return r.real_rate
        base = ref[(r.food, "isolated", r.action)]
        return float(np.clip(2 * base - r.real_rate, 0.0, 1.0))

    for e in scene_effects_of(_cells(reversed_effect), resamples=50):
        assert e.spearman < -0.5  # clipped at 0 and 1, so not exactly -1


def test_the_ceiling_is_seeded_and_rises_with_the_trials():
    a = scene_effects_of(_cells(), resamples=200, seed=3)
    assert a == scene_effects_of(_cells(), resamples=200, seed=3)
    many = _cells(sim_trials=2000)
    many["real_trials"] = 2000
    for few, lots in zip(a, scene_effects_of(many, resamples=200, seed=3), strict=True):
        assert few.ceiling_median < lots.ceiling_median and lots.ceiling_low > 0.95


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_the_ceiling_stays_a_correlation_whatever_the_seed(seed):
    for e in scene_effects_of(_cells(), resamples=20, seed=seed):
        assert -1.0 <= e.ceiling_low <= e.ceiling_median <= e.ceiling_high <= 1.0


def test_without_isolated_cells_or_another_scene_there_are_no_effects():
    cells = _cells()
    with pytest.raises(BitesimError, match="baseline scene 'isolated'"):
        effect_cells(cells[cells["scene"] != "isolated"])
    with pytest.raises(BitesimError, match="no scene besides 'isolated'"):
        effect_cells(cells[cells["scene"].isin(["isolated", POOLED])])
    with pytest.raises(BitesimError, match="sim_trials"):
        effect_cells(cells.drop(columns=["sim_trials"]))
