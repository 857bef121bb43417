"""LinUCB, Exp-Decay and LinUCB-QG: configs, exactness against a reference, stability."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learning.bandits import (
    QUERY,
    ExpDecay,
    ExpDecayConfig,
    LinearUCBModel,
    LinUCB,
    LinUCBConfig,
    LinUCBQueryGap,
    QueryGapConfig,
    RidgeArm,
    StepInfo,
    argmax_random_ties,
    query_gap,
)
from learning.bandits.errors import PolicyConfigError as ConfigError
from learning.bandits.reference import RidgeReference


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: LinUCBConfig(alpha=-0.1), "LinUCBConfig.alpha"),
        (lambda: LinUCBConfig(alpha=float("nan")), "LinUCBConfig.alpha"),
        (lambda: LinUCBConfig(lam=0.0), "LinUCBConfig.lam"),
        (lambda: LinUCBConfig(lam="1"), "LinUCBConfig.lam"),
        (lambda: LinUCBConfig(bias=1), "LinUCBConfig.bias"),
        (lambda: LinUCBConfig(dtype="float16"), "LinUCBConfig.dtype"),
        (lambda: LinUCBConfig(dense_after=-1), "LinUCBConfig.dense_after"),
        (lambda: ExpDecayConfig(c=-1.0), "ExpDecayConfig.c"),
        (lambda: ExpDecayConfig(c=math.inf), "ExpDecayConfig.c"),
        (lambda: QueryGapConfig(w=-2.0), "QueryGapConfig.w"),
        (lambda: QueryGapConfig(w=1.0, linucb="x"), "QueryGapConfig.linucb"),
    ],
)
def test_config_errors_name_the_field_and_range(make, field):
    with pytest.raises(ConfigError) as err:
        make()
    assert err.value.field == field
    assert "valid" in str(err.value) and field in str(err.value)


def test_configs_are_frozen():
    cfg = LinUCBConfig()
    with pytest.raises(AttributeError):
        cfg.alpha = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("dense_after", [0, 4, 1000])
@pytest.mark.parametrize("bias", [True, False])
def test_linucb_equals_explicit_ridge_reference(dense_after, bias):
    """theta and UCB to 1e-8 and identical decisions, in low-rank, dense and switching modes."""
    rng = np.random.default_rng(7)
    d, n_actions, alpha = 5, 4, 0.4
    cfg = LinUCBConfig(alpha=alpha, lam=0.1, bias=bias, dense_after=dense_after)
    policy = LinUCB(cfg, n_actions, d, np.random.default_rng(3))
    ref = RidgeReference(n_actions, d, 0.1, bias)
    ref_rng = np.random.default_rng(3)
    X0 = rng.normal(size=(30, d))
    a0 = rng.integers(n_actions, size=30)
    y0 = rng.random(30)
    policy.model.pretrain(X0, a0, y0)
    for x, a, y in zip(X0, a0, y0, strict=True):
        ref.add(x, a, y)
    for _ in range(150):
        x = rng.normal(size=d)
        means, widths, ucb = policy.ucb(x)
        ref_means, ref_widths = ref.scores(x)
        np.testing.assert_allclose(means, ref_means, atol=1e-8)
        np.testing.assert_allclose(widths, ref_widths, atol=1e-8)
        action = policy.decide(x)
        ref_action = argmax_random_ties(ref_means + alpha * ref_widths, ref_rng, cfg.tie_tol)
        assert action == ref_action
        reward = float(rng.random() < 0.5)
        policy.update(x, action, reward)
        ref.add(x, action, reward)
    for a in range(n_actions):
        np.testing.assert_allclose(policy.model.arms[a].theta, ref.theta(a), atol=1e-8)


def test_float32_dense_storage_stays_close_to_float64():
    rng = np.random.default_rng(0)
    d = 16
    arms = [RidgeArm(d, 0.1, 0, dtype) for dtype in (np.float64, np.float32)]
    for _ in range(500):
        x = rng.normal(size=d) / np.sqrt(d)
        r = rng.random()
        for arm in arms:
            arm.update(x, r)
    x = rng.normal(size=d) / np.sqrt(d)
    q64, q32 = arms[0].prepare(x), arms[1].prepare(x)
    assert abs(np.sqrt(q64) - np.sqrt(q32)) < 1e-4
    np.testing.assert_allclose(arms[0].theta, arms[1].theta, atol=1e-3)


def test_rank_one_updates_are_stable_over_1e5_steps():
    """1e5 updates (low-rank, then switched to dense) agree with a fresh solve."""
    rng = np.random.default_rng(11)
    d, lam = 8, 0.1
    arm = RidgeArm(d, lam, dense_after=200)
    A = lam * np.eye(d)
    b = np.zeros(d)
    X = rng.uniform(0, 1, size=(100_000, d)) / np.sqrt(d)  # non-negative, like post-ReLU
    y = (rng.random(100_000) < 0.6).astype(float)
    for t, (x, r) in enumerate(zip(X, y, strict=True)):
        arm.update(x, r)
        if t == 150:
            fresh = np.linalg.inv(lam * np.eye(d) + X[:151].T @ X[:151])
            np.testing.assert_allclose(arm.inverse(), fresh, rtol=1e-8, atol=1e-10)
    A += X.T @ X
    b += X.T @ y
    fresh_inv = np.linalg.inv(A)
    assert arm.is_dense
    np.testing.assert_allclose(arm.inverse(), fresh_inv, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(arm.theta, np.linalg.solve(A, b), rtol=1e-6, atol=1e-8)
    probe = rng.uniform(0, 1, size=d) / np.sqrt(d)
    assert arm.prepare(probe) == pytest.approx(probe @ fresh_inv @ probe, rel=1e-6)


def test_update_touches_only_the_executed_action():
    policy = LinUCB(LinUCBConfig(), 3, 4, np.random.default_rng(0))
    x = np.array([1.0, 0.5, 0.0, 2.0])
    before = [arm.theta.copy() for arm in policy.model.arms]
    policy.update(x, 1, 1.0)
    after = [arm.theta for arm in policy.model.arms]
    assert np.array_equal(before[0], after[0]) and np.array_equal(before[2], after[2])
    assert not np.array_equal(before[1], after[1])
    assert [arm.n_obs for arm in policy.model.arms] == [0, 1, 0]


def test_ties_are_broken_uniformly_and_reproducibly():
    x = np.ones(3)
    picks = [LinUCB(LinUCBConfig(), 6, 3, np.random.default_rng(s)).decide(x) for s in range(600)]
    counts = np.bincount(picks, minlength=6)
    assert counts.min() > 60  # ~100 each for a uniform choice among 6 tied actions
    again = [LinUCB(LinUCBConfig(), 6, 3, np.random.default_rng(s)).decide(x) for s in range(600)]
    assert picks == again


def test_model_copy_is_independent():
    model = LinearUCBModel(LinUCBConfig(dense_after=3), 2, 2)
    model.pretrain(np.eye(2), [0, 1], [1.0, 0.0])
    clone = model.copy(extra_capacity=5)
    clone.update(np.array([1.0, 1.0]), 0, 1.0)
    assert model.arms[0].n_obs == 1 and clone.arms[0].n_obs == 2
    x = np.array([0.3, 0.7])
    assert not np.allclose(model.scores(x)[0], clone.scores(x)[0])


@pytest.mark.parametrize("extra", [0, 3, 40])
def test_reserved_rows_change_nothing_but_the_reallocations(extra):
    """Arms given room up front (the online episode's reserve) score and update bit for bit
    as arms that grow as they go, through their switch to the dense form."""
    rng = np.random.default_rng(3)
    X, a, r = rng.normal(size=(12, 5)), rng.integers(0, 2, 12), rng.random(12)
    grown, reserved = (LinearUCBModel(LinUCBConfig(dense_after=9), 2, 5) for _ in range(2))
    for model in (grown, reserved):
        model.pretrain(X, a, r)
    reserved.reserve(extra)
    buffers = [arm._U for arm in reserved.arms]
    for _ in range(20):
        x, action = rng.normal(size=5), int(rng.integers(0, 2))
        for got, want in zip(reserved.scores(x), grown.scores(x), strict=True):
            assert np.array_equal(got, want)
        grown.update(x, action, 1.0)
        reserved.update(x, action, 1.0)
        if extra == 40:  # room for all: no arm reallocated its rows before turning dense
            for arm, rows in zip(reserved.arms, buffers, strict=True):
                assert arm.is_dense or arm._U is rows
    assert all(arm.is_dense for arm in reserved.arms)


@pytest.mark.parametrize("c", [0.0, 0.3, 1.0])
def test_exp_decay_query_frequency_matches_exp_minus_cn(c):
    """Monte Carlo: P(query on the first trial of item N) = exp(-cN); never on later trials."""
    n_runs, n_items = 4000, 6
    counts = np.zeros(n_items)
    rng = np.random.default_rng(5)
    x = np.ones(2)
    policy = ExpDecay(ExpDecayConfig(c=c), 6, 2, rng)
    for _ in range(n_runs):
        for n in range(n_items):
            counts[n] += policy.decide(x, StepInfo(item_index=n, first_trial=True)) == QUERY
            assert policy.decide(x, StepInfo(item_index=n, first_trial=False)) != QUERY
    p = np.exp(-c * np.arange(n_items))
    sigma = np.sqrt(p * (1 - p) / n_runs) + 1e-12
    assert np.all(np.abs(counts / n_runs - p) <= 4.5 * sigma + 1e-9)


def _one_hot_gap_policy(w: float, alpha: float = 0.5) -> LinUCBQueryGap:
    """3 actions on x = e0 with hand-chosen counts n_a and rewards r_a:
    theta_a . e0 = n_a r_a / (n_a + lam) and b_a = 1 / sqrt(n_a + lam)."""
    cfg = QueryGapConfig(w=w, linucb=LinUCBConfig(alpha=alpha, lam=1.0, bias=False))
    policy = LinUCBQueryGap(cfg, 3, 2, np.random.default_rng(0))
    e0 = np.array([1.0, 0.0])
    for a, (n, r) in enumerate([(3, 1.0), (1, 1.0), (8, 0.0)]):
        for _ in range(n):
            policy.update(e0, a, r)
    return policy


def test_query_gap_matches_hand_computation():
    policy = _one_hot_gap_policy(w=1.0)
    means, widths, _ = policy.ucb(np.array([1.0, 0.0]))
    np.testing.assert_allclose(means, [3 / 4, 1 / 2, 0.0])
    np.testing.assert_allclose(widths, [1 / 2, 1 / np.sqrt(2), 1 / 3])
    gap, best, second = query_gap(means, widths, 0.5)
    assert (best, second) == (0, 1)
    assert gap == pytest.approx((0.5 + 0.5 / np.sqrt(2)) - (0.75 - 0.25))


@pytest.mark.parametrize("w", [0.5, 1.0, 4.0])
def test_query_gap_queries_exactly_when_the_rule_holds(w):
    x = np.array([1.0, 0.0])
    gap = (0.5 + 0.5 / np.sqrt(2)) - (0.75 - 0.25)  # from the hand computation above
    for cost, expect_query in [
        (0.0, True),
        (gap / w * (1 - 1e-9), True),
        (gap / w * (1 + 1e-9), False),
        (10 * gap / w, False),
    ]:
        policy = _one_hot_gap_policy(w)
        action = policy.decide(x, StepInfo(query_cost=cost))
        assert (action == QUERY) is expect_query, (cost, action)
        if not expect_query:
            assert action == 0  # argmax UCB: 0.75 + 0.5/2 > 0.5 + 0.5/sqrt(2)


def test_query_gap_with_separated_intervals_never_queries():
    cfg = QueryGapConfig(w=0.0, linucb=LinUCBConfig(alpha=0.01, lam=1.0, bias=False))
    policy = LinUCBQueryGap(cfg, 2, 1, np.random.default_rng(0))
    x = np.array([1.0])
    for _ in range(50):
        policy.update(x, 0, 1.0)
        policy.update(x, 1, 0.0)
    assert policy.decide(x, StepInfo(query_cost=0.0)) == 0


@pytest.mark.parametrize("bias", [True, False])
@pytest.mark.parametrize("dense_after", [0, None])
def test_gram_model_equals_the_primal_ridge_model(bias, dense_after):
    """The experiment's dual form over dataset rows gives LinearUCBModel's means and widths
    (dense or low-rank) through pretraining and online updates."""
    from learning.bandits.gram import GramUCBModel, gram_matrix

    rng = np.random.default_rng(3)
    X = rng.uniform(0, 1, size=(80, 24)) / 3
    cfg = LinUCBConfig(lam=0.1, bias=bias, dense_after=dense_after)
    primal = LinearUCBModel(cfg, 6, 24)
    dual = GramUCBModel(cfg, 6, gram_matrix(X, bias), 24)
    rows = rng.integers(80, size=50)
    actions, rewards = rng.integers(6, size=50), rng.integers(2, size=50).astype(float)
    primal.pretrain(X[rows], actions, rewards)
    dual.pretrain(rows, actions, rewards)
    dual = dual.copy(extra_capacity=5)  # grows past it below
    for t in range(40):
        row = int(rng.integers(80))
        means_p, widths_p = primal.scores(X[row])
        means_d, widths_d = dual.scores(row)
        np.testing.assert_allclose(means_d, means_p, atol=1e-9)
        np.testing.assert_allclose(widths_d, widths_p, atol=1e-9)
        a, r = t % 6, float(rng.integers(2))
        primal.update(X[row], a, r)
        dual.update(row, a, r)


def test_the_registry_gives_every_method_a_validated_config_and_its_policy():
    from dataclasses import asdict

    from learning.bandits import registry

    assert registry.methods() == ("LinUCB", "Exp-Decay", "LinUCB-QG")
    lin = LinUCBConfig(alpha=0.2)
    for method, param in (("LinUCB", None), ("Exp-Decay", 0.5), ("LinUCB-QG", 10.0)):
        config = registry.policy_config(method, lin, param)
        assert registry.config_from_dict(method, asdict(config)) == config
        policy = registry.make_policy(method, config, 6, 4, np.random.default_rng(0))
        assert type(policy) is registry.kind_of(method).policy_type
    with pytest.raises(ConfigError, match="method"):
        registry.kind_of("UCB")
    with pytest.raises(ConfigError, match="param"):
        registry.policy_config("LinUCB", lin, 3.0)
    with pytest.raises(ConfigError, match="w"):
        registry.policy_config("LinUCB-QG", lin, None)
    with pytest.raises(ConfigError, match="policy"):
        registry.make_policy("LinUCB-QG", lin, 6, 4)
    with pytest.raises(ValueError, match="already registered"):
        registry.register(registry.kind_of("LinUCB"))


def test_the_bandit_library_runs_without_the_simulator_package():
    """learning.bandits imports nothing from ``manipulation``: with that package made
    unimportable, every registered policy still builds and acts, and a bad config raises
    the library's own error."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['manipulation'] = None\n"
        "import numpy as np\n"
        "from learning.bandits.registry import kind_of, methods, make_policy, policy_config\n"
        "from learning.bandits.config import LinUCBConfig\n"
        "from learning.bandits.errors import PolicyConfigError\n"
        "from learning.bandits.policy import StepInfo\n"
        "rng = np.random.default_rng(0)\n"
        "for m in methods():\n"
        "    param = None if kind_of(m).param is None else 0.5\n"
        "    p = make_policy(m, policy_config(m, LinUCBConfig(), param), 6, 4, rng)\n"
        "    a = p.decide(np.ones(4), StepInfo(query_cost=0.1))\n"
        "    p.update(np.ones(4), 0, 1.0)\n"
        "try:\n"
        "    LinUCBConfig(alpha=-1)\n"
        "except PolicyConfigError as e:\n"
        "    print('ok', e.field)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok LinUCBConfig.alpha"


def _policy(kind: str, rng):
    lin = LinUCBConfig(alpha=0.5, lam=1.0, dense_after=4)
    if kind == "LinUCB":
        return LinUCB(lin, 6, 3, rng)
    if kind == "Exp-Decay":
        return ExpDecay(ExpDecayConfig(c=0.3, linucb=lin), 6, 3, rng)
    return LinUCBQueryGap(QueryGapConfig(w=0.5, linucb=lin), 6, 3, rng)


@pytest.mark.parametrize("kind", ["LinUCB", "Exp-Decay", "LinUCB-QG"])
def test_a_likely_decision_predicts_decide_and_changes_nothing(kind):
    """likely_decision(x, step) is what decide(x, step) returns at the same state, and a
    policy asked for it between its steps decides, draws and learns exactly as one that is
    not (the online loop's speculative trials ask it before every update)."""
    data = np.random.default_rng(3)
    steps = [
        (data.normal(size=3), StepInfo(t=t, item_index=t // 3, first_trial=t % 3 == 0,
                                       query_cost=0.05 * (t % 4)), int(data.integers(6)),
         float(data.random() < 0.5))
        for t in range(40)
    ]  # fmt: skip
    asked, plain = _policy(kind, np.random.default_rng(7)), _policy(kind, np.random.default_rng(7))
    guesses, decisions = [], []
    for x, info, action, reward in steps:
        guesses.append(asked.likely_decision(x, info))
        asked.likely_decision(x)  # the robot's own action (a skipped query), also a guess
        got = asked.decide(x, info)
        decisions.append(got)
        assert plain.decide(x, info) == got
        asked.update(x, action, reward)
        plain.update(x, action, reward)
    assert guesses == decisions
    a, b = asked.state_dict(), plain.state_dict()
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert getattr(asked, "last_gap", 0.0) == getattr(plain, "last_gap", 0.0)
