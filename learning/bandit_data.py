"""Bandit datasets: logged (context, action, outcome) trials of foods in scenes.

A :class:`BanditDataset` holds one row per trial: its context (N x d), food, scene, robot
action and success. From it come the success table s(food[, scene], action) (empirical
success rates), each food's best pitch, and the split into the pretraining foods D_p (best
pitch TA or TV) and the validation foods D_v (best pitch VS, a tie with VS included).

Loaders: :func:`from_original` / :func:`load_original` (the original public format,
rows ``[features..., action, loss, food, scene]``), :func:`from_trials` / :func:`load_trials`
(our simulated dataset: a trial table plus an aligned context array) and
:func:`synthetic_dataset` (known linear structure, for tests and benchmarks).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from manipulation.errors import BitesimError, unknown_name
from manipulation.foods import food_names
from manipulation.primitives import ACTIONS
from manipulation.user_input import read_npy
from manipulation.user_input import read_table as read_user_table

PITCHES = ("VS", "TV", "TA")
ACTION_PITCH = np.array([PITCHES.index(a.split("-")[0]) for a in ACTIONS])
# The original public format indexes foods in the catalogue's index order
# (models/foods.yaml; tests/test_catalogue.py checks it against method.md).
ORIGINAL_FOODS = tuple(food_names())
ORIGINAL_SCENES = ("isolated", "wall", "lettuce")

# Pretraining settings of the LinUCB tuning: foods whose best pitch is in the set.
PRETRAIN_SETTINGS = {
    "none": (),
    "TV": ("TV",),
    "TA_or_TV": ("TA", "TV"),
    "TA_or_VS": ("TA", "VS"),
}


@dataclass(frozen=True, eq=False)
class BanditDataset:
    """Logged trials; rows align across all arrays. ``true_success`` (foods x actions) is
    known only for synthetic data."""

    contexts: np.ndarray
    food: np.ndarray
    scene: np.ndarray
    action: np.ndarray
    success: np.ndarray
    food_names: tuple[str, ...]
    scene_names: tuple[str, ...]
    true_success: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = self.contexts.shape[0]
        if self.contexts.ndim != 2 or n == 0:
            shape = self.contexts.shape
            raise BitesimError(f"contexts must be a non-empty N x d array, got {shape}")
        for name in ("food", "scene", "action", "success"):
            if getattr(self, name).shape != (n,):
                raise BitesimError(f"{name} must have {n} entries to match the contexts")
        if not np.all(np.isfinite(self.contexts)):
            raise BitesimError("contexts contain NaN or inf")
        for name, names in (("food", self.food_names), ("scene", self.scene_names)):
            values = getattr(self, name)
            if values.min() < 0 or values.max() >= len(names):
                raise BitesimError(f"{name} index out of range 0..{len(names) - 1}")
        if self.action.min() < 0 or self.action.max() >= len(ACTIONS):
            raise BitesimError(f"action index out of range 0..{len(ACTIONS) - 1}")

    @property
    def n_rows(self) -> int:
        return self.contexts.shape[0]

    @property
    def dim(self) -> int:
        return self.contexts.shape[1]

    @property
    def n_foods(self) -> int:
        return len(self.food_names)

    def success_table(self, by_scene: bool = False) -> np.ndarray:
        """Empirical success rate per (food, action), or per (food, scene, action) with cells
        without trials filled from the food's rate over all scenes."""
        F, S, A = self.n_foods, len(self.scene_names), len(ACTIONS)
        counts = np.zeros((F, S, A))
        wins = np.zeros((F, S, A))
        np.add.at(counts, (self.food, self.scene, self.action), 1.0)
        np.add.at(wins, (self.food, self.scene, self.action), self.success.astype(float))
        food_counts, food_wins = counts.sum(axis=1), wins.sum(axis=1)
        missing = np.argwhere(food_counts == 0)
        if missing.size:
            f, a = missing[0]
            raise BitesimError(
                f"food {self.food_names[f]!r} has no trials of action {ACTIONS[a]}; "
                "the success table needs every (food, action)"
            )
        per_food = food_wins / food_counts
        if not by_scene:
            return per_food
        with np.errstate(invalid="ignore", divide="ignore"):
            table = wins / counts
        return np.where(counts > 0, table, per_food[:, None, :])

    def best_actions(self) -> np.ndarray:
        """Per food, the action with the highest success rate (lowest index on ties)."""
        return np.argmax(self.success_table(), axis=1)

    def best_pitch(self) -> np.ndarray:
        """Per food, the pitch (index into PITCHES) of its best action: on a tie, the first
        of VS, TV, TA that reaches the best rate (the actions' canonical order)."""
        return ACTION_PITCH[self.best_actions()]

    def pitches_at_best(self) -> tuple[tuple[str, ...], ...]:
        """Per food, every pitch one of whose actions reaches the food's best rate (more
        than one: a tie), in the order VS, TV, TA."""
        table = self.success_table()
        at_best = table == table.max(axis=1, keepdims=True)
        return tuple(
            tuple(p for i, p in enumerate(PITCHES) if np.any(row[ACTION_PITCH == i]))
            for row in at_best
        )

    def foods_with_best_pitch(self, pitches: tuple[str, ...]) -> tuple[int, ...]:
        """Indices of the foods whose best pitch is one of ``pitches``."""
        wanted = [PITCHES.index(p) for p in pitches]
        return tuple(int(f) for f in np.flatnonzero(np.isin(self.best_pitch(), wanted)))

    def split(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """(D_p, D_v): D_v the foods on which a VS action reaches the best rate, a tie with
        TV or TA included; D_p the foods whose best rate only TV or TA actions reach. (The
        VS actions come first in the canonical order, so :meth:`best_pitch` gives VS on
        such a tie.)

        This is the one rule that puts every food in a set and keeps a VS action out of
        D_p's optimal actions (method.md asks the two sets' optimal actions to be
        disjoint): a food on which VS ties a tilted pitch would teach the pretraining a
        D_v-optimal action."""
        pretrain = self.foods_with_best_pitch(("TA", "TV"))
        validation = self.foods_with_best_pitch(("VS",))
        if not validation:
            raise BitesimError("no food has VS as its best pitch, so the validation set is empty")
        return pretrain, validation

    def rows_of(self, foods) -> np.ndarray:
        """Row indices of the trials of the given foods."""
        return np.flatnonzero(np.isin(self.food, np.asarray(foods, dtype=int)))

    def describe(self) -> str:
        """One line: size and split; a food whose best rate several pitches reach is marked
        with them, e.g. ``kale (VS/TV/TA)``."""
        dp, dv = self.split()
        tied = self.pitches_at_best()

        def names(foods):
            return ", ".join(
                self.food_names[f] + (f" ({'/'.join(tied[f])})" if len(tied[f]) > 1 else "")
                for f in foods
            )

        return (
            f"{self.n_rows} trials, d={self.dim}, {self.n_foods} foods, "
            f"{len(self.scene_names)} scenes; D_p=[{names(dp)}]; D_v=[{names(dv)}]"
        )


# --------------------------------------------------------------------- original format
def from_original(rows: np.ndarray) -> BanditDataset:
    """Rows ``[features..., action, loss (1 = failure), food, scene]`` (the public format).

    Food and scene indices follow the public code's order; foods that never appear are
    dropped (indices are compacted, names kept)."""
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] < 5:
        raise BitesimError(f"original-format rows must be N x (d + 4), got shape {rows.shape}")
    tail = rows[:, -4:]
    if not np.all(np.isfinite(tail)) or np.any(tail != np.round(tail)):
        raise BitesimError("the last 4 columns (action, loss, food, scene) must be integers")
    action, loss, food, scene = (tail[:, i].astype(int) for i in range(4))
    if not np.all(np.isin(loss, (0, 1))):
        raise BitesimError("the loss column must be 0 (success) or 1 (failure)")
    if food.min() < 0 or scene.min() < 0 or scene.max() >= len(ORIGINAL_SCENES):
        raise BitesimError("food/scene index out of range")
    all_names = list(ORIGINAL_FOODS) + [f"food{i}" for i in range(16, food.max() + 1)]
    present = np.unique(food)
    remap = {int(f): i for i, f in enumerate(present)}
    return BanditDataset(
        contexts=np.ascontiguousarray(rows[:, :-4]),
        food=np.array([remap[int(f)] for f in food]),
        scene=scene,
        action=action,
        success=loss == 0,
        food_names=tuple(all_names[f] for f in present),
        scene_names=ORIGINAL_SCENES,
    )


