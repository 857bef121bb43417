"""The real robot's success table as a bandit dataset, with synthetic contexts.

The paper evaluates its bandits on the real robot's trials with SPANet contexts; those
features are not in this repository, but the trial outcomes are
(``models/reference/real_robot_success.csv``: 10 foods x 3 scenes x 6 actions, per-scene
counts). :func:`real_robot_dataset` turns that table into a :class:`BanditDataset`:

* **Labels are the real ones.** Each (food, scene, action) cell gets exactly its number of
  trials, ``round(rate * trials)`` of them successes, so the dataset's success table is
  the real pooled table (the pooled rates are count-weighted means of the scenes').
* **Contexts are synthetic**, with the linear structure SPANet's last layer gives its
  features (:func:`learning.bandit_data.linear_contexts`): every trial is a fresh
  observation of its food in its scene.
* **Untried rolls.** The robot ran roll 0 only on banana, lettuce and spinach. Those foods'
  roll-90 cells copy the roll-0 trials of the same pitch: banana is rotation-free (method.md,
  "Action geometry"), so its roll is moot; for the leaves nothing says otherwise. The copies
  tie the two rolls, which is where the kappa tie reading matters.
"""

from __future__ import annotations

import numpy as np

from learning.bandit_data import ORIGINAL_SCENES, BanditDataset, linear_contexts
from learning.calibration import POOLED, load_reference
from learning.seeds import generator
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS

DEFAULT_DIM = 2048
DEFAULT_NOISE = 0.05


def real_robot_counts(reference=None) -> list[tuple[str, str, str, int, int]]:
    """(food, scene, action, trials, successes) per cell of the real table, with the untried
    roll-90 cells copied from roll 0 of the same pitch (module docstring)."""
    table = load_reference() if reference is None else reference
    table = table[table["scene"] != POOLED]
    cells = {
        (r.food, r.scene, r.action): (int(r.trials), int(round(r.rate * r.trials)))
        for r in table.itertuples()
    }
    out = []
    for food in sorted(set(table["food"])):
        for scene in ORIGINAL_SCENES:
            for action in ACTIONS:
                key = (food, scene, action)
                if key not in cells:
                    key = (food, scene, action.split("-")[0] + "-0")
                if key not in cells:
                    raise BitesimError(f"real table: no trials of {food}/{scene}/{action}")
                out.append((food, scene, action, *cells[key]))
    return out


def real_robot_dataset(
    dim: int = DEFAULT_DIM, seed: int = 0, noise: float = DEFAULT_NOISE, reference=None
) -> BanditDataset:
    """The real robot's trials with synthetic linear contexts (module docstring).
    ``seed`` fixes the contexts and the order of outcomes within a cell."""
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim < 1:
        raise BitesimError(f"context dimension must be an int >= 1, got {dim!r}")
    rng = generator(seed, "real_table_contexts")
    counts = real_robot_counts(reference)
    foods = tuple(sorted({c[0] for c in counts}))
    food, scene, action, success = [], [], [], []
    for name, scene_name, action_name, trials, wins in counts:
        outcome = np.zeros(trials, dtype=bool)
        outcome[:wins] = True
        food += [foods.index(name)] * trials
        scene += [ORIGINAL_SCENES.index(scene_name)] * trials
        action += [ACTIONS.index(action_name)] * trials
        success.append(rng.permutation(outcome))
    food, scene = np.array(food), np.array(scene)
    contexts = linear_contexts(food, scene, len(foods), len(ORIGINAL_SCENES), dim, noise, rng)
    return BanditDataset(
        contexts=contexts,
        food=food,
        scene=scene,
        action=np.array(action),
        success=np.concatenate(success),
        food_names=foods,
        scene_names=ORIGINAL_SCENES,
    )
