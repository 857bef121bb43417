"""Supervised training of the SPANet-style network on per-trial labels.

Each trial row has one action and its outcome, so the loss is masked: only the output of
the action taken is compared with the label (smooth-L1, as the original, on the label
clipped to ``config.clip``); the other five outputs get no gradient from that row.

Deterministic given ``config.seed`` on CPU: the weights are initialised and the data
shuffled from that seed only, torch's deterministic algorithms are on and the thread count
is fixed while training (all three restored afterwards).
"""

from __future__ import annotations

import contextlib
import hashlib
import time
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from learning.features.network import FeatureConfig, SPANet, as_input


@dataclass
class Inputs:
    """Preprocessed observations of some trials, rows aligned: see network.preprocess."""

    rgb: torch.Tensor  # (N, 3, S, S) uint8
    depth: torch.Tensor | None  # (N, 1, S, S) float16, None for RGB only
    scene: torch.Tensor  # (N,) int64 scene index
    action: torch.Tensor  # (N,) int64 action index
    success: torch.Tensor  # (N,) float32 0/1

    def __len__(self) -> int:
        return int(self.scene.shape[0])

    def subset(self, rows) -> Inputs:
        rows = torch.as_tensor(np.asarray(rows, dtype=np.int64))
        pick = lambda t: None if t is None else t.index_select(0, rows)  # noqa: E731
        return Inputs(*(pick(t) for t in (self.rgb, self.depth, self.scene, self.action,
                                           self.success)))  # fmt: skip

    def images(self, rows: torch.Tensor | slice) -> torch.Tensor:
        return as_input(self.rgb[rows], None if self.depth is None else self.depth[rows])


@dataclass
class TrainResult:
    model: SPANet
    curve: list[dict] = field(default_factory=list)  # per epoch: loss, holdout_loss, seconds
    seconds: float = 0.0


def holdout_mask(trial_ids, fraction: float, seed: int = 0) -> np.ndarray:
    """True for the held-out trials: a seeded hash of each trial id, so the split of a trial
    does not depend on which other trials are in the table."""
    out = np.empty(len(trial_ids), dtype=bool)
    for i, tid in enumerate(trial_ids):
        h = hashlib.sha256(f"bitesim-features-holdout/{seed}/{tid}".encode()).digest()
        out[i] = int.from_bytes(h[:8], "big") / 2.0**64 < fraction
    return out


def masked_loss(probs: torch.Tensor, action: torch.Tensor, success: torch.Tensor,
                clip: tuple[float, float]) -> torch.Tensor:  # fmt: skip
    """Smooth-L1 between each row's taken-action probability and its clipped label."""
    taken = probs.gather(1, action[:, None]).squeeze(1)
    return nn.functional.smooth_l1_loss(taken, success.clamp(clip[0], clip[1]))


@contextlib.contextmanager
def fixed_threads(threads: int):
    """torch's intra-op thread count fixed inside (the contexts depend on it); restored on
    exit."""
    old_threads = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(old_threads)


@contextlib.contextmanager
def deterministic(threads: int):
    """Deterministic algorithms and a fixed thread count inside (training); restored on
    exit. Turning the algorithms on imports torch's compiler stack (sympy and dynamo: ~5 s
    and tens of MB in a fresh process), so inference, whose CPU kernels are deterministic
    without it, fixes only the threads (:func:`fixed_threads`)."""
    old_det = torch.are_deterministic_algorithms_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        with fixed_threads(threads):
            yield
    finally:
        torch.use_deterministic_algorithms(old_det)


def evaluate_loss(model: SPANet, data: Inputs, config: FeatureConfig,
                  batch_size: int = 256) -> float:  # fmt: skip
    """Mean masked loss in eval mode (BatchNorm running statistics)."""
    was_training = model.training
    model.eval()
    total = 0.0
    with torch.inference_mode():
        for start in range(0, len(data), batch_size):
            sl = slice(start, start + batch_size)
            probs = model(data.images(sl), data.scene[sl])
            n = probs.shape[0]
            total += float(masked_loss(probs, data.action[sl], data.success[sl], config.clip)) * n
    model.train(was_training)
    return total / max(len(data), 1)


def train_network(
    train: Inputs,
    config: FeatureConfig,
    holdout: Inputs | None = None,
    progress=None,
) -> TrainResult:
    """Train a fresh network on ``train``; ``holdout`` (if any) is scored after each epoch
    for the training curve. ``progress(epoch, record)`` is called after each epoch."""
    if len(train) < 2:
        from manipulation.errors import BitesimError

        raise BitesimError(f"need at least 2 training trials, got {len(train)}")
    with deterministic(config.threads), torch.random.fork_rng(devices=[]):
        torch.manual_seed(config.seed)
        model = SPANet(config)
        model.train()
        opt = torch.optim.Adam(
            model.parameters(), lr=config.lr, weight_decay=config.weight_decay, fused=True
        )
        steps_per_epoch = _n_batches(len(train), config.batch_size)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(
            opt, T_max=config.epochs * steps_per_epoch
        )
        order_rng = torch.Generator().manual_seed(config.seed)
        curve = []
        t_start = time.perf_counter()
        for epoch in range(config.epochs):
            t0 = time.perf_counter()
            perm = torch.randperm(len(train), generator=order_rng)
            total, seen = 0.0, 0
            for b in range(steps_per_epoch):
                rows = perm[b * config.batch_size : (b + 1) * config.batch_size]
                images = shift_batch(train.images(rows), config.shift_px, order_rng)
                probs = model(images, train.scene[rows])
                loss = masked_loss(probs, train.action[rows], train.success[rows], config.clip)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                sched.step()
                total += float(loss.detach()) * len(rows)
                seen += len(rows)
            record = {"epoch": epoch + 1, "loss": total / seen}
            if holdout is not None and len(holdout):
                record["holdout_loss"] = evaluate_loss(model, holdout, config)
            record["seconds"] = time.perf_counter() - t0
            curve.append(record)
            if progress is not None:
                progress(epoch + 1, record)
        seconds = time.perf_counter() - t_start
    model.eval()
    return TrainResult(model=model, curve=curve, seconds=seconds)


def shift_batch(x: torch.Tensor, max_shift: int, generator: torch.Generator) -> torch.Tensor:
    """Each image translated by a random (dy, dx) in [-max_shift, max_shift]^2, the border
    replicated (the crop is centred on the food only up to the perception error anyway)."""
    if max_shift == 0:
        return x
    B, _, H, W = x.shape
    m = max_shift
    padded = nn.functional.pad(x, (m, m, m, m), mode="replicate")
    offsets = torch.randint(0, 2 * m + 1, (B, 2), generator=generator).tolist()
    return torch.stack([padded[i, :, dy : dy + H, dx : dx + W] for i, (dy, dx) in
                        enumerate(offsets)])  # fmt: skip


def _n_batches(n: int, batch_size: int) -> int:
    """Batches per epoch; a last batch of a single row is dropped (BatchNorm needs 2)."""
    full, rest = divmod(n, batch_size)
    return full + (1 if rest >= 2 else 0)
