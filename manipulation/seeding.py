"""Explicit, named random streams derived from one integer seed.

Every random choice in a trial draws from a stream named for its purpose, so adding a new
random choice never shifts the numbers an old one sees. Streams are
``numpy.random.Generator`` objects from ``SeedSequence(seed, spawn_key=(k,))``.
"""

from __future__ import annotations

import hashlib

import numpy as np

# Fixed stream indices: append new names, never reorder (that would change old results).
# (Indices 3-5 were "sim", "bandit", "human", never used: the learning side's streams are
# learning/seeds.py. A new simulator stream takes index 3.)
STREAMS = ("food_params", "food_pose", "perception")


def stream(seed: int, name: str) -> np.random.Generator:
    """The generator for stream ``name`` of trial seed ``seed``."""
    if name not in STREAMS:
        raise ValueError(f"unknown random stream {name!r}; known: {', '.join(STREAMS)}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.default_rng(
        np.random.SeedSequence(int(seed), spawn_key=(STREAMS.index(name),))
    )


def hashed_seed(text: str) -> int:
    """A 63-bit trial seed from a text naming the trial: the first 8 bytes of its SHA-256.

    Used where a seed must depend on what a trial is, not on how many came before it (the
    dataset grid's cells, the online loop's steps)."""
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") & (2**63 - 1)
