"""The learning side's named random streams, one place for every spawn key.

Each stream is ``numpy.random.SeedSequence(seed, spawn_key=(KEY, *index))`` for the key
below, so two uses never share numbers and the same seed gives the same numbers. The keys
are the ones the code has always used: renaming a stream changes nothing, changing a key
would change every table (the simulator's own streams are ``manipulation.seeding``).
"""

from __future__ import annotations

import numpy as np

STREAM_KEYS = {
    "episode_plan": 0,  # the offline episode's item order (learning.experiment)
    "policy": 1,  # a policy's own randomness (Exp-Decay's exploration), per policy seed
    "online_plan": 3,  # the online episode's items, scenes and trial seeds
    "real_table_contexts": 7,  # the real table's synthetic linear contexts
}


def generator(seed: int, stream: str, *index: int) -> np.random.Generator:
    """The Generator of ``stream`` for ``seed`` (and the stream's ``index``, if any)."""
    if stream not in STREAM_KEYS:
        raise ValueError(f"unknown random stream {stream!r}; known: {', '.join(STREAM_KEYS)}")
    key = (STREAM_KEYS[stream], *(int(i) for i in index))
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=key))
