"""LinUCB's ridge model in dual form over a fixed set of contexts: the offline replay's fast
representation.

When every context a policy sees is a row of one dataset (the replay of
:mod:`learning.environment`), the ridge state of an action can be kept over the *indices*
of the rows it has observed, with the Gram matrix K = F F^T of the dataset's feature rows
F = [contexts, 1] computed once. With U the action's observed rows and r their rewards:

    A = lam I + U^T U,  M = (lam I_k + U U^T)^-1 = (lam I_k + K[rows, rows])^-1
    theta^T f = r^T M z,   f^T A^-1 f = (K[x, x] - z^T M z) / lam,   z = K[rows, x]

(Woodbury), exact in exact arithmetic and equal to :class:`learning.bandits.ridge.RidgeArm`
to rounding (``tests/test_bandits.py``). A step costs O(k^2) per action (k observations)
instead of O(d k): at d = 2048 and k ~ 200 a tenth of the memory traffic. M grows by
bordering, as in the low-rank ``RidgeArm``.

:class:`GramUCBModel` has :class:`~learning.bandits.linucb.LinearUCBModel`'s interface with
a row index in place of the context, so every policy runs on it unchanged.
"""

from __future__ import annotations

import copy

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from .config import LinUCBConfig
from .ridge import grow_inverse


def gram_matrix(contexts: np.ndarray, bias: bool) -> np.ndarray:
    """K = F F^T of the feature rows F = [contexts, 1] (without the 1 when not ``bias``)."""
    C = np.asarray(contexts, dtype=np.float64)
    K = C @ C.T
    if bias:
        K += 1.0
    return K


class GramArm:
    """The dual ridge state of one action over rows of a shared Gram matrix."""

    def __init__(self, gram: np.ndarray, lam: float, capacity: int = 64):
        self.gram = gram
        self.lam = float(lam)
        self.k = 0
        self._rows = np.empty(capacity, dtype=np.intp)
        self._r = np.empty(capacity)
        self._M = np.empty((capacity, capacity))
        self._weights = np.empty(capacity)  # M r
        self._cache_row = -1
        self._cache: tuple = ()

    def _reserve(self, capacity: int) -> None:
        k = self.k
        if capacity <= self._rows.size:
            return
        rows, r, w = np.empty(capacity, np.intp), np.empty(capacity), np.empty(capacity)
        M = np.empty((capacity, capacity))
        rows[:k], r[:k], w[:k] = self._rows[:k], self._r[:k], self._weights[:k]
        M[:k, :k] = self._M[:k, :k]
        self._rows, self._r, self._weights, self._M = rows, r, w, M

    def fit_batch(self, rows: np.ndarray, rewards: np.ndarray) -> None:
        """Fit a fresh arm on dataset rows with their rewards (one Cholesky solve)."""
        if self.k:
            raise ValueError("fit_batch needs a fresh arm")
        rows = np.asarray(rows, dtype=np.intp)
        n = rows.size
        if n == 0:
            return
        self._reserve(n)
        factor = cho_factor(self.lam * np.eye(n) + self.gram[np.ix_(rows, rows)])
        M = cho_solve(factor, np.eye(n))
        self._M[:n, :n] = (M + M.T) / 2
        self._rows[:n] = rows
        self._r[:n] = np.asarray(rewards, dtype=np.float64)
        self.k = n
        self._weights[:n] = self._M[:n, :n] @ self._r[:n]
        self._cache_row = -1

    def prepare(self, row: int) -> tuple[float, float]:
        """(theta^T f, f^T A^-1 f >= 0) for dataset row ``row``; caches what ``update``
        needs."""
        k = self.k
        kxx = self.gram[row, row]
        if k:
            z = self.gram[self._rows[:k], row]
            m = self._M[:k, :k] @ z
            mean = float(self._weights[:k] @ z)
            q = (kxx - float(z @ m)) / self.lam
        else:
            z = m = np.empty(0)
            mean, q = 0.0, kxx / self.lam
        self._cache_row, self._cache = row, (z, m, q)
        return mean, max(q, 0.0)

    def update(self, row: int, reward: float) -> None:
        """Add the observation (row, reward) by bordering M; no inversion."""
        if self._cache_row != row:
            self.prepare(row)
        z, m, q = self._cache
        k = self.k
        if k + 1 > self._rows.size:
            self._reserve(max(2 * self._rows.size, 8))
        M = self._M
        grow_inverse(M, k, m, self.lam * (1.0 + q))  # Schur complement lam + K[x,x] - z^T M z
        self._rows[k], self._r[k] = row, float(reward)
        self.k = k + 1
        self._weights[: k + 1] = M[: k + 1, : k + 1] @ self._r[: k + 1]
        self._cache_row = -1

    def copy(self, extra_capacity: int = 0) -> GramArm:
        new = GramArm(self.gram, self.lam, max(self.k + extra_capacity, 1))
        k = self.k
        new._rows[:k], new._r[:k] = self._rows[:k], self._r[:k]
        new._M[:k, :k], new._weights[:k] = self._M[:k, :k], self._weights[:k]
        new.k = k
        return new


class GramUCBModel:
    """LinearUCBModel's interface over dataset rows: ``scores(row)``, ``update(row, a, r)``,
    ``pretrain(rows, actions, rewards)``, ``copy``. ``dim`` is the context dimension."""

    def __init__(self, config: LinUCBConfig, n_actions: int, gram: np.ndarray, dim: int):
        if n_actions < 1:
            raise ValueError(f"need n_actions >= 1, got {n_actions}")
        self.config = config
        self.n_actions = int(n_actions)
        self.dim = int(dim)
        self.gram = gram
        self.arms = [GramArm(gram, config.lam) for _ in range(n_actions)]

    def scores(self, row: int) -> tuple[np.ndarray, np.ndarray]:
        """(theta_a^T f, b_a = sqrt(f^T A_a^-1 f)) for every action."""
        pairs = [arm.prepare(int(row)) for arm in self.arms]
        means = np.array([p[0] for p in pairs])
        widths = np.sqrt([p[1] for p in pairs])
        return means, widths

    def update(self, row: int, action: int, reward: float) -> None:
        self.arms[action].update(int(row), reward)

    def pretrain(self, rows: np.ndarray, actions: np.ndarray, rewards: np.ndarray) -> None:
        """Batch ridge fit of fresh arms on logged (row, action, reward) triples."""
        rows, actions = np.asarray(rows), np.asarray(actions)
        rewards = np.asarray(rewards, dtype=np.float64)
        for a, arm in enumerate(self.arms):
            mine = actions == a
            arm.fit_batch(rows[mine], rewards[mine])

    def copy(self, extra_capacity: int = 0) -> GramUCBModel:
        new = copy.copy(self)  # config, sizes and the shared Gram matrix
        new.arms = [arm.copy(extra_capacity) for arm in self.arms]
        return new