def load_original(path: str | Path) -> BanditDataset:
    """Load original-format rows from .npy or .csv (comma separated, optional header)."""
    path = Path(path)
    if not path.is_file():
        raise BitesimError(f"no such file: {path}")
    if path.suffix == ".npy":
        rows = read_npy(path, "original-format rows")
    elif path.suffix == ".csv":
        import pandas as pd

        frame = pd.read_csv(path, header=None)
        if frame.shape[0] and not np.issubdtype(frame.dtypes.iloc[0], np.number):
            frame = pd.read_csv(path, header=0)
        rows = frame.to_numpy(dtype=np.float64)
    else:
        raise BitesimError(f"{path}: expected a .npy or .csv file")
    return from_original(rows)


# --------------------------------------------------------------------- simulated dataset
def _action_indices(values) -> np.ndarray:
    out = np.empty(len(values), dtype=int)
    for i, v in enumerate(values):
        if isinstance(v, (int, np.integer)):
            if not 0 <= v < len(ACTIONS):
                raise unknown_name("action", str(v), ACTIONS)
            out[i] = int(v)
        elif v in ACTIONS:
            out[i] = ACTIONS.index(v)
        else:
            raise unknown_name("action", str(v), ACTIONS)
    return out


def from_trials(table, contexts: np.ndarray) -> BanditDataset:
    """Our simulated dataset: a trial table with columns ``food`` (str), ``scene`` (str),
    ``action`` (a name in ACTIONS or its index) and ``success`` (bool), and the aligned
    contexts (N x d). Food and scene names are sorted alphabetically."""
    missing = [c for c in ("food", "scene", "action", "success") if c not in table.columns]
    if missing:
        raise BitesimError(f"trial table lacks column(s): {', '.join(missing)}")
    contexts = np.asarray(contexts, dtype=np.float64)
    if contexts.ndim != 2 or contexts.shape[0] != len(table):
        raise BitesimError(
            f"contexts ({contexts.shape}) must have one row per trial ({len(table)} trials)"
        )
    foods = tuple(sorted(set(map(str, table["food"]))))
    scenes = tuple(sorted(set(map(str, table["scene"]))))
    success = table["success"].to_numpy()
    if success.dtype != bool:
        if not np.all(np.isin(success, (0, 1))):
            raise BitesimError("the success column must be boolean (or 0/1)")
        success = success.astype(bool)
    return BanditDataset(
        contexts=contexts,
        food=np.array([foods.index(str(f)) for f in table["food"]]),
        scene=np.array([scenes.index(str(s)) for s in table["scene"]]),
        action=_action_indices(list(table["action"])),
        success=success,
        food_names=foods,
        scene_names=scenes,
    )


