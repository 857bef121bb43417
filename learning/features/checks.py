"""The checks of the contexts: the network against a per-food-type mean baseline (mean
absolute error on held-out trials), and linear realisability (ridge regression of each
action's success on the contexts, against the same regression on downsampled pixels)."""

from __future__ import annotations

import numpy as np
import torch

from learning.features.training import Inputs
from manipulation.primitives import ACTIONS

N_ACTIONS = len(ACTIONS)
RIDGE_LAMBDAS = np.logspace(-4, 3, 15)  # relative to the mean squared singular value
RIDGE_FOLDS = 5


def food_mean_baseline(food_train, action_train, y_train, food_eval, action_eval) -> np.ndarray:
    """Per (food, action) mean success over the training rows, predicted for each evaluation
    row; cells without training rows fall back to the action's mean, then the overall mean."""
    food_train, action_train = np.asarray(food_train), np.asarray(action_train)
    y_train = np.asarray(y_train, dtype=float)
    overall = y_train.mean() if y_train.size else 0.5
    out = np.empty(len(food_eval))
    for i, (f, a) in enumerate(zip(food_eval, action_eval, strict=True)):
        sel = (food_train == f) & (action_train == a)
        if not sel.any():
            sel = action_train == a
        out[i] = y_train[sel].mean() if sel.any() else overall
    return out


def mae(pred, y) -> float:
    return float(np.mean(np.abs(np.asarray(pred, float) - np.asarray(y, float))))


def brier(pred, y) -> float:
    return float(np.mean((np.asarray(pred, float) - np.asarray(y, float)) ** 2))


def r2_score(y, pred) -> float:
    """1 - SS_res / SS_tot (NaN when the targets are constant)."""
    y, pred = np.asarray(y, float), np.asarray(pred, float)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if y.size == 0 or ss_tot == 0:
        return float("nan")
    return 1.0 - float(np.sum((y - pred) ** 2)) / ss_tot


class Ridge:
    """Ridge regression with an unpenalised intercept, solved by SVD; ``lam`` is relative to
    the mean squared singular value of the (centred) training matrix, so it is scale-free.
    The features are only centred by default, as a bandit sees them (one lambda for every
    direction, like LinUCB's ridge); ``standardize`` scales each column to unit variance."""

    def __init__(self, X: np.ndarray, y: np.ndarray, standardize: bool = False):
        X, y = np.asarray(X, np.float64), np.asarray(y, np.float64)
        self.mean = X.mean(axis=0)
        std = X.std(axis=0)
        self.scale = np.where(std > 1e-12, std, 1.0) if standardize else np.ones_like(std)
        self.y_mean = y.mean()
        Z = (X - self.mean) / self.scale
        U, s, Vt = np.linalg.svd(Z, full_matrices=False)
        self._s, self._Vt, self._Uty = s, Vt, U.T @ (y - self.y_mean)
        self._s2_mean = float(np.mean(s**2)) if s.size and np.any(s > 0) else 1.0

    def coef(self, lam: float) -> np.ndarray:
        s = self._s
        return self._Vt.T @ (s / (s**2 + lam * self._s2_mean) * self._Uty)

    def predict(self, X: np.ndarray, lam: float) -> np.ndarray:
        Z = (np.asarray(X, np.float64) - self.mean) / self.scale
        return Z @ self.coef(lam) + self.y_mean


def choose_lambda(X, y, lambdas=RIDGE_LAMBDAS, folds: int = RIDGE_FOLDS, seed: int = 0,
                  standardize: bool = False) -> float:  # fmt: skip
    """The lambda with the least K-fold squared error on (X, y) (folds from a seeded
    permutation, so deterministic)."""
    n = len(y)
    folds = min(folds, n)
    if folds < 2:
        return float(lambdas[len(lambdas) // 2])
    fold = np.random.default_rng(seed).permutation(n) % folds
    err = np.zeros(len(lambdas))
    for k in range(folds):
        tr, te = fold != k, fold == k
        model = Ridge(X[tr], y[tr], standardize)
        for j, lam in enumerate(lambdas):
            err[j] += np.sum((model.predict(X[te], lam) - y[te]) ** 2)
    return float(lambdas[int(np.argmin(err))])


def ridge_realisability(X_train, a_train, y_train, X_eval, a_eval, y_eval,
                        standardize: bool = False) -> dict:  # fmt: skip
    """Per action: ridge of success on the features, fit on the training rows of that action
    (lambda by 5-fold CV), scored (R^2) on the evaluation rows of that action. Also the
    pooled R^2 over all evaluation rows (each predicted by its own action's regression) and
    the mean of the per-action R^2."""
    X_train, X_eval = np.asarray(X_train), np.asarray(X_eval)
    a_train, a_eval = np.asarray(a_train), np.asarray(a_eval)
    y_train, y_eval = np.asarray(y_train, float), np.asarray(y_eval, float)
    pred = np.full(len(y_eval), np.nan)
    per_action, lambdas = [], []
    for a in range(N_ACTIONS):
        tr, ev = a_train == a, a_eval == a
        if tr.sum() < 2 or not ev.any():
            per_action.append(float("nan"))
            lambdas.append(float("nan"))
            continue
        lam = choose_lambda(X_train[tr], y_train[tr], standardize=standardize)
        pred[ev] = Ridge(X_train[tr], y_train[tr], standardize).predict(X_eval[ev], lam)
        per_action.append(r2_score(y_eval[ev], pred[ev]))
        lambdas.append(lam)
    ok = np.isfinite(pred)
    finite = [r for r in per_action if np.isfinite(r)]
    return {
        "r2_per_action": per_action,
        "r2_mean": float(np.mean(finite)) if finite else float("nan"),
        "r2_pooled": r2_score(y_eval[ok], pred[ok]) if ok.any() else float("nan"),
        "lambda_per_action": lambdas,
    }


def pixel_features(data: Inputs, block: int = 12) -> np.ndarray:
    """The network's input (RGB scaled, relative depth) averaged over ``block`` x ``block``
    pixel blocks and flattened: (N, C * (S / block)^2) float32, 12 x 12 x 4 = 576 for the
    default 144-pixel RGB-D crop."""
    out = []
    for start in range(0, len(data), 256):
        x = data.images(slice(start, start + 256))
        out.append(torch.nn.functional.avg_pool2d(x, block, ceil_mode=True).flatten(1).numpy())
    return np.concatenate(out).astype(np.float32)
