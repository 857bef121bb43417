"""The online loop's policy: the bandit dataset it starts from (:class:`Pretraining`) and the
policy built from the episode's config (:func:`build_policy`)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from learning.bandit_data import PRETRAIN_SETTINGS, BanditDataset
from learning.bandits import LinearUCBModel, registry
from learning.contexts import ContextFn
from learning.environment import EnvConfig, Replay, global_scale
from learning.online_config import OnlineConfig
from learning.seeds import generator
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS


@dataclass(frozen=True, eq=False)
class Pretraining:
    """The bandit dataset the policy starts from and the context scale derived from it."""

    data: BanditDataset
    source: str = ""

    @cached_property
    def scale(self) -> float:
        """The replay's global scale: the median row norm of the dataset's contexts."""
        return global_scale(self.data.contexts)

    @cached_property
    def _fingerprint(self) -> str:
        h = hashlib.sha256()
        for arr in (self.data.contexts, self.data.food, self.data.action, self.data.success):
            h.update(np.ascontiguousarray(arr).tobytes())
        h.update(json.dumps(list(self.data.food_names)).encode())
        return h.hexdigest()[:16]

    def fingerprint(self) -> str:
        return self._fingerprint


def pretraining_from_dataset(dataset, context: ContextFn, source: str = "") -> Pretraining:
    """Contexts of every trial of a ``manipulation.dataset`` dataset by ``context`` (for a
    context function without precomputed contexts, e.g. pixels)."""
    from learning.bandit_data import from_trials

    rgb, depth = dataset.observations()
    contexts = context.batch(rgb, depth, list(dataset.trials["scene"].astype(str)))
    return Pretraining(from_trials(dataset.trials, contexts), source or str(dataset.root))


def build_policy(config: OnlineConfig, dim: int, pretraining: Pretraining | None, fit: bool = True):
    """The episode's policy, pretrained on the ``config.pretrain`` foods of the data
    (``fit=False``: not fitted, for a checkpoint to overwrite)."""
    lin = config.linucb
    n = len(ACTIONS)
    model = LinearUCBModel(lin, n, dim)
    if pretraining is not None and pretraining.data.dim != dim:
        raise BitesimError(
            f"pretraining contexts ({pretraining.source}) have d={pretraining.data.dim}, the "
            f"context function gives d={dim}"
        )
    if fit and pretraining is not None:
        data = pretraining.data
        foods = data.foods_with_best_pitch(PRETRAIN_SETTINGS[config.pretrain])
        if foods:
            replay = Replay(data, EnvConfig(scaling="global"))
            model.pretrain(*replay.pretraining_rows(foods))
    elif fit and config.pretrain != "none":
        raise BitesimError(
            f"pretraining {config.pretrain!r} needs a bandit dataset (contexts + trials); "
            "give one, or use pretraining 'none'"
        )
    if fit:
        # Room for every step's observation in every arm, taken now: an arm that outgrew
        # its rows mid-episode reallocated them (a step in the learner's memory).
        model.reserve(config.n_steps)
    rng = generator(config.seed, "policy", 0)  # policy seed 0 of learning.experiment
    return registry.make_policy(config.method, config.policy, n, dim, rng, model)
