"""LinUCB-QG: query when the confidence intervals of the two best actions overlap by more
than the (scaled) workload cost of asking now."""

from __future__ import annotations

import numpy as np

from .config import QueryGapConfig
from .linucb import LinUCB
from .policy import QUERY, StepInfo, argmax_random_ties


def query_gap(means: np.ndarray, widths: np.ndarray, alpha: float) -> tuple[float, int, int]:
    """(gap, a*, a-): a* = argmax mean (lowest index on ties), a- the runner-up by mean, and
    gap = (mean[a-] + alpha b[a-]) - (mean[a*] - alpha b[a*])."""
    order = np.argsort(-means, kind="stable")
    best, second = int(order[0]), int(order[1])
    gap = (means[second] + alpha * widths[second]) - (means[best] - alpha * widths[best])
    return float(gap), best, second


class LinUCBQueryGap(LinUCB):
    """Query if gap > w * c_CL(t) (``step.query_cost``); otherwise argmax UCB.

    ``last_gap`` and ``last_threshold`` hold the two sides of the latest decision (why it
    asked or not), NaN before the first."""

    def __init__(self, config: QueryGapConfig, n_actions: int, *args, **kwargs):
        """``LinUCB``'s arguments (n_actions, dim, rng, model), with this config."""
        if n_actions < 2:
            raise ValueError("LinUCB-QG needs at least 2 actions")
        super().__init__(config.linucb, n_actions, *args, **kwargs)
        self.gap_config = config
        self.last_gap = self.last_threshold = float("nan")

    def decide(self, x: np.ndarray, step: StepInfo) -> int:
        means, widths, ucb = self.ucb(x)
        gap, _, _ = query_gap(means, widths, self.config.alpha)
        self.last_gap, self.last_threshold = gap, self.gap_config.w * step.query_cost
        if gap > self.last_threshold:
            return QUERY
        return argmax_random_ties(ucb, self.rng, self.config.tie_tol)
