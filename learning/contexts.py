"""From an observation to a bandit context: the :class:`ContextFn` protocol and its two
implementations.

* :class:`NetworkContext` - the trained SPANet-style network of :mod:`learning.features`
  (``bitesim features`` writes ``data/bandit/spanet.pt`` + ``.json``): its penultimate layer,
  exactly as ``bitesim features`` computes the dataset's contexts (eval mode, the same
  preprocessing and thread count), so online contexts and the pretraining contexts of
  ``data/bandit/contexts.npy`` come from one function.
* :class:`PixelContext` - no training: the RGB-D crop averaged over 12 x 12 pixel blocks
  (RGB scaled to about [-2, 2], depth relative to the crop's median in units of 5 cm,
  clipped to +-4, no return -> 0), 12 x 12 x 4 = 576 numbers. The features report's
  pixel baseline, in numpy; the fallback while no trained network exists, and the cheap
  context of the tests.

A context function takes one observation (rgb H x W x 3 uint8, depth H x W float32 m with
NaN for no return, and the scene name) and returns a float64 vector of length ``dim``;
``batch`` does the same for N observations (for the pretraining rows of a dataset).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from learning.features.files import file_sha256, read_metadata
from manipulation.errors import BitesimError, ConfigError


@runtime_checkable
class ContextFn(Protocol):
    """observation -> context vector."""

    name: str  # a short description (printed, stored in checkpoints)
    dim: int

    def __call__(self, rgb: np.ndarray, depth: np.ndarray, scene: str) -> np.ndarray: ...

    def batch(self, rgb: np.ndarray, depth: np.ndarray, scenes) -> np.ndarray: ...

    def fingerprint(self) -> str:
        """Identifies the function (a checkpoint refuses to resume with another one)."""
        ...


class PixelContext:
    """Block-averaged RGB-D pixels (see the module docstring)."""

    def __init__(self, block: int = 12, depth_scale_m: float = 0.05, depth_clip: float = 4.0):
        if not isinstance(block, int) or block < 1:
            raise ConfigError("PixelContext.block", block, "a positive integer")
        self.block = block
        self.depth_scale_m = depth_scale_m
        self.depth_clip = depth_clip
        self.image_size = 144
        side = -(-self.image_size // block)  # ceil
        self.dim = 4 * side * side
        self.name = f"pixels ({block}x{block} blocks, d={self.dim})"

    def fingerprint(self) -> str:
        return f"pixels/{self.block}/{self.depth_scale_m}/{self.depth_clip}"

    def batch(self, rgb: np.ndarray, depth: np.ndarray, scenes=None) -> np.ndarray:
        n = len(rgb)
        if n > 256:  # bounded memory for a whole dataset
            parts = [self.batch(rgb[i : i + 256], depth[i : i + 256]) for i in range(0, n, 256)]
            return np.concatenate(parts)
        rgb = np.asarray(rgb)
        if rgb.ndim != 4 or rgb.shape[3] != 3 or rgb.dtype != np.uint8:
            raise BitesimError(f"observations must be uint8 (N, H, W, 3), got {rgb.shape}")
        n, h, w, _ = rgb.shape
        if (h, w) != (self.image_size, self.image_size):
            raise BitesimError(f"observations must be {self.image_size} px, got {h}x{w}")
        x = (rgb.astype(np.float32) - 127.5) / 64.0
        d = np.asarray(depth, dtype=np.float32).reshape(n, -1)
        with warnings.catch_warnings():  # an all-NaN crop has no median: all zeros
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nan_to_num(np.nanmedian(d, axis=1))
        rel = (d - median[:, None]) / np.float32(self.depth_scale_m)
        rel = np.clip(np.nan_to_num(rel, nan=0.0), -self.depth_clip, self.depth_clip)
        x = np.concatenate([x, rel.reshape(n, h, w, 1)], axis=3)
        b = self.block
        side = -(-h // b)
        pad = side * b - h
        if pad:  # partial blocks at the edge average what they have (ceil mode)
            x = np.pad(x, ((0, 0), (0, pad), (0, pad), (0, 0)), constant_values=np.nan)
        blocks = x.reshape(n, side, b, side, b, 4)
        pooled = np.nanmean(blocks, axis=(2, 4))  # (n, side, side, 4)
        return pooled.transpose(0, 3, 1, 2).reshape(n, -1).astype(np.float64)

    def __call__(self, rgb: np.ndarray, depth: np.ndarray, scene: str = "") -> np.ndarray:
        return self.batch(np.asarray(rgb)[None], np.asarray(depth)[None])[0]


class NetworkContext:
    """The trained network's contexts (weights file + its ``.json`` metadata beside).

    ``scene_index`` maps scene names to the network's scene input, as in the trial table the
    network was trained on (its ``scene_index`` column; :func:`scene_index_of`); the default
    is the order ``manipulation.dataset`` writes (``scene_names()``).

    The weights load on first use (or :meth:`load`), so a process that only needs the
    function's ``dim`` and fingerprint (the online loop's learner, whose contexts come from
    the simulation process) never holds the network or imports torch; a pickled copy carries
    the file's path, not the network, and loads it where it is used."""

    def __init__(
        self, weights: str | Path, threads: int | None = None, scene_index: dict | None = None
    ):
        self.weights = Path(weights)
        self.meta = read_metadata(self.weights)
        config = self.meta["config"]
        self.threads = int(config["threads"]) if threads is None else threads
        self.dim = int(config["dim"])
        self.image_size = int(config["image_size"])
        self.name = f"network {self.weights} (d={self.dim})"
        if scene_index is None:
            from manipulation.scene_spec import scene_names

            scene_index = {s: i for i, s in enumerate(scene_names())}
        self.scene_index = {str(k): int(v) for k, v in scene_index.items()}
        self._sha = file_sha256(self.weights)[:16]
        self._model = None

    @property
    def model(self):
        """The network (loaded from ``weights`` on first use)."""
        if self._model is None:
            from learning.features.extract import load_weights

            self._model, _ = load_weights(self.weights)
        return self._model

    @property
    def config(self):
        """The network's :class:`~learning.features.network.FeatureConfig`."""
        return self.model.config

    def load(self) -> NetworkContext:
        """Load the network now (a bad weights file fails here, not at the first context)."""
        _ = self.model
        return self

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_model": None}

    def fingerprint(self) -> str:
        scenes = ",".join(f"{k}={v}" for k, v in sorted(self.scene_index.items()))
        return f"network/{self._sha}/{scenes}"

    def _scene_indices(self, scenes) -> np.ndarray:
        out = []
        for s in scenes:
            if s not in self.scene_index:
                raise ConfigError("scene", s, sorted(self.scene_index))
            out.append(self.scene_index[s])
        return np.array(out, dtype=np.int64)

    def batch(self, rgb: np.ndarray, depth: np.ndarray, scenes) -> np.ndarray:
        import torch

        from learning.features.extract import extract
        from learning.features.network import preprocess
        from learning.features.training import Inputs

        rgb_t, depth_t = preprocess(rgb, depth if self.config.use_depth else None, self.config)
        n = rgb_t.shape[0]
        data = Inputs(
            rgb=rgb_t,
            depth=depth_t,
            scene=torch.from_numpy(self._scene_indices(scenes)),
            action=torch.zeros(n, dtype=torch.int64),
            success=torch.zeros(n, dtype=torch.float32),
        )
        contexts, _ = extract(self.model, data, threads=self.threads)
        return contexts.astype(np.float64)

    def __call__(self, rgb: np.ndarray, depth: np.ndarray, scene: str) -> np.ndarray:
        return self.batch(np.asarray(rgb)[None], np.asarray(depth)[None], [scene])[0]


def scene_index_of(trials) -> dict[str, int] | None:
    """scene -> scene_index of a trial table (None without that column or if ambiguous)."""
    if "scene_index" not in trials.columns:
        return None
    pairs = trials[["scene", "scene_index"]].drop_duplicates()
    if pairs["scene"].duplicated().any():
        return None
    return {str(s): int(i) for s, i in zip(pairs["scene"], pairs["scene_index"], strict=True)}


def context_function(
    kind: str, weights: str | Path | None = None, scene_index: dict | None = None
) -> ContextFn:
    """``"network"`` (needs ``weights``) or ``"pixels"``."""
    if kind == "pixels":
        return PixelContext()
    if kind == "network":
        if weights is None or not Path(weights).is_file():
            raise BitesimError(
                f"no trained network at {weights} (make it with `bitesim features`, or use "
                "--context pixels)"
            )
        return NetworkContext(weights, scene_index=scene_index)
    raise ConfigError("--context", kind, ("network", "pixels"))