def read_table(path: Path, expected: str = "a .parquet or .csv table"):
    """A pandas table from a .parquet or .csv file; other suffixes are a BitesimError
    saying what was ``expected``."""
    return read_user_table(path, "table", expected)


def load_trials(trials_path: str | Path, contexts_path: str | Path) -> BanditDataset:
    """Load a trial table (.parquet or .csv) and its contexts (.npy, N x d)."""
    trials_path, contexts_path = Path(trials_path), Path(contexts_path)
    for p in (trials_path, contexts_path):
        if not p.is_file():
            raise BitesimError(f"no such file: {p}")
    table = read_table(trials_path, "a .parquet or .csv trial table")
    if contexts_path.suffix != ".npy":
        raise BitesimError(f"{contexts_path}: expected a .npy context array")
    return from_trials(table, read_npy(contexts_path, "contexts", "a .npy context array (N x d)"))


# --------------------------------------------------------------------- synthetic data
def synthetic_success_table(n_foods: int, n_pretrain: int, rng: np.random.Generator) -> np.ndarray:
    """True success probabilities: the first ``n_pretrain`` foods have a TA/TV best action,
    the rest a VS best action; the best is >= 0.2 above every other action."""
    table = rng.uniform(0.1, 0.5, size=(n_foods, len(ACTIONS)))
    best = np.where(
        np.arange(n_foods) < n_pretrain,
        rng.integers(2, 6, size=n_foods),
        rng.integers(0, 2, size=n_foods),
    )
    table[np.arange(n_foods), best] = rng.uniform(0.75, 0.95, size=n_foods)
    return table


