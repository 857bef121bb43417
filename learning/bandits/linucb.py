"""LinUCB: a ridge model per action and the upper-confidence-bound action choice."""

from __future__ import annotations

import copy

import numpy as np

from .config import LinUCBConfig
from .policy import Policy, StepInfo, argmax_random_ties
from .ridge import RidgeArm


class LinearUCBModel:
    """One :class:`RidgeArm` per action over the (optionally bias-augmented) context."""

    def __init__(self, config: LinUCBConfig, n_actions: int, dim: int):
        if n_actions < 1 or dim < 1:
            raise ValueError(f"need n_actions >= 1 and dim >= 1, got {n_actions}, {dim}")
        self.config = config
        self.n_actions = int(n_actions)
        self.dim = int(dim)
        self.feature_dim = self.dim + int(config.bias)
        dense_after = (
            int(0.35 * self.feature_dim) if config.dense_after is None else config.dense_after
        )
        dtype = np.float32 if config.dtype == "float32" else np.float64
        self.arms = [
            RidgeArm(self.feature_dim, config.lam, dense_after, dtype) for _ in range(n_actions)
        ]
        self._last_raw: np.ndarray | None = None
        self._last_features: np.ndarray | None = None

    def features(self, x: np.ndarray) -> np.ndarray:
        """The model's feature vector for raw context x (cached for the last x)."""
        if x is self._last_raw:
            return self._last_features
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.dim,):
            raise ValueError(f"context must have shape ({self.dim},), got {x.shape}")
        f = np.append(x, 1.0) if self.config.bias else x
        self._last_raw, self._last_features = x, f
        return f

    def scores(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(theta_a^T x, b_a = sqrt(x^T A_a^-1 x)) for every action."""
        f = self.features(x)
        means = np.array([arm.mean(f) for arm in self.arms])
        widths = np.sqrt([arm.prepare(f) for arm in self.arms])
        return means, widths

    def update(self, x: np.ndarray, action: int, reward: float) -> None:
        """Rank-1 update of the executed action's arm only."""
        self.arms[action].update(self.features(x), reward)

    def pretrain(self, X: np.ndarray, actions: np.ndarray, rewards: np.ndarray) -> None:
        """Batch ridge fit of fresh arms on logged (context, action, reward) rows."""
        X = np.asarray(X, dtype=np.float64)
        if self.config.bias:
            X = np.hstack([X, np.ones((X.shape[0], 1))])
        actions = np.asarray(actions)
        for a, arm in enumerate(self.arms):
            rows = actions == a
            arm.fit_batch(X[rows], np.asarray(rewards, dtype=np.float64)[rows])

    def reserve(self, extra: int) -> None:
        """Room for ``extra`` more observations in every arm (:meth:`RidgeArm.reserve`)."""
        for arm in self.arms:
            arm.reserve(extra)

    def copy(self, extra_capacity: int = 0) -> LinearUCBModel:
        """An independent copy (e.g. of a pretrained model for a new episode)."""
        new = copy.copy(self)  # config and sizes; the arms and the cache are replaced
        new.arms = [arm.copy(extra_capacity) for arm in self.arms]
        new._last_raw = new._last_features = None
        return new

    def state_dict(self, copy: bool = True) -> dict[str, np.ndarray]:
        """Every arm's :meth:`RidgeArm.state_dict`, keys prefixed ``arm{a}/`` (``copy=False``:
        views, valid until the next update)."""
        state = {"n_actions": np.array(self.n_actions), "dim": np.array(self.dim)}
        for a, arm in enumerate(self.arms):
            state.update({f"arm{a}/{k}": v for k, v in arm.state_dict(copy).items()})
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output into a model of the same shape and config."""
        if int(state["n_actions"]) != self.n_actions or int(state["dim"]) != self.dim:
            raise ValueError("model state does not match n_actions/dim")
        for a, arm in enumerate(self.arms):
            prefix = f"arm{a}/"
            arm.load_state_dict(
                {k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)}
            )
        self._last_raw = self._last_features = None


class LinUCB(Policy):
    """Fully autonomous LinUCB: always the argmax of theta^T x + alpha b (never queries).

    Ties (within config.tie_tol) are broken uniformly at random with ``rng``.
    """

    def __init__(
        self,
        config: LinUCBConfig,
        n_actions: int,
        dim: int,
        rng: np.random.Generator | None = None,
        model: LinearUCBModel | None = None,
    ):
        self.config = config
        self.model = model if model is not None else LinearUCBModel(config, n_actions, dim)
        if self.model.n_actions != n_actions or self.model.dim != dim:
            raise ValueError("model does not match n_actions/dim")
        self.n_actions = n_actions
        self.rng = rng if rng is not None else np.random.default_rng(0)

    def ucb(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(means, widths, UCB) for every action."""
        means, widths = self.model.scores(x)
        return means, widths, means + self.config.alpha * widths

    def decide(self, x: np.ndarray, step: StepInfo | None = None) -> int:
        return self.robot_action(x)

    def robot_action(self, x: np.ndarray) -> int:
        """The robot action with the highest UCB (random among ties): what the robot does
        on its own. The querying policies use it when they do not ask, and the online loop
        when the expert answers a query with "skip"."""
        _, _, ucb = self.ucb(x)
        return argmax_random_ties(ucb, self.rng, self.config.tie_tol)

    def likely_decision(self, x: np.ndarray, step: StepInfo | None = None) -> int:
        """What ``decide(x, step)`` (without a step: ``robot_action(x)``) would return now,
        on a copy of the policy with a copy of its Generator (this policy's state and draws
        are left as they are): a guess at the next decision before the last update, for the
        online loop's speculative trials."""
        clone = copy.copy(self)
        clone.rng = copy.deepcopy(self.rng)
        return clone.robot_action(x) if step is None else clone.decide(x, step)

    def update(self, x: np.ndarray, action: int, reward: float) -> None:
        self.model.update(x, action, reward)

    def state_dict(self, copy: bool = True) -> dict[str, np.ndarray]:
        """The model's arrays (keys ``model/...``), the policy class and the Generator's
        bit_generator.state (JSON text): all a checkpoint needs to continue bit for bit.
        ``copy=False``: the model's arrays as views, valid until the next update."""
        import json

        state = {f"model/{k}": v for k, v in self.model.state_dict(copy).items()}
        state["policy"] = np.array(type(self).__name__)
        state["rng"] = np.array(json.dumps(self.rng.bit_generator.state))
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output into a policy of the same class and shape."""
        import json

        if str(state["policy"]) != type(self).__name__:
            raise ValueError(f"state of a {state['policy']}, not a {type(self).__name__}")
        self.model.load_state_dict(
            {k[len("model/") :]: v for k, v in state.items() if k.startswith("model/")}
        )
        self.rng.bit_generator.state = json.loads(str(state["rng"]))
