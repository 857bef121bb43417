"""SPANet-style context features (issue #7) on a tiny synthetic image dataset (no Drake):
determinism, outputs, the masked loss, the checks and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from learning.bandit_data import load_trials
from learning.cli import main
from learning.features import checks
from learning.features.extract import extract, load_weights, save_weights
from learning.features.network import FeatureConfig, SPANet, as_input, preprocess
from learning.features.pipeline import (
    EMPTY_DP_RULE,
    compute_features,
    default_train_foods,
    load_inputs,
    resolve_train_foods,
)
from learning.features.synthetic import write_synthetic_dataset
from learning.features.training import (
    Inputs,
    holdout_mask,
    masked_loss,
    shift_batch,
    train_network,
)
from manipulation.dataset import load_dataset
from manipulation.errors import BitesimError, ConfigError

# Small enough to train in a fraction of a second (one thread: on tiny tensors a second
# OpenMP thread only adds synchronisation, badly so when the other core is busy).
TINY = dict(
    dim=64, channels=(8, 16, 32, 64), epochs=15, batch_size=32, lr=3e-3, image_size=48, threads=1
)


@pytest.fixture(scope="module")
def dataset_dir(tmp_path_factory):
    return write_synthetic_dataset(tmp_path_factory.mktemp("synthetic"), n_foods=4, trials=8)


@pytest.fixture(scope="module")
def tiny_run(dataset_dir):
    return compute_features(dataset_dir, FeatureConfig(**TINY))


def test_default_network_shape():
    config = FeatureConfig()
    assert (config.dim, config.image_size, config.in_channels, config.clip) == (
        2048, 144, 4, (0.01, 0.99),
    )  # fmt: skip
    net = SPANet(config).eval()
    x = torch.zeros(2, 4, 144, 144)
    assert net.trunk(x).shape == (2, 256, 9, 9)
    with torch.inference_mode():
        feats = net.features(x, torch.tensor([0, 2]))
        assert feats.shape == (2, 2048)
        assert net(x, torch.tensor([0, 2])).shape == (2, 6)


def test_config_validation():
    with pytest.raises(ConfigError, match="dim"):
        FeatureConfig(dim=0)
    with pytest.raises(ConfigError, match="image_size"):
        FeatureConfig(image_size=100)
    with pytest.raises(ConfigError):
        FeatureConfig.from_dict({"dim": 8, "bogus": 1})
    c = FeatureConfig(**TINY)
    assert FeatureConfig.from_dict(json.loads(json.dumps(c.to_dict()))) == c


def test_preprocess_depth_relative_to_median_nan_zero():
    config = FeatureConfig(image_size=16)
    rgb = np.zeros((1, 16, 16, 3), np.uint8)
    depth = np.full((1, 16, 16), 0.30, np.float32)
    depth[0, 0, 0] = np.nan
    depth[0, 1, 1] = 0.29  # 1 cm closer than the median
    depth[0, 2, 2] = 0.0  # far beyond the clip
    rgb_t, depth_t = preprocess(rgb, depth, config)
    d = depth_t.float().numpy()[0, 0]
    assert d[0, 0] == 0 and d[5, 5] == 0
    assert d[1, 1] == pytest.approx(-0.01 / config.depth_scale_m, abs=1e-3)
    assert d[2, 2] == -config.depth_clip
    assert as_input(rgb_t, depth_t).shape == (1, 4, 16, 16)
    rgb_only = FeatureConfig(image_size=16, use_depth=False)
    r, none = preprocess(rgb, depth, rgb_only)
    assert none is None and as_input(r, none).shape == (1, 3, 16, 16)


def test_holdout_mask_is_a_per_trial_hash():
    ids = [f"isolated/apple/VS-0/{k}" for k in range(2000)]
    mask = holdout_mask(ids, 0.2)
    assert 0.17 < mask.mean() < 0.23
    assert np.array_equal(holdout_mask(ids[::-1], 0.2), mask[::-1])  # independent of order
    assert not np.array_equal(holdout_mask(ids, 0.2, seed=1), mask)


def test_masked_loss_trains_only_the_taken_action():
    torch.manual_seed(0)
    net = SPANet(FeatureConfig(**TINY)).train()
    x = torch.randn(8, 4, 48, 48)
    action = torch.full((8,), 2, dtype=torch.int64)
    probs = net(x, torch.zeros(8, dtype=torch.int64))
    loss = masked_loss(probs, action, torch.ones(8), (0.01, 0.99))
    loss.backward()
    w, b = net.head.weight.grad, net.head.bias.grad
    assert torch.count_nonzero(w[2]) > 0 and b[2] != 0
    others = [a for a in range(6) if a != 2]
    assert torch.count_nonzero(w[others]) == 0 and torch.count_nonzero(b[others]) == 0


def test_shift_batch():
    x = torch.arange(2 * 1 * 6 * 6, dtype=torch.float32).reshape(2, 1, 6, 6)
    gen = torch.Generator().manual_seed(0)
    assert shift_batch(x, 0, gen) is x
    y = shift_batch(x, 2, gen)
    assert y.shape == x.shape
    assert torch.equal(y, shift_batch(x, 2, torch.Generator().manual_seed(0)))


def test_masked_loss_clips_targets():
    probs = torch.tensor([[0.99, 0.5], [0.01, 0.5]])
    loss = masked_loss(probs, torch.tensor([0, 0]), torch.tensor([1.0, 0.0]), (0.01, 0.99))
    assert float(loss) == pytest.approx(0.0, abs=1e-12)


def test_default_train_foods_are_d_p(dataset_dir):
    table = load_dataset(dataset_dir).trials
    # synthetic.py: even foods have a TA/TV best action, odd ones a VS best action
    foods, rule = default_train_foods(table)
    assert foods == ("banana", "grape") and rule.startswith("D_p")
    everything = ("banana", "grape", "honeydew", "spinach")
    assert resolve_train_foods(table, ["all"])[0] == everything
    with pytest.raises(ConfigError, match="--train-foods"):
        resolve_train_foods(table, ["pizza"])


def test_empty_d_p_trains_on_every_food(dataset_dir):
    table = load_dataset(dataset_dir).trials.copy()
    vs = table["action"].astype(str).str.startswith("VS")
    table["success"] = vs  # VS best for every food: D_p is empty
    foods, rule = default_train_foods(table)
    assert foods == ("banana", "grape", "honeydew", "spinach")
    assert rule == EMPTY_DP_RULE


def test_training_is_deterministic(dataset_dir):
    # dropout and shifts on, so their random draws are covered too
    config = FeatureConfig(**{**TINY, "epochs": 2, "dropout": 0.2, "shift_px": 2})
    data = load_inputs(load_dataset(dataset_dir), config)
    rows = np.arange(0, len(data), 3)
    a = train_network(data.subset(rows), config)
    b = train_network(data.subset(rows), config)
    sa, sb = a.model.state_dict(), b.model.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert [r["loss"] for r in a.curve] == [r["loss"] for r in b.curve]
    assert np.array_equal(extract(a.model, data)[0], extract(b.model, data)[0])
    c = train_network(data.subset(rows), FeatureConfig(**{**config.to_dict(), "seed": 1}))
    assert not torch.equal(c.model.head.weight, a.model.head.weight)


def test_contexts_shape_dtype_and_batch_independence(tiny_run, dataset_dir):
    n = len(tiny_run.trials)
    assert tiny_run.contexts.shape == (n, 64) and tiny_run.contexts.dtype == np.float32
    assert np.all(tiny_run.contexts >= 0) and np.all(np.isfinite(tiny_run.contexts))
    assert tiny_run.probabilities.shape == (n, 6)
    assert np.all((tiny_run.probabilities > 0) & (tiny_run.probabilities < 1))
    # eval mode: a trial's features do not depend on the batch it is extracted in
    data = load_inputs(load_dataset(dataset_dir), tiny_run.config)
    one, _ = extract(tiny_run.model, data.subset([5]), batch_size=1)
    np.testing.assert_allclose(one[0], tiny_run.contexts[5], rtol=1e-4, atol=1e-5)


def test_contexts_need_no_deterministic_algorithms(tiny_run, dataset_dir):
    """extract fixes the threads only (turning torch's deterministic algorithms on imports
    its compiler stack, seconds in every fresh process); with them on, the contexts and
    probabilities are the same bit for bit."""
    data = load_inputs(load_dataset(dataset_dir), tiny_run.config)
    plain = extract(tiny_run.model, data)
    assert not torch.are_deterministic_algorithms_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        strict = extract(tiny_run.model, data)
    finally:
        torch.use_deterministic_algorithms(False)
    assert all(np.array_equal(a, b) for a, b in zip(plain, strict, strict=True))


def test_network_beats_food_mean_and_contexts_beat_pixels(tiny_run):
    ch = tiny_run.checks
    assert ch["n_train"] > 0 and ch["n_holdout"] > 0 and ch["n_new"] > 0
    held = ch["holdout"]
    assert held["mae_network"] < held["mae_food_mean"]
    r_ctx, r_pix = held["ridge_contexts"], held["ridge_pixels"]
    assert r_ctx["r2_pooled"] > 0.3
    assert r_ctx["r2_pooled"] > r_pix["r2_pooled"] + 0.2
    assert r_ctx["r2_mean"] > r_pix["r2_mean"]
    assert set(ch["new_foods"]["foods"]) == {"honeydew", "spinach"}


def test_weights_round_trip(tiny_run, tmp_path, dataset_dir):
    path, meta_path = save_weights(tmp_path / "w.pt", tiny_run.model, {"note": "x"})
    model, meta = load_weights(path)
    assert meta["note"] == "x" and model.config == tiny_run.config
    data = load_inputs(load_dataset(dataset_dir), tiny_run.config)
    assert np.array_equal(extract(model, data)[0], tiny_run.contexts)
    meta_path.write_text("{}")
    with pytest.raises(BitesimError, match="metadata"):
        load_weights(path)


def test_ridge_recovers_a_linear_target():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 20))
    y = X @ rng.normal(size=20) + 0.1 * rng.normal(size=300)
    a = np.zeros(300, dtype=int)
    r = checks.ridge_realisability(X[:200], a[:200], y[:200], X[200:], a[200:], y[200:])
    assert r["r2_per_action"][0] > 0.95 and np.isnan(r["r2_per_action"][1])
    pred = checks.food_mean_baseline([0, 0, 1], [0, 0, 0], [1, 0, 1], [0, 1, 2], [0, 0, 0])
    assert pred.tolist() == [0.5, 1.0, 2 / 3]


def test_cli_trains_writes_and_reloads(dataset_dir, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["features", "--dataset", str(dataset_dir), "--out", str(out)]
    assert main([*args, "--dim", "32", "--epochs", "1", "--seed", "3", "--threads", "1"]) == 0
    for name in ("contexts.npy", "success_probabilities.npy", "trials.parquet", "spanet.pt",
                 "spanet.json", "training_curve.png", "features_report.md"):  # fmt: skip
        assert (out / name).is_file(), name
    contexts = np.load(out / "contexts.npy")
    assert contexts.shape == (576, 32) and contexts.dtype == np.float32
    meta = json.loads((out / "spanet.json").read_text())
    assert meta["config"]["dim"] == 32 and meta["train_foods"] == ["banana", "grape"]
    assert len(meta["curve"]) == 1 and len(meta["dataset_manifest_sha256"]) == 64
    bandit = load_trials(out / "trials.parquet", out / "contexts.npy")
    assert bandit.dim == 32 and bandit.n_rows == 576
    assert "per-food-type mean" in capsys.readouterr().out
    again = tmp_path / "again"
    weights = ["--weights", str(out / "spanet.pt"), "--threads", "1"]
    assert main(["features", "--dataset", str(dataset_dir), "--out", str(again), *weights]) == 0
    assert np.array_equal(np.load(again / "contexts.npy"), contexts)
    assert "Weights loaded" in (again / "features_report.md").read_text()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--dim", "0"], "dim: got 0"),
        (["--epochs", "-1"], "epochs"),
        (["--train-foods", "pizza"], "--train-foods: got 'pizza'"),
        (["--weights", "nowhere.pt"], "no such file"),
        (["--weights", "nowhere.pt", "--epochs", "3"], "not allowed with --weights"),
    ],
)
def test_cli_bad_input_exits_2(dataset_dir, tmp_path, capsys, extra, message):
    argv = ["features", "--dataset", str(dataset_dir), "--out", str(tmp_path), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_cli_not_a_dataset_exits_2(tmp_path, capsys):
    assert main(["features", "--dataset", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not a dataset" in err and len(err.splitlines()) == 1


def test_inputs_subset_keeps_alignment(dataset_dir):
    config = FeatureConfig(**TINY)
    data = load_inputs(load_dataset(dataset_dir), config)
    sub = data.subset([3, 1])
    assert isinstance(sub, Inputs) and len(sub) == 2
    assert torch.equal(sub.rgb[0], data.rgb[3]) and sub.action[1] == data.action[1]
