"""learning.shipped: the bandit data (weights, contexts) built once from a trial dataset,
reused while it matches the dataset's manifest, rebuilt when it does not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from learning import shipped
from learning.bandit_data import load_trials
from learning.features.network import FeatureConfig
from learning.features.synthetic import write_synthetic_dataset

TINY = dict(dim=16, channels=(4, 8, 8, 16), epochs=2, batch_size=32, image_size=48, threads=1)


@pytest.fixture(scope="module")
def dataset_dir(tmp_path_factory):
    return write_synthetic_dataset(tmp_path_factory.mktemp("synthetic"), n_foods=2, trials=4)


def test_the_shipped_paths_are_inside_the_repository():
    assert (
        shipped.DATASET_DIR.is_absolute()
        and shipped.DATASET_DIR.parent == shipped.BANDIT_DIR.parent
    )
    assert (shipped.ROOT / "learning" / "shipped.py").is_file()
    assert {p.parent for p in (shipped.TRIALS, shipped.CONTEXTS, shipped.WEIGHTS)} == {
        shipped.BANDIT_DIR
    }


def test_built_once_reused_and_rebuilt_for_another_dataset(dataset_dir, tmp_path):
    bandit = tmp_path / "bandit"
    assert "missing" in shipped.bandit_data_problem(dataset_dir, bandit)
    said: list[str] = []
    config = FeatureConfig(**TINY)
    shipped.ensure_bandit_data(dataset_dir, bandit, say=said.append, threads=1, config=config)
    assert shipped.bandit_data_problem(dataset_dir, bandit) is None
    assert any("training the network" in s for s in said)
    data = load_trials(bandit / "trials.parquet", bandit / "contexts.npy")
    assert data.dim == 16 and data.n_rows == len(np.load(bandit / "contexts.npy"))
    assert not list(tmp_path.glob(".bandit.tmp-*"))  # the build folder was renamed

    stamp = (bandit / "contexts.npy").stat().st_mtime_ns
    said.clear()
    shipped.ensure_bandit_data(dataset_dir, bandit, say=said.append, config=config)
    assert said == [] and (bandit / "contexts.npy").stat().st_mtime_ns == stamp

    meta = bandit / "spanet.json"
    record = json.loads(meta.read_text())
    meta.write_text(json.dumps({**record, "dataset_manifest_sha256": "0" * 64}))
    assert "another dataset" in shipped.bandit_data_problem(dataset_dir, bandit)
    shipped.ensure_bandit_data(dataset_dir, bandit, say=said.append, threads=1, config=config)
    assert shipped.bandit_data_problem(dataset_dir, bandit) is None
    rebuilt = np.load(bandit / "contexts.npy")
    assert np.array_equal(rebuilt, data.contexts)  # deterministic: the same contexts again


def test_no_dataset_is_reported(tmp_path):
    assert "no trial dataset" in shipped.bandit_data_problem(tmp_path / "none", tmp_path / "b")
