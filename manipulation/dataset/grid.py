"""The trial grid of a dataset: foods x scenes x actions x trials, seeds from one master seed."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from manipulation.errors import ConfigError
from manipulation.foods import food_names
from manipulation.primitives import ACTIONS
from manipulation.scene_spec import scene_names
from manipulation.seeding import hashed_seed
from manipulation.user_input import check_names

DEFAULT_TRIALS_PER_SCENE = 10  # the original dataset: 10 per scene, 30 per food and action


def _default_foods() -> tuple[str, ...]:
    return tuple(food_names())


def _default_scenes() -> tuple[str, ...]:
    return tuple(scene_names())


def _default_actions() -> tuple[str, ...]:
    return tuple(ACTIONS)


@dataclass(frozen=True)
class TrialKey:
    """One cell of the grid and its repetition index ``k``; ``seed`` is the trial's seed."""

    scene: str
    food: str
    action: str
    k: int
    seed: int

    @property
    def trial_id(self) -> str:
        return f"{self.scene}/{self.food}/{self.action}/{self.k}"


def trial_seed(master_seed: int, scene: str, food: str, action: str, k: int) -> int:
    """The trial's seed: a 63-bit hash of the master seed and the trial's grid cell.

    It depends only on the cell, not on which other cells a run includes, so a narrowed
    grid (``--foods apple``) reproduces exactly the same trials as the full one.
    """
    return hashed_seed(f"bitesim-trial/{master_seed}/{scene}/{food}/{action}/{k}")


@dataclass(frozen=True)
class DatasetGrid:
    """Which trials a dataset holds (defaults: the original dataset's full grid)."""

    foods: tuple[str, ...] = field(default_factory=_default_foods)
    scenes: tuple[str, ...] = field(default_factory=_default_scenes)
    actions: tuple[str, ...] = field(default_factory=_default_actions)
    trials: int = DEFAULT_TRIALS_PER_SCENE
    master_seed: int = 0

    def __post_init__(self) -> None:
        for kind, names, valid in (
            ("food", self.foods, _default_foods()),
            ("scene", self.scenes, _default_scenes()),
            ("action", self.actions, _default_actions()),
        ):
            object.__setattr__(self, f"{kind}s", check_names(f"--{kind}s", names, valid, kind))
        if isinstance(self.trials, bool) or not isinstance(self.trials, int):
            raise ConfigError("--trials", self.trials, "an integer in [1, 10000]")
        if not 1 <= self.trials <= 10000:
            raise ConfigError("--trials", self.trials, "an integer in [1, 10000]")
        if isinstance(self.master_seed, bool) or not isinstance(self.master_seed, int):
            raise ConfigError("--seed", self.master_seed, "a non-negative integer")
        if self.master_seed < 0:
            raise ConfigError("--seed", self.master_seed, "a non-negative integer")

    @property
    def size(self) -> int:
        return len(self.foods) * len(self.scenes) * len(self.actions) * self.trials

    def keys(self) -> Iterator[TrialKey]:
        """Every trial of the grid, in a fixed order (food, scene, action, k)."""
        for food in self.foods:
            for scene in self.scenes:
                for action in self.actions:
                    for k in range(self.trials):
                        seed = trial_seed(self.master_seed, scene, food, action, k)
                        yield TrialKey(scene, food, action, k, seed)

    def as_record(self) -> dict:
        return {
            "foods": list(self.foods),
            "scenes": list(self.scenes),
            "actions": list(self.actions),
            "trials": self.trials,
            "master_seed": self.master_seed,
        }
