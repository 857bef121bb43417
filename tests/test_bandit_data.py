"""Dataset loaders, the success table and split, and the replay environment."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from learning.bandit_data import (
    ACTIONS,
    ORIGINAL_FOODS,
    from_original,
    from_trials,
    load_original,
    load_trials,
    synthetic_dataset,
)
from learning.bandits import (
    ExpDecay,
    ExpDecayConfig,
    LinearUCBModel,
    LinUCB,
    LinUCBConfig,
    LinUCBQueryGap,
    QueryGapConfig,
)
from learning.environment import EnvConfig, Replay, plan_episode, prepare_contexts, run_episode
from learning.workload import MAIN
from manipulation.errors import BitesimError, ConfigError


def _original_rows(rng, d=8):
    """Rows in the public format: 3 foods, VS best for food 0 (banana), TA best for 2."""
    rows = []
    best = {0: 0, 2: 4, 13: 3}
    for food, b in best.items():
        for scene in range(3):
            for action in range(6):
                for _ in range(4):
                    p = 0.9 if action == b else 0.2
                    loss = int(rng.random() >= p)
                    rows.append([*rng.random(d), action, loss, food, scene])
    return np.array(rows)


def test_original_format_roundtrip_npy_and_csv(tmp_path):
    rows = _original_rows(np.random.default_rng(0))
    np.save(tmp_path / "rows.npy", rows)
    np.savetxt(tmp_path / "rows.csv", rows, delimiter=",")
    for path in (tmp_path / "rows.npy", tmp_path / "rows.csv"):
        data = load_original(path)
        assert data.dim == 8 and data.n_rows == rows.shape[0]
        assert data.food_names == (ORIGINAL_FOODS[0], ORIGINAL_FOODS[2], ORIGINAL_FOODS[13])
        np.testing.assert_array_equal(data.success, rows[:, -3] == 0)
        np.testing.assert_allclose(data.contexts, rows[:, :8])
    data = from_original(rows)
    table = data.success_table()
    expected = np.array(
        [
            [1 - rows[(rows[:, -2] == f) & (rows[:, -4] == a), -3].mean() for a in range(6)]
            for f in (0, 2, 13)
        ]
    )
    np.testing.assert_allclose(table, expected)
    assert data.success_table(by_scene=True).shape == (3, 3, 6)


def test_original_format_rejects_bad_rows(tmp_path):
    rows = _original_rows(np.random.default_rng(0))
    bad = rows.copy()
    bad[0, -3] = 2
    with pytest.raises(BitesimError, match="loss"):
        from_original(bad)
    with pytest.raises(BitesimError, match="no such file"):
        load_original(tmp_path / "missing.npy")
    (tmp_path / "x.txt").write_text("1")
    with pytest.raises(BitesimError, match="npy or .csv"):
        load_original(tmp_path / "x.txt")


def test_simulated_trials_loader_and_split(tmp_path):
    rng = np.random.default_rng(1)
    best = {"carrot": "TA-0", "celery": "TV-90", "banana": "VS-0", "grape": "VS-90"}
    records = []
    for food, b in best.items():
        for scene in ("isolated", "wall"):
            for i, action in enumerate(ACTIONS * 5):
                records.append(
                    {
                        "food": food,
                        "scene": scene,
                        "action": action,
                        "success": bool(action == b or i % 7 == 0),
                    }
                )
    table = pd.DataFrame(records)
    contexts = rng.random((len(table), 6))
    data = from_trials(table, contexts)
    assert data.food_names == ("banana", "carrot", "celery", "grape")
    dp, dv = data.split()
    assert [data.food_names[f] for f in dp] == ["carrot", "celery"]
    assert [data.food_names[f] for f in dv] == ["banana", "grape"]
    # integer action indices work too; parquet and csv load the same dataset
    table_int = table.assign(action=[ACTIONS.index(a) for a in table["action"]])
    np.testing.assert_array_equal(from_trials(table_int, contexts).action, data.action)
    np.save(tmp_path / "ctx.npy", contexts)
    table.to_parquet(tmp_path / "trials.parquet")
    table.to_csv(tmp_path / "trials.csv", index=False)
    for name in ("trials.parquet", "trials.csv"):
        loaded = load_trials(tmp_path / name, tmp_path / "ctx.npy")
        np.testing.assert_array_equal(loaded.success, data.success)
    with pytest.raises(ConfigError, match="action"):
        from_trials(table.assign(action="XX-0"), contexts)
    with pytest.raises(BitesimError, match="one row per trial"):
        from_trials(table, contexts[:-1])
    with pytest.raises(BitesimError, match="lacks column"):
        from_trials(table.drop(columns="scene"), contexts)


def _table_with_wins(wins_by_food: dict[str, dict[str, int]], n: int = 10) -> pd.DataFrame:
    """n trials per (food, action) in one scene, the first ``wins`` of them successes."""
    records = [
        {"food": food, "scene": "isolated", "action": a, "success": i < wins.get(a, 0)}
        for food, wins in wins_by_food.items()
        for a in ACTIONS
        for i in range(n)
    ]
    return pd.DataFrame(records)


@pytest.mark.parametrize(
    ("wins", "tied", "in_pretraining"),
    [
        ({"VS-90": 7}, ("VS",), False),
        ({"TA-0": 7}, ("TA",), True),
        ({"VS-0": 7, "TA-90": 7}, ("VS", "TA"), False),  # VS ties TA: D_v
        ({"TV-90": 7, "TA-0": 7}, ("TV", "TA"), True),  # tilted only: D_p
        ({a: 3 for a in ACTIONS}, ("VS", "TV", "TA"), False),  # every action ties
    ],
)
def test_split_puts_a_food_on_which_vs_ties_in_validation(wins, tied, in_pretraining):
    table = _table_with_wins({"probe": wins, "anchor_vs": {"VS-0": 9}, "anchor_ta": {"TA-0": 9}})
    data = from_trials(table, np.zeros((len(table), 1)))
    probe = data.food_names.index("probe")
    assert data.pitches_at_best()[probe] == tied
    dp, dv = data.split()
    assert (probe in dp) == in_pretraining and (probe in dv) != in_pretraining
    # No VS action is optimal on any D_p food; every D_v food has an optimal VS action.
    table_ = data.success_table()
    optimal = table_ == table_.max(axis=1, keepdims=True)
    vs = np.array([a.startswith("VS") for a in ACTIONS])
    assert not optimal[list(dp)][:, vs].any() and optimal[list(dv)][:, vs].any(axis=1).all()
    assert set(dp) == set(data.foods_with_best_pitch(("TA", "TV")))
    if len(tied) > 1:
        assert f"probe ({'/'.join(tied)})" in data.describe()


def test_synthetic_dataset_has_disjoint_optimal_actions():
    data = synthetic_dataset(dim=16, seed=3)
    dp, dv = data.split()
    assert len(dp) == 6 and len(dv) == 10
    truth = data.true_success
    assert set(truth[list(dp)].argmax(1)).isdisjoint(truth[list(dv)].argmax(1))
    np.testing.assert_array_equal(data.best_actions(), truth.argmax(1))
    assert data.n_rows == 16 * 3 * 6 * 10


def test_scaling_options():
    X = np.array([[3.0, 4.0], [6.0, 8.0], [0.0, 1.0]])
    np.testing.assert_allclose(np.linalg.norm(prepare_contexts(X, "l2"), axis=1), 1.0)
    np.testing.assert_allclose(prepare_contexts(X, "global"), X / 5.0)
    with pytest.raises(ConfigError, match="scaling"):
        EnvConfig(scaling="zscore")


def test_episode_plan_structure_and_determinism():
    data = synthetic_dataset(dim=8, seed=0)
    replay = Replay(data, EnvConfig(trials_per_item=4, rounds=2))
    _, dv = data.split()
    plan = plan_episode(replay, dv, np.random.default_rng(9))
    assert plan.n_steps == len(dv) * 2 * 4
    foods_per_item = data.food[plan.rows].reshape(-1, 4)
    assert np.all(foods_per_item == foods_per_item[:, :1])  # one food per item
    assert sorted(foods_per_item[: len(dv), 0]) == sorted(dv)  # each food once per round
    again = plan_episode(replay, dv, np.random.default_rng(9))
    np.testing.assert_array_equal(plan.rows, again.rows)
    np.testing.assert_array_equal(plan.uniforms, again.uniforms)
    frozen = Replay(data, EnvConfig(trials_per_item=4, fresh_observation=False))
    rows = plan_episode(frozen, dv, np.random.default_rng(9)).rows.reshape(-1, 4)
    assert np.all(rows == rows[:, :1])


def _run(policy_factory, seed, data, replay, dp, dv):
    model = LinearUCBModel(LinUCBConfig(alpha=0.1), 6, data.dim)
    model.pretrain(*replay.pretraining_rows(dp))
    plan = plan_episode(replay, dv, np.random.default_rng(seed))
    return run_episode(policy_factory(model), replay, plan, MAIN)


def test_queries_execute_the_expert_action_and_update_it():
    data = synthetic_dataset(dim=8, seed=0)
    replay = Replay(data)
    dp, dv = data.split()
    rec = _run(
        lambda m: ExpDecay(ExpDecayConfig(c=0.0), 6, 8, np.random.default_rng(0), m),
        0,
        data,
        replay,
        dp,
        dv,
    )
    assert rec.queried.sum() == len(dv)  # c = 0: every item's first trial
    assert np.all(rec.best_hit[rec.queried])
    np.testing.assert_array_equal(rec.queried, rec.trial_of_step == 0)


def test_identical_seeds_give_identical_episodes():
    data = synthetic_dataset(dim=8, seed=0)
    replay = Replay(data)
    dp, dv = data.split()

    def qg(m):
        return LinUCBQueryGap(QueryGapConfig(w=5.0), 6, 8, np.random.default_rng(1), m)

    a, b = (_run(qg, 4, data, replay, dp, dv) for _ in range(2))
    for field in ("executed", "queried", "rewards", "success_executed"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    c = _run(qg, 5, data, replay, dp, dv)
    assert not np.array_equal(a.executed, c.executed)


def _first_best_trial(rec, window=10):
    """Per item, the first trial whose executed action is optimal (window if never)."""
    out = []
    for item in np.unique(rec.item_of_step):
        hits = np.flatnonzero(rec.best_hit[rec.item_of_step == item])
        out.append(hits[0] if hits.size else window)
    return np.mean(out)


def test_end_to_end_query_gap_converges_faster_and_exp_decay_obeys_schedule():
    """Synthetic data with known linear structure where D_p and D_v have different optimal
    actions: LinUCB-QG finds D_v's best actions sooner than LinUCB, and Exp-Decay queries
    only on first trials, at most once per item, at the rate of its schedule."""
    data = synthetic_dataset(dim=24, seed=2)
    replay = Replay(data)
    dp, dv = data.split()
    seeds = range(6)

    def linucb(m):
        return LinUCB(LinUCBConfig(alpha=0.1), 6, 24, np.random.default_rng(0), m)

    def qg(m):
        return LinUCBQueryGap(QueryGapConfig(w=10.0), 6, 24, np.random.default_rng(0), m)

    base = [_run(linucb, s, data, replay, dp, dv) for s in seeds]
    gap = [_run(qg, s, data, replay, dp, dv) for s in seeds]
    base_kappa = np.mean([r.summary(MAIN)["r_kappa"] for r in base])
    gap_kappa = np.mean([r.summary(MAIN)["r_kappa"] for r in gap])
    assert (
        np.mean([_first_best_trial(r) for r in gap])
        < np.mean([_first_best_trial(r) for r in base]) - 1.0
    )
    assert gap_kappa > base_kappa
    assert all(r.queried.any() for r in gap) and not any(r.queried.any() for r in base)

    c = 0.4
    counts = []
    for s in range(40):
        rec = _run(
            lambda m, s=s: ExpDecay(
                ExpDecayConfig(c=c, linucb=LinUCBConfig(alpha=0.1)),
                6,
                24,
                np.random.default_rng(100 + s),
                m,
            ),
            s % 3,
            data,
            replay,
            dp,
            dv,
        )
        assert np.all(rec.trial_of_step[rec.queried] == 0)
        counts.append(rec.queried.sum())
    expected = np.exp(-c * np.arange(len(dv))).sum()
    assert max(counts) <= len(dv)
    assert abs(np.mean(counts) - expected) < 4 * np.sqrt(expected / 40)
