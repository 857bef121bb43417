"""Replay a bandit dataset as an online episode, the way the paper evaluates its policies.

Decisions on what the paper leaves open (method.md, "What the paper leaves open"):

* **Items and attempts.** A "food item" is a food type (the paper's usage: "a dataset of
  16 food items"). An episode presents the validation foods one after another in a seeded
  random order (``rounds`` times each, reshuffled per round); each item gets exactly
  ``trials_per_item`` = 10 consecutive timesteps (attempts), whatever their outcome, so
  every method sees the same number of steps and kappa ("the best action within 10 trials
  of item i") is defined for every item.
* **Fresh observation per attempt.** Each attempt draws a new observation of the item's
  food: a uniformly random dataset row of that food (any scene), whose context is used
  (``fresh_observation=False`` reuses the item's first observation for all attempts).
* **True success and rewards.** s(x, a) is the dataset's success table of the row's food
  (pooled over scenes; ``by_scene=True`` uses the (food, scene) rate). The observed reward
  is Bernoulli(s): 1(u_t < s(x, a_t)) with u_t pre-drawn per step from the data seed, so all
  methods run with a data seed see the same contexts and the same reward noise.
* **Queries.** The expert answers a*(x), the action with the highest s (lowest index on
  ties); the robot executes it, observes the Bernoulli outcome, and the policy updates
  theta_{a*} with it. r_task of a query step is s(x, a*).
* **Bias and scaling.** Contexts are divided by one global scale, the median row L2 norm
  of the dataset (``scaling="global"``; this keeps s linear in x and makes alpha comparable
  across datasets), then the policy appends a constant 1 (``LinUCBConfig.bias=True``). Also
  available: ``"none"`` and ``"l2"`` (each row to unit norm).
* **Scale of r_CL and kappa's ties.** Every episode summary holds r_CL at all three scales
  (per-step mean, per-item total, episode total) and r_kappa under both tie rules (any
  action tied for the best, or only the expert's a*); which enter M_wt and M_wc is a
  :class:`learning.readings.Reading`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning import metrics
from learning.bandit_data import BanditDataset
from learning.bandits.config import _require_bool
from learning.bandits.policy import QUERY, Policy, StepInfo
from learning.workload import Workload, WorkloadConfig, charged_costs
from manipulation.errors import ConfigError

SCALINGS = ("global", "none", "l2")
ORDERS = ("blocks", "interleaved")


@dataclass(frozen=True)
class EnvConfig:
    """How an episode replays the dataset (see the module docstring)."""

    trials_per_item: int = 10
    convergence_window: int = 10
    rounds: int = 1
    fresh_observation: bool = True
    by_scene: bool = False
    scaling: str = "global"
    order: str = "blocks"

    def __post_init__(self) -> None:
        for name in ("trials_per_item", "convergence_window", "rounds"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ConfigError(f"EnvConfig.{name}", value, "an int >= 1")
        _require_bool("EnvConfig.fresh_observation", self.fresh_observation)
        _require_bool("EnvConfig.by_scene", self.by_scene)
        if self.scaling not in SCALINGS:
            raise ConfigError("EnvConfig.scaling", self.scaling, SCALINGS)
        if self.order not in ORDERS:
            raise ConfigError("EnvConfig.order", self.order, ORDERS)


def global_scale(contexts: np.ndarray) -> float:
    """The "global" scaling's divisor: the median row L2 norm of a set of contexts."""
    return float(np.median(np.linalg.norm(np.asarray(contexts, dtype=np.float64), axis=1)))


def divide_by_scale(x: np.ndarray, scale: float) -> np.ndarray:
    """``x / scale`` (unchanged for a zero scale): how a context is put on the data's scale."""
    return x / scale if scale > 0 else x


def prepare_contexts(contexts: np.ndarray, scaling: str) -> np.ndarray:
    """Scale contexts: "global" divides by the median row norm, "l2" normalises each row."""
    contexts = np.asarray(contexts, dtype=np.float64)
    if scaling == "none":
        return contexts
    if scaling == "global":
        return divide_by_scale(contexts, global_scale(contexts))
    norms = np.linalg.norm(contexts, axis=1)
    if scaling == "l2":
        return contexts / np.where(norms > 0, norms, 1.0)[:, None]
    raise ConfigError("scaling", scaling, SCALINGS)


