"""Ridge regression state of one action, with exact rank-1 updates and no re-inversion.

A = lam I + sum_i x_i x_i^T,  b = sum_i r_i x_i,  theta = A^-1 b.

Two exact representations of A^-1 are used, chosen by the number k of observations:

* low-rank (Woodbury), while k < dense_after:
  A^-1 = (I - U^T M U) / lam with U (k x d) the observed contexts and
  M = (lam I_k + U U^T)^-1 (k x k), grown by bordering. x^T A^-1 x costs O(dk + k^2).
* dense: A^-1 (d x d, upper triangle only, column-major) with Sherman-Morrison updates
  A^-1 <- A^-1 - v v^T / (1 + x^T v), v = A^-1 x, via the symmetric BLAS kernels symv/syr
  (half the memory traffic of a full matrix). O(d^2).

The switch happens once, by forming the dense inverse from the Woodbury form (O(d^2 k)).
theta is kept explicitly and updated in O(d) per step from v:
theta <- theta + (r - theta.x) / (1 + q) * v, q = x^T A^-1 x.

``prepare(x)`` computes q and caches the intermediates; a following ``update`` with the same
array object reuses them, so a decide + update step touches each matrix once.
"""

from __future__ import annotations

import copy

import numpy as np
from scipy.linalg import blas, cho_factor, cho_solve

_SYMV = {np.float64: blas.dsymv, np.float32: blas.ssymv}
_SYR = {np.float64: blas.dsyr, np.float32: blas.ssyr}


def grow_inverse(M: np.ndarray, k: int, m: np.ndarray, s: float) -> None:
    """Border the inverse ``M[:k, :k]`` of a symmetric matrix by one row and column, in place:
    ``m`` is the old inverse times the new off-diagonal column and ``s`` the Schur complement
    of the new diagonal entry (block inversion)."""
    if k:
        M[:k, :k] += np.outer(m, m) / s
        M[:k, k] = -m / s
        M[k, :k] = -m / s
    M[k, k] = 1.0 / s


