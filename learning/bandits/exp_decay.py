"""Exp-Decay ("Exp-Query"): the naive querying baseline that ignores workload."""

from __future__ import annotations

import math

import numpy as np

from .config import ExpDecayConfig
from .linucb import LinUCB
from .policy import QUERY, StepInfo


class ExpDecay(LinUCB):
    """On the first trial of the N-th item query with probability exp(-c N), else LinUCB.

    N = ``step.item_index`` (items seen before the current one; the first item has N = 0
    and is always queried). One uniform is drawn from ``rng`` on every first trial, whether
    or not it leads to a query, so the coin flips of a policy seed do not depend on the model.
    """

    def __init__(self, config: ExpDecayConfig, *args, **kwargs):
        """``LinUCB``'s arguments (n_actions, dim, rng, model), with this config."""
        super().__init__(config.linucb, *args, **kwargs)
        self.decay = config

    def query_probability(self, item_index: int) -> float:
        """exp(-c N)."""
        return math.exp(-self.decay.c * item_index)

    def decide(self, x: np.ndarray, step: StepInfo) -> int:
        if step.first_trial and self.rng.random() < self.query_probability(step.item_index):
            return QUERY
        return super().decide(x, step)
