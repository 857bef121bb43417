"""Each reading of what the paper leaves open, on tiny cases checked by hand."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learning import experiment, metrics, scoring
from learning.environment import EnvConfig, EpisodeRecord, Replay, plan_episode
from learning.readings import ALL_READINGS, DEFAULT_READING, Reading
from learning.workload import MAIN
from manipulation.errors import ConfigError

# Two items of 3 attempts; queries at steps 0, 1 and 3 (main workload: v = 0.01, 0.015,
# 0.0075, 0.01375, ...), so the charged costs are 0.01, 0.015, 0, 0.01375, 0, 0.
QUERIED = np.array([True, True, False, True, False, False])
ITEMS = np.array([0, 0, 0, 1, 1, 1])
TRIALS = np.array([0, 1, 2, 0, 1, 2])


def test_three_scales_of_r_cl_by_hand():
    costs = np.array([0.01, 0.015, 0.0, 0.01375, 0.0, 0.0])
    assert metrics.r_cl_total(costs) == pytest.approx(-0.03875)
    assert metrics.r_cl_item(costs, ITEMS) == pytest.approx(-(0.025 + 0.01375) / 2)
    assert metrics.r_cl_mean(costs) == pytest.approx(-0.03875 / 6)


def test_kappa_rules_and_ties_by_hand():
    # item 0 hits a best action on its first trial only; item 1 only on its last
    any_best = np.array([True, False, False, False, False, True])
    assert metrics.kappa(any_best, ITEMS, TRIALS, 10, "within").tolist() == [1.0, 1.0]
    assert metrics.kappa(any_best, ITEMS, TRIALS, 10, "last").tolist() == [0.0, 1.0]
    # the window: with 2 trials, item 1's last trial (index 2) is outside it
    assert metrics.kappa(any_best, ITEMS, TRIALS, 2, "within").tolist() == [1.0, 0.0]
    assert metrics.kappa(any_best, ITEMS, TRIALS, 2, "last").tolist() == [0.0, 0.0]
    # ties: item 1's last action was tied for the best, but it was not the expert's a*
    only_first = np.array([True, False, False, False, False, False])
    record = EpisodeRecord(
        executed=np.zeros(6, dtype=int),
        queried=QUERIED,
        success_executed=np.full(6, 0.5),
        best_hit=any_best,
        rewards=np.ones(6),
        item_of_step=ITEMS,
        trial_of_step=TRIALS,
        first_best_hit=only_first,
    )
    s = record.summary(MAIN, window=10)
    assert (s["r_kappa"], s["r_kappa_first"]) == (1.0, 0.5)
    assert (s["r_kappa_last"], s["r_kappa_last_first"]) == (0.5, 0.0)
    assert s["r_cl_item"] == pytest.approx(-(0.025 + 0.01375) / 2)
    with pytest.raises(ConfigError, match="kappa rule"):
        metrics.kappa(any_best, ITEMS, TRIALS, 10, "sometime")


def _episodes() -> pd.DataFrame:
    """Hand-made episode summaries: at w_task 0.7 LinUCB-QG's w=10 (asks) is best, at 0.4
    its w=200 (never asks) is; LinUCB does not ask."""
    rows = []
    for name in ("main", "delayed"):
        for method, param, r_task, r_cl in (
            ("LinUCB", float("nan"), 0.60, 0.0),
            ("LinUCB-QG", 10.0, 0.80, -0.20),
            ("LinUCB-QG", 200.0, 0.60, 0.0),
            ("Exp-Decay", 0.5, 0.61, -0.01),
        ):
            rows.append(
                dict(method=method, param=param, scored_workload=name, r_task=r_task,
                     r_kappa=0.5, r_kappa_first=0.5, r_kappa_last=0.5, r_kappa_last_first=0.5,
                     f_q=0.0 if r_cl == 0 else 0.4, r_cl_mean=r_cl / 10, r_cl_item=r_cl,
                     r_cl_total=r_cl * 10)
            )  # fmt: skip
    return pd.DataFrame(rows)


def test_held_setting_vs_re_picked_per_w_task_by_hand():
    config = experiment.ExperimentConfig()
    # M_wt at 0.7: QG w=10: 0.56 - 0.06 = 0.50 > w=200: 0.42; at 0.4: w=10: 0.32 - 0.12 = 0.20
    # < w=200: 0.24 = LinUCB's 0.24
    _, held = scoring.summarise(_episodes(), config, replace(DEFAULT_READING, cl_scale="item"))
    _, repick = scoring.summarise(
        _episodes(), config, replace(DEFAULT_READING, cl_scale="item", selection="per_w_task")
    )
    t = held[("main", "M_wt")].set_index(["w_task", "method"])
    assert t.loc[(0.4, "LinUCB-QG"), "setting"] == "w=10"
    assert t.loc[(0.4, "LinUCB-QG"), "M_wt_mean"] == pytest.approx(0.2)
    assert t.loc[(0.4, "LinUCB"), "M_wt_mean"] == pytest.approx(0.24)  # LinUCB wins at 0.4
    r = repick[("main", "M_wt")].set_index(["w_task", "method"])
    assert r.loc[(0.4, "LinUCB-QG"), "setting"] == "w=200"  # falls back to never asking
    assert r.loc[(0.4, "LinUCB-QG"), "M_wt_mean"] == pytest.approx(0.24)  # at worst a tie
    assert r.loc[(0.7, "LinUCB-QG"), "setting"] == "w=10"


@pytest.mark.parametrize("scale, factor", [("mean", 0.1), ("item", 1.0), ("total", 10.0)])
def test_cl_scale_reading_enters_the_weighted_metric(scale, factor):
    config = experiment.ExperimentConfig()
    settings_, _ = scoring.summarise(
        _episodes(), config, replace(DEFAULT_READING, cl_scale=scale, selection="per_w_task")
    )
    row = settings_[
        (settings_["setting"] == "w=10")
        & (settings_["w_task"] == 0.7)
        & (settings_["scored_workload"] == "main")
    ].iloc[0]
    assert row["M_wt_mean"] == pytest.approx(0.7 * 0.8 + 0.3 * (-0.2 * factor))


def test_readings_are_validated_and_all_are_listed():
    assert len(ALL_READINGS) == 3 * 2 * 2 * 2 and len(set(ALL_READINGS)) == len(ALL_READINGS)
    assert DEFAULT_READING in ALL_READINGS
    assert DEFAULT_READING.kappa_column == "r_kappa_last_first"
    assert Reading(kappa_rule="within", kappa_ties="any").kappa_column == "r_kappa"
    for field, value in (
        ("cl_scale", "sum"),
        ("selection", "best"),
        ("kappa_rule", "x"),
        ("kappa_ties", "all"),
        ("held_at", 1.5),
    ):
        with pytest.raises(ConfigError, match=field):
            Reading(**{field: value})
    with pytest.raises(ConfigError, match="held_at"):
        experiment.ExperimentConfig(w_tasks=(0.4, 0.6))  # holds at 0.7, which is not there


def _replay(order: str, trials: int) -> Replay:
    from learning.real_table import real_robot_dataset

    return Replay(real_robot_dataset(dim=4), EnvConfig(order=order, trials_per_item=trials))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.lists(st.integers(0, 9), min_size=1,
       max_size=5, unique=True))  # fmt: skip
def test_interleaved_order_keeps_each_items_attempts_in_order(seed, trials, foods):
    replay = _replay("interleaved", trials)
    plan = plan_episode(replay, foods, np.random.default_rng(seed))
    items, attempts = plan.item_of_step, plan.trial_of_step
    first_seen = [int(np.flatnonzero(items == i)[0]) for i in range(len(foods))]
    assert first_seen == sorted(first_seen)  # items numbered in order of first appearance
    for i in range(len(foods)):
        assert attempts[items == i].tolist() == list(range(trials))
        assert len(set(replay.data.food[plan.rows[items == i]])) == 1  # one food per item
    blocks = plan_episode(_replay("blocks", trials), foods, np.random.default_rng(seed))
    assert sorted(replay.data.food[plan.rows]) == sorted(replay.data.food[blocks.rows])


def test_env_order_is_validated():
    with pytest.raises(ConfigError, match="order"):
        EnvConfig(order="random")


def test_the_named_learning_streams_keep_their_historical_keys():
    """learning.seeds names the spawn keys the code always used; a changed key would change
    every table and the paper comparison, so the keys are pinned here."""
    import numpy as np

    from learning.seeds import STREAM_KEYS, generator

    assert STREAM_KEYS == {"episode_plan": 0, "policy": 1, "online_plan": 3,
                           "real_table_contexts": 7}  # fmt: skip
    for stream, index in (("episode_plan", (4,)), ("policy", (0,)), ("online_plan", ())):
        key = (STREAM_KEYS[stream], *index)
        expected = np.random.default_rng(np.random.SeedSequence(11, spawn_key=key))
        assert (
            generator(11, stream, *index).integers(0, 2**62, 4).tolist()
            == expected.integers(0, 2**62, 4).tolist()
        )
