"""Policy checkpoints: state_dict -> npz -> load_state_dict continues bit for bit."""

from __future__ import annotations

import io

import numpy as np
import pytest

from learning.bandits import (
    QUERY,
    ExpDecay,
    ExpDecayConfig,
    LinUCB,
    LinUCBConfig,
    LinUCBQueryGap,
    QueryGapConfig,
    StepInfo,
)

N_ACTIONS, DIM, STEPS, CUT = 4, 6, 40, 17


def make(kind: str, lin: LinUCBConfig, seed: int):
    rng = np.random.default_rng(seed)
    if kind == "LinUCB":
        return LinUCB(lin, N_ACTIONS, DIM, rng)
    if kind == "Exp-Decay":
        return ExpDecay(ExpDecayConfig(c=0.1, linucb=lin), N_ACTIONS, DIM, rng)
    return LinUCBQueryGap(QueryGapConfig(w=5.0, linucb=lin), N_ACTIONS, DIM, rng)


def roundtrip(state: dict) -> dict:
    """Through an npz file without pickle, as the online checkpoint stores it."""
    buf = io.BytesIO()
    np.savez(buf, **state)
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def run(policy, xs, rewards, start, stop, log):
    for t in range(start, stop):
        # Coarse contexts (every 3rd one repeats) so that UCB ties happen and use the rng.
        x = xs[t]
        step = StepInfo(t=t, item_index=t // 3, first_trial=t % 3 == 0, query_cost=0.01)
        a = policy.decide(x, step)
        executed = 0 if a == QUERY else a
        policy.update(x, executed, rewards[t])
        log.append(a)


@pytest.mark.parametrize("kind", ["LinUCB", "Exp-Decay", "LinUCB-QG"])
@pytest.mark.parametrize(
    "lin",
    [
        LinUCBConfig(alpha=0.3, dense_after=None),  # low-rank, switches to dense at 2
        LinUCBConfig(alpha=0.3, dense_after=1000),  # low-rank throughout
        LinUCBConfig(alpha=0.3, dense_after=0),  # dense throughout
        LinUCBConfig(alpha=0.3, dense_after=0, dtype="float32", bias=False),
    ],
    ids=["hybrid", "lowrank", "dense", "dense32"],
)
def test_resume_from_state_dict_is_bit_identical(kind, lin):
    rng = np.random.default_rng(3)
    xs = np.repeat(rng.integers(0, 2, size=(STEPS // 3 + 1, DIM)).astype(float), 3, axis=0)
    rewards = rng.random(STEPS)
    whole, log_whole = make(kind, lin, 11), []
    run(whole, xs, rewards, 0, STEPS, log_whole)

    first, log_cut = make(kind, lin, 11), []
    run(first, xs, rewards, 0, CUT, log_cut)
    state = roundtrip(first.state_dict())
    resumed = make(kind, lin, 999)  # another seed: the rng state must come from the file
    resumed.load_state_dict(state)
    run(resumed, xs, rewards, CUT, STEPS, log_cut)

    assert log_cut == log_whole
    a, b = whole.state_dict(), resumed.state_dict()
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    for arm_a, arm_b in zip(whole.model.arms, resumed.model.arms, strict=True):
        assert np.array_equal(arm_a.inverse(), arm_b.inverse())
    assert whole.rng.random() == resumed.rng.random()


def test_load_state_dict_refuses_another_shape_or_class():
    lin = LinUCBConfig()
    policy = LinUCB(lin, N_ACTIONS, DIM)
    state = policy.state_dict()
    with pytest.raises(ValueError):
        LinUCB(lin, N_ACTIONS, DIM + 1).load_state_dict(state)
    with pytest.raises(ValueError):
        LinUCBQueryGap(QueryGapConfig(w=1.0), N_ACTIONS, DIM).load_state_dict(state)
    with pytest.raises(ValueError):
        LinUCB(LinUCBConfig(lam=0.5), N_ACTIONS, DIM).load_state_dict(state)


@pytest.mark.parametrize("dense_after", [1000, 0], ids=["lowrank", "dense"])
def test_state_dict_without_copies_writes_the_same_checkpoint(dense_after):
    """``state_dict(copy=False)`` (the online checkpoint's) gives views of the model's own
    matrices, and the same npz bytes as the copies."""
    rng = np.random.default_rng(5)
    policy = make("LinUCB-QG", LinUCBConfig(alpha=0.3, dense_after=dense_after), 11)
    run(policy, rng.random((STEPS, DIM)), rng.random(STEPS), 0, STEPS, [])
    copied, views = policy.state_dict(), policy.state_dict(copy=False)
    assert copied.keys() == views.keys()
    files = []
    for state in (copied, views):
        buf = io.BytesIO()
        np.savez(buf, **state)
        files.append(buf.getvalue())
    assert files[0] == files[1]
    matrix = "model/arm0/dense" if dense_after == 0 else "model/arm0/M"
    before = views[matrix].copy()
    policy.update(rng.random(DIM), 0, 1.0)  # the views follow the model; the copies do not
    assert not np.array_equal(views[matrix], before)
    assert np.array_equal(copied[matrix], before)
