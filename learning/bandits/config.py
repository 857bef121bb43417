"""Frozen, validated configurations of the bandit policies.

Every field is checked on construction; a bad value raises
:class:`learning.bandits.errors.PolicyConfigError` naming the field, the value and the valid range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from learning.bandits.errors import PolicyConfigError as ConfigError

DTYPES = ("float64", "float32")


def _require_bool(name: str, value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigError(name, value, "True or False")


def _require_real(
    name: str, value: object, low: float, high: float = math.inf, low_open: bool = False
) -> None:
    """Check ``value`` is a finite real in [low, high] (or (low, high] when ``low_open``)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    ok = ok and math.isfinite(value)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        upper = "inf)" if high == math.inf else f"{high}]"
        raise ConfigError(name, value, f"a finite number in {bracket}{low}, {upper}")


@dataclass(frozen=True)
class LinUCBConfig:
    """LinUCB: UCB_a = theta_a^T x + alpha * sqrt(x^T A_a^-1 x), A_a = lam I + X_a^T X_a.

    alpha: exploration weight, >= 0.  lam: ridge regulariser, > 0.
    bias: append a constant 1 to every context.
    dtype: storage of the dense inverse matrices ("float64" or "float32"; the low-rank form
        and theta are always float64).
    dense_after: number of observations of an action after which its inverse switches from
        the low-rank (Woodbury) form to a dense matrix; None picks 0.35 * dim, where both
        forms cost about the same; 0 means always dense.
    tie_tol: scores within tie_tol * max(1, |best|) of the best count as tied; ties are
        broken uniformly at random with the policy's Generator.
    """

    alpha: float = 0.1
    lam: float = 0.1
    bias: bool = True
    dtype: str = "float64"
    dense_after: int | None = None
    tie_tol: float = 1e-9

    def __post_init__(self) -> None:
        _require_real("LinUCBConfig.alpha", self.alpha, 0.0)
        _require_real("LinUCBConfig.lam", self.lam, 0.0, low_open=True)
        _require_bool("LinUCBConfig.bias", self.bias)
        if self.dtype not in DTYPES:
            raise ConfigError("LinUCBConfig.dtype", self.dtype, DTYPES)
        if self.dense_after is not None and (
            not isinstance(self.dense_after, int)
            or isinstance(self.dense_after, bool)
            or self.dense_after < 0
        ):
            raise ConfigError("LinUCBConfig.dense_after", self.dense_after, "None or an int >= 0")
        _require_real("LinUCBConfig.tie_tol", self.tie_tol, 0.0, 1e-3)


def _require_querying(config, parameter: str) -> None:
    """A querying policy's config: its one parameter a real >= 0, and the LinUCB it acts by."""
    owner = type(config).__name__
    _require_real(f"{owner}.{parameter}", getattr(config, parameter), 0.0)
    if not isinstance(config.linucb, LinUCBConfig):
        raise ConfigError(f"{owner}.linucb", config.linucb, "a LinUCBConfig")


@dataclass(frozen=True)
class ExpDecayConfig:
    """Exp-Decay: on the first trial of the N-th food item (N = items seen before it, so the
    first item has N = 0) query with probability exp(-c N); otherwise act by LinUCB.

    c: decay rate, >= 0 (c = 0 queries every new item).
    """

    c: float
    linucb: LinUCBConfig = field(default_factory=LinUCBConfig)

    def __post_init__(self) -> None:
        _require_querying(self, "c")


@dataclass(frozen=True)
class QueryGapConfig:
    """LinUCB-QG: query when (UCB of the runner-up) - (LCB of the leader) > w * c_CL(t).

    w: weight on the predicted workload cost of querying now, >= 0.
    """

    w: float
    linucb: LinUCBConfig = field(default_factory=LinUCBConfig)

    def __post_init__(self) -> None:
        _require_querying(self, "w")