def linear_contexts(
    food: np.ndarray,
    scene: np.ndarray,
    n_foods: int,
    n_scenes: int,
    dim: int,
    noise: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Contexts with linear structure, one row per (food, scene) entry:
    x = B (e_food + noise) + c_scene + isotropic noise, with B (d x n_foods) non-negative
    (like post-ReLU features, so foods share a common direction). For dim >= n_foods any
    per-food success table is (up to noise) linear in x."""
    B = rng.uniform(0.0, 1.0, size=(dim, n_foods)) / np.sqrt(dim / 3)
    scene_shift = rng.uniform(0.0, 0.3, size=(n_scenes, dim)) / np.sqrt(dim / 3)
    latent = np.eye(n_foods)[food] + noise * rng.normal(size=(food.size, n_foods))
    isotropic = noise / np.sqrt(dim) * rng.normal(size=(food.size, dim))
    return latent @ B.T + scene_shift[scene] + isotropic


def synthetic_dataset(
    dim: int = 32,
    n_foods: int = 16,
    n_pretrain: int = 6,
    n_scenes: int = 3,
    trials: int = 10,
    noise: float = 0.05,
    seed: int = 0,
) -> BanditDataset:
    """A dataset with known linear structure: n_foods x n_scenes x trials food items, each
    observed once and tried with all 6 actions (so 6 rows share a context).

    Contexts come from :func:`linear_contexts`, so the success probability
    true_success[food, a] is (up to noise) linear in x. Outcomes are Bernoulli(true_success);
    the dataset's success table is their empirical rate.
    """
    rng = np.random.default_rng(seed)
    truth = synthetic_success_table(n_foods, n_pretrain, rng)
    food = np.repeat(np.arange(n_foods), n_scenes * trials)
    scene = np.tile(np.repeat(np.arange(n_scenes), trials), n_foods)
    items = linear_contexts(food, scene, n_foods, n_scenes, dim, noise, rng)
    n_actions = len(ACTIONS)
    rows_food = np.repeat(food, n_actions)
    rows_action = np.tile(np.arange(n_actions), food.size)
    outcome = rng.random(rows_food.size) < truth[rows_food, rows_action]
    return BanditDataset(
        contexts=np.repeat(items, n_actions, axis=0),
        food=rows_food,
        scene=np.repeat(scene, n_actions),
        action=rows_action,
        success=outcome,
        food_names=tuple(f"food{i:02d}" for i in range(n_foods)),
        scene_names=ORIGINAL_SCENES[:n_scenes]
        if n_scenes <= 3
        else tuple(f"scene{i}" for i in range(n_scenes)),
        true_success=truth,
    )