class RidgeArm:
    """Ridge-regression state of a single action (see the module docstring)."""

    def __init__(self, dim: int, lam: float, dense_after: int, dtype=np.float64, capacity=64):
        self.dim = int(dim)
        self.lam = float(lam)
        self.dense_after = int(dense_after)
        self.dtype = np.dtype(dtype).type
        self.theta = np.zeros(self.dim)
        self.n_obs = 0
        self._U = np.empty((0, self.dim))  # low-rank: rows 0..k-1 are the observed contexts
        self._M = np.empty((0, 0))  # low-rank: (lam I + U U^T)^-1, top-left k x k used
        self._dense: np.ndarray | None = None  # dense: upper triangle of A^-1, Fortran order
        self._cache_x: np.ndarray | None = None
        self._cache: tuple = ()
        if self.dense_after == 0:
            self._make_dense()
        else:
            self._reserve(min(capacity, self.dense_after))

    # ----------------------------------------------------------------- representation
    @property
    def is_dense(self) -> bool:
        return self._dense is not None

    def _reserve(self, capacity: int) -> None:
        k = self.n_obs
        if capacity <= self._U.shape[0]:
            return
        U = np.empty((capacity, self.dim))
        U[:k] = self._U[:k]
        M = np.empty((capacity, capacity))
        M[:k, :k] = self._M[:k, :k]
        self._U, self._M = U, M

    def reserve(self, extra: int) -> None:
        """Room for ``extra`` more observations in the low-rank form, up to ``dense_after``
        (where the arm turns dense), allocated now: no update then reallocates, and the
        rows' pages are committed only as they are written."""
        if not self.is_dense:
            self._reserve(min(self.n_obs + max(int(extra), 0), self.dense_after))

    def _make_dense(self) -> None:
        k = self.n_obs
        inv = np.eye(self.dim) / self.lam
        if k:
            U = self._U[:k]
            inv -= U.T @ (self._M[:k, :k] @ U) / self.lam
        self._dense = np.asfortranarray(inv, dtype=self.dtype)
        self._U = np.empty((0, self.dim))
        self._M = np.empty((0, 0))
        self._cache_x = None

    def inverse(self) -> np.ndarray:
        """A^-1 as a full symmetric float64 matrix (for checks; O(d^2) memory)."""
        if self.is_dense:
            upper = np.triu(np.asarray(self._dense, dtype=np.float64))
            return upper + np.triu(upper, 1).T
        k = self.n_obs
        U = self._U[:k]
        return (np.eye(self.dim) - U.T @ (self._M[:k, :k] @ U)) / self.lam

    def nbytes(self) -> int:
        """Bytes of the arrays a decide + update step reads."""
        if self.is_dense:
            return self.dim * self.dim * self._dense.itemsize // 2
        k = self.n_obs
        return 8 * (k * self.dim + k * k)

    # ----------------------------------------------------------------- queries
    def prepare(self, x: np.ndarray) -> float:
        """q = x^T A^-1 x (>= 0); caches what ``update(x, .)`` needs."""
        if self.is_dense:
            xd = x.astype(self.dtype, copy=False)
            v = _SYMV[self.dtype](1.0, self._dense, xd, lower=0)
            q = float(np.dot(xd, v))
            self._cache = (v,)
        else:
            k = self.n_obs
            if k:
                z = self._U[:k] @ x
                m = self._M[:k, :k] @ z
                q = (float(x @ x) - float(z @ m)) / self.lam
            else:
                z = m = np.empty(0)
                q = float(x @ x) / self.lam
            self._cache = (z, m)
        self._cache_x = x
        return max(q, 0.0)

    def mean(self, x: np.ndarray) -> float:
        """theta^T x."""
        return float(self.theta @ x)

    # ----------------------------------------------------------------- updates
    def update(self, x: np.ndarray, reward: float) -> None:
        """Add the observation (x, reward): one rank-1 update, no inversion."""
        if self._cache_x is not x:
            self.prepare(x)
        if self.is_dense:
            (v,) = self._cache
            v = v.astype(np.float64)
            q = float(x @ v)
            _SYR[self.dtype](
                -1.0 / (1.0 + q), v.astype(self.dtype), a=self._dense, overwrite_a=1, lower=0
            )
        else:
            z, m = self._cache
            k = self.n_obs
            v = x - self._U[:k].T @ m if k else x.copy()
            v /= self.lam
            q = float(x @ v)
            if k + 1 > self._U.shape[0]:
                self._reserve(min(max(2 * self._U.shape[0], 8), max(self.dense_after, k + 1)))
            grow_inverse(self._M, k, m, self.lam * (1.0 + q))  # lam + x.x - z^T M z
            self._U[k] = x
        self.theta += (float(reward) - float(self.theta @ x)) / (1.0 + q) * v
        self.n_obs += 1
        self._cache_x = None
        if not self.is_dense and self.n_obs >= self.dense_after:
            self._make_dense()

    def fit_batch(self, X: np.ndarray, y: np.ndarray) -> None:
        """Fit a fresh arm on rows X (n x d) with rewards y in one batch solve.

        A pretraining step, not an online one: it factorises an n x n (or d x d when
        n >= dense_after) positive definite matrix once.
        """
        if self.n_obs:
            raise ValueError("fit_batch needs a fresh arm")
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        n = X.shape[0]
        if n == 0:
            return
        Xty = X.T @ y
        if n < self.dense_after:
            factor = cho_factor(self.lam * np.eye(n) + X @ X.T)
            M = cho_solve(factor, np.eye(n))
            self._reserve(n)
            self._U[:n] = X
            self._M[:n, :n] = (M + M.T) / 2
            self.n_obs = n
            self.theta = (Xty - X.T @ (M @ (X @ Xty))) / self.lam
        else:
            factor = cho_factor(self.lam * np.eye(self.dim) + X.T @ X)
            inv = cho_solve(factor, np.eye(self.dim))
            self.theta = inv @ Xty
            self._dense = np.asfortranarray((inv + inv.T) / 2, dtype=self.dtype)
            self._U = np.empty((0, self.dim))
            self._M = np.empty((0, 0))
            self.n_obs = n
        self._cache_x = None

    # ----------------------------------------------------------------- checkpoints
    def state_dict(self, copy: bool = True) -> dict[str, np.ndarray]:
        """The arm's exact state as plain numpy arrays (``np.savez`` without pickle):
        restoring it with :meth:`load_state_dict` continues bit for bit. ``copy=False``
        gives views of the arm's own matrices instead, valid until its next update: for a
        caller that writes them at once (a checkpoint after every step, which would
        otherwise allocate and free several MB a step and fragment the heap)."""

        def own(a: np.ndarray, order: str = "C") -> np.ndarray:
            return a.copy(order=order) if copy else a

        state = {
            "dim": np.array(self.dim),
            "lam": np.array(self.lam),
            "dense_after": np.array(self.dense_after),
            "dtype": np.array(np.dtype(self.dtype).name),
            "theta": own(self.theta),
            "n_obs": np.array(self.n_obs),
        }
        if self.is_dense:
            state["dense"] = own(self._dense, "F")  # Fortran order, as kept
        else:
            k = self.n_obs
            state["U"] = own(self._U[:k])
            state["M"] = own(self._M[:k, :k])
            state["capacity"] = np.array(self._U.shape[0])
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output (same dim, lam, dense_after and dtype)."""
        for key, mine in (
            ("dim", self.dim),
            ("lam", self.lam),
            ("dense_after", self.dense_after),
            ("dtype", np.dtype(self.dtype).name),
        ):
            if np.asarray(state[key]).item() != mine:
                raise ValueError(f"arm state has {key}={np.asarray(state[key]).item()}, not {mine}")
        self.theta = np.array(state["theta"], dtype=np.float64)
        self.n_obs = int(state["n_obs"])
        self._cache_x, self._cache = None, ()
        if "dense" in state:
            self._dense = np.asfortranarray(np.array(state["dense"], dtype=self.dtype))
            self._U, self._M = np.empty((0, self.dim)), np.empty((0, 0))
            return
        k, cap = self.n_obs, int(state["capacity"])
        self._dense = None
        self._U = np.empty((cap, self.dim))
        self._U[:k] = state["U"]
        self._M = np.empty((cap, cap))
        self._M[:k, :k] = state["M"]

    def copy(self, extra_capacity: int = 0) -> RidgeArm:
        """An independent copy, with room for ``extra_capacity`` more low-rank rows."""
        new = copy.copy(self)  # sizes and settings; every array is replaced below
        new.theta = self.theta.copy()
        new.n_obs = self.n_obs
        new._cache_x, new._cache = None, ()
        if self.is_dense:
            new._dense = self._dense.copy(order="F")
            new._U, new._M = self._U, self._M
        else:
            new._dense = None
            k = self.n_obs
            cap = min(max(k + extra_capacity, 1), max(self.dense_after, 1))
            new._U = np.empty((max(cap, k), self.dim))
            new._U[:k] = self._U[:k]
            new._M = np.empty((max(cap, k), max(cap, k)))
            new._M[:k, :k] = self._M[:k, :k]
        return new
