"""Context extraction (eval mode, so a trial's features do not depend on its batch) and
saving/loading the trained weights with their metadata."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from learning.features.files import metadata_path, read_metadata
from learning.features.network import FeatureConfig, SPANet
from learning.features.training import Inputs, fixed_threads
from manipulation.errors import BitesimError


def extract(model: SPANet, data: Inputs, batch_size: int = 256,
            threads: int | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Contexts (N, d) float32 (the second fully connected layer after BatchNorm and ReLU)
    and the success probabilities (N, 6) float32 of every row of ``data``."""
    threads = model.config.threads if threads is None else threads
    was_training = model.training
    model.eval()
    n, d = len(data), model.config.dim
    contexts = np.empty((n, d), dtype=np.float32)
    probs = np.empty((n, model.head.out_features), dtype=np.float32)
    # Threads fixed, deterministic algorithms not needed: the CPU kernels of this forward
    # pass give the same contexts bit for bit with and without them (checked on 96 shipped
    # observations against data/bandit/contexts.npy, and by tests/test_features.py).
    with fixed_threads(threads), torch.inference_mode():
        for start in range(0, n, batch_size):
            sl = slice(start, start + batch_size)
            x = model.features(data.images(sl), data.scene[sl])
            contexts[sl] = x.numpy()
            probs[sl] = torch.sigmoid(model.head(x)).numpy()
    model.train(was_training)
    return contexts, probs


def save_weights(path: Path, model: SPANet, metadata: dict) -> tuple[Path, Path]:
    """The state_dict to ``path`` and ``{"config": ..., **metadata}`` as JSON beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(model.state_dict(), path)
    meta = {"config": model.config.to_dict(), **metadata}
    meta_path = metadata_path(path)
    meta_path.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return path, meta_path


def load_weights(path: Path) -> tuple[SPANet, dict]:
    """A network from a state_dict and its metadata file (which holds the config)."""
    path = Path(path)
    meta = read_metadata(path)
    try:
        config = FeatureConfig.from_dict(meta["config"])
    except (ValueError, KeyError, TypeError) as err:
        meta_path = metadata_path(path)
        raise BitesimError(f"{meta_path}: not a feature-network metadata file ({err})") from err
    model = SPANet(config)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        model.load_state_dict(state)
    except Exception as err:  # torch raises several kinds for a bad or mismatched file
        raise BitesimError(f"{path}: cannot load these weights ({err})".splitlines()[0]) from err
    model.eval()
    return model, meta