class Replay:
    """A dataset prepared for replay: scaled contexts and the true success of every row."""

    def __init__(self, data: BanditDataset, config: EnvConfig = EnvConfig()):
        self.data = data
        self.config = config
        self.contexts = prepare_contexts(data.contexts, config.scaling)
        table = data.success_table(by_scene=config.by_scene)
        self.row_success = table[data.food, data.scene] if config.by_scene else table[data.food]
        self.n_actions = self.row_success.shape[1]

    def pretraining_rows(self, foods) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(contexts, actions, rewards) of the logged trials of ``foods``."""
        rows = self.data.rows_of(foods)
        return self.contexts[rows], self.data.action[rows], self.data.success[rows].astype(float)


@dataclass(frozen=True, eq=False)
class EpisodePlan:
    """The policy-independent randomness of one episode (fixed by the data seed)."""

    rows: np.ndarray  # dataset row observed at each step
    item_of_step: np.ndarray  # item index (0, 1, ...) of each step
    trial_of_step: np.ndarray  # attempt number within the item
    uniforms: np.ndarray  # u_t for the Bernoulli reward 1(u_t < s)

    @property
    def n_steps(self) -> int:
        return self.rows.size


def plan_episode(replay: Replay, foods, rng: np.random.Generator) -> EpisodePlan:
    """Draw the item order, the observed rows and the reward noise of one episode."""
    cfg = replay.config
    foods = np.asarray(foods, dtype=int)
    if foods.size == 0:
        raise ValueError("an episode needs at least one food")
    order = np.concatenate([rng.permutation(foods) for _ in range(cfg.rounds)])
    by_food = {int(f): replay.data.rows_of([f]) for f in foods}
    T = cfg.trials_per_item
    rows = np.empty(order.size * T, dtype=int)
    for i, f in enumerate(order):
        candidates = by_food[int(f)]
        if cfg.fresh_observation:
            rows[i * T : (i + 1) * T] = candidates[rng.integers(candidates.size, size=T)]
        else:
            rows[i * T : (i + 1) * T] = candidates[rng.integers(candidates.size)]
    item_of_step = np.repeat(np.arange(order.size), T)
    trial_of_step = np.tile(np.arange(T), order.size)
    if cfg.order == "interleaved":
        # each step's item is drawn at random among the attempts still to come; an item's
        # attempts keep their order, so its first attempt is the first time it is seen
        drawn = rng.permutation(item_of_step)
        trial_of_step = np.empty_like(drawn)
        trial_of_step[np.argsort(drawn, kind="stable")] = np.tile(np.arange(T), order.size)
        rows = rows[drawn * T + trial_of_step]
        # items are numbered in order of first appearance (StepInfo.item_index = N)
        first_seen = np.unique(drawn, return_index=True)[1]
        item_of_step = np.argsort(np.argsort(first_seen))[drawn]
    return EpisodePlan(
        rows=rows,
        item_of_step=item_of_step,
        trial_of_step=trial_of_step,
        uniforms=rng.random(rows.size),
    )


@dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """What happened at every step of one episode."""

    executed: np.ndarray  # robot action executed (the expert's on a query)
    queried: np.ndarray  # bool
    success_executed: np.ndarray  # s(x, executed action)
    best_hit: np.ndarray  # executed action has the highest s (any of the tied best)
    rewards: np.ndarray  # observed Bernoulli outcome
    item_of_step: np.ndarray
    trial_of_step: np.ndarray
    first_best_hit: np.ndarray | None = None  # executed action is a*(x), the lowest-index best

    def summary(self, workload: WorkloadConfig, window: int = 10) -> dict[str, float]:
        """r_task; r_kappa under both kappa rules (``_last``: converged by the window's last
        trial) and both tie rules (``_first``: only a* counts); f_q; r_CL as per-step mean,
        per-item total and episode total, under ``workload``."""
        costs = charged_costs(self.queried, workload)
        first = self.best_hit if self.first_best_hit is None else self.first_best_hit
        items, trials = self.item_of_step, self.trial_of_step
        return {
            "r_task": metrics.r_task(self.success_executed),
            "r_kappa": metrics.r_kappa(self.best_hit, items, trials, window),
            "r_kappa_first": metrics.r_kappa(first, items, trials, window),
            "r_kappa_last": metrics.r_kappa(self.best_hit, items, trials, window, "last"),
            "r_kappa_last_first": metrics.r_kappa(first, items, trials, window, "last"),
            "f_q": metrics.f_q(self.queried),
            "r_cl_mean": metrics.r_cl_mean(costs),
            "r_cl_item": metrics.r_cl_item(costs, items),
            "r_cl_total": metrics.r_cl_total(costs),
        }


def run_episode(
    policy: Policy,
    replay: Replay,
    plan: EpisodePlan,
    workload: WorkloadConfig | None = None,
    by_row: bool = False,
) -> EpisodeRecord:
    """Run ``policy`` through ``plan``; ``workload`` feeds c_CL(t) to the policy (a zero
    cost when None; only workload-aware policies look at it). ``by_row``: the policy's
    model takes dataset row indices for contexts (:class:`learning.bandits.gram.GramUCBModel`)."""
    n = plan.n_steps
    executed = np.empty(n, dtype=int)
    queried = np.zeros(n, dtype=bool)
    s_exec = np.empty(n)
    best_hit = np.zeros(n, dtype=bool)
    first_best_hit = np.zeros(n, dtype=bool)
    rewards = np.empty(n)
    state = Workload(workload) if workload is not None else None
    for t in range(n):
        row = plan.rows[t]
        x = int(row) if by_row else replay.contexts[row]
        s = replay.row_success[row]
        step = StepInfo(
            t=t,
            item_index=int(plan.item_of_step[t]),
            first_trial=bool(plan.trial_of_step[t] == 0),
            query_cost=state.query_cost() if state is not None else 0.0,
        )
        a = policy.decide(x, step)
        if a == QUERY:
            queried[t] = True
            a = int(np.argmax(s))  # the expert's a*(x), lowest index on ties
        reward = float(plan.uniforms[t] < s[a])
        policy.update(x, a, reward)
        if state is not None:
            state.step(queried[t])
        executed[t], s_exec[t], rewards[t] = a, s[a], reward
        best_hit[t] = s[a] >= s.max() - 1e-12
        first_best_hit[t] = a == int(np.argmax(s))
    return EpisodeRecord(
        executed,
        queried,
        s_exec,
        best_hit,
        rewards,
        plan.item_of_step.copy(),
        plan.trial_of_step.copy(),
        first_best_hit,
    )
